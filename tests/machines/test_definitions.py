"""Machine definition files: the built-ins load; bad definitions name the file and the key."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import contourfeed
from contourfeed.errors import MachineDefinitionError
from contourfeed.machines import Machine, builtin_names, read_definition

HEXAGLIDE = (resources.files("contourfeed.machines") / "data" / "hexaglide.toml").read_text()


def test_builtins_are_listed_and_load() -> None:
    assert {"hexaglide", "hexapod", "cartesian"} <= set(builtin_names())
    for name in builtin_names():
        machine = contourfeed.load_machine(name)
        assert isinstance(machine, Machine)
        assert machine.inverse_kinematics(machine.home_pose).shape == (1, len(machine.actuator_names))


def test_every_value_has_a_unit_or_is_dimensionless() -> None:
    """Each numeric entry of every built-in carries a unit, or is one of the few pure numbers."""
    for name in builtin_names():
        for entry in read_definition(name).entries:
            if isinstance(entry.value, np.ndarray) and entry.key not in ("geometry.branches",):
                assert entry.unit, f"{name}: {entry.key} has no unit"


def test_a_file_with_the_same_content_loads_like_the_builtin(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(HEXAGLIDE)
    mine, builtin = contourfeed.load_machine(path), contourfeed.load_machine("hexaglide")
    x = np.array([[0.1, -0.1, -0.9, 0.05, -0.02, 0.1]])
    np.testing.assert_array_equal(mine.inverse_kinematics(x), builtin.inverse_kinematics(x))


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(("old", "new", "key", "message"), [
    ("strut_length = 1.20", "", "geometry.strut_length", "missing key"),
    ("mass = 20.0", 'mass = "heavy"', "sliders.mass", "expected a number"),
    ("mass = 60.0", "mass = -60.0", "platform.mass", "must be positive"),
    ("force_limit = 1500.0", "force_limit = [1500.0, 1500.0, -1.0, 1500.0, 1500.0, 1500.0]",
     "actuators.force_limit", "must be positive"),
    ("coulomb = 100.0", "coulomb = -5.0", "friction.coulomb", "must not be negative"),
    ("tcp = [0.0, 0.0, -0.30]", "tcp = [0.0, -0.30]", "geometry.tcp", "expected a list of 3"),
    ("pose = [0.0, 0.0, -1.0, 0.0, 0.0, 0.0]", "pose = [0.0, 0.0, -3.0, 0.0, 0.0, 0.0]", "home.pose",
     "unreachable.*strut 1 cannot reach its rail"),
    ("[-0.35,  0.30, 0.10],\n    [ 0.35, -0.30, 0.10],", "[-0.35, 0.0, 0.10],\n    [0.35, 0.0, 0.10],",
     "geometry", "singular at the home pose"),
    ("[sliders]", "[sliders]\nmas = 3.0", "sliders.mas", "unknown key"),
    ('kind = "hexaglide"', 'kind = "delta"', "machine.kind", "unknown kind"),
    ("branches = [-1, 1, 1, 1, -1, 1]", "branches = [-1, 1, 1, 1, -1, 0]", "geometry.branches", r"\+1 or -1"),
])
def test_bad_definition_names_file_and_key(tmp_path: Path, old: str, new: str, key: str, message: str) -> None:
    assert old in HEXAGLIDE
    path = _write(tmp_path, HEXAGLIDE.replace(old, new, 1))
    with pytest.raises(MachineDefinitionError, match=message) as caught:
        contourfeed.load_machine(path)
    assert caught.value.file == str(path)
    assert caught.value.key == key
    assert caught.value.format().startswith(f"{path}: {key}: ")


def test_invalid_toml_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(MachineDefinitionError, match="not valid TOML"):
        contourfeed.load_machine(_write(tmp_path, "[machine\nkind ="))
    with pytest.raises(MachineDefinitionError, match="no such machine file"):
        contourfeed.load_machine(tmp_path / "absent.toml")


class PointMassMachine:
    """A user's machine in Python: a point mass driven directly in x, y, z."""

    name = "point mass"
    actuator_names = ("X", "Y", "Z")
    limits = contourfeed.machines.ActuatorLimits(speed=[1.0] * 3, force=[100.0] * 3)
    friction = contourfeed.machines.Friction(coulomb=[1.0] * 3, viscous=[2.0] * 3)
    working_volume = contourfeed.machines.Box([-1, -1, -1], [1, 1, 1])
    home_pose = np.zeros(6)
    mass = 5.0

    def reachable(self, x):
        return np.ones((len(x), 3), dtype=bool)

    def inverse_kinematics(self, x):
        return np.asarray(x)[:, :3].copy()

    def jacobian(self, x):
        return np.broadcast_to(np.eye(3, 6), (len(x), 3, 6)).copy()

    def actuator_motion(self, x, xd, xdd):
        return np.asarray(x)[:, :3], np.asarray(xd)[..., :3], np.asarray(xdd)[..., :3]

    def inverse_dynamics(self, x, xd, xdd, friction=True):
        tau = self.mass * (np.asarray(xdd)[..., :3] + [0.0, 0.0, 9.81])
        return tau + self.friction.force(np.asarray(xd)[..., :3]) if friction else tau


def test_python_class_implementing_the_protocol() -> None:
    machine = contourfeed.load_machine(f"{__name__}:PointMassMachine")
    assert isinstance(machine, PointMassMachine)
    assert contourfeed.load_machine(machine) is machine
    with pytest.raises(MachineDefinitionError, match="cannot import"):
        contourfeed.load_machine(f"{__name__}:NoSuchMachine")


HEXAPOD = (resources.files("contourfeed.machines") / "data" / "hexapod.toml").read_text()


def test_a_users_hexapod_file(tmp_path: Path) -> None:
    """A user's file of the hexapod family: changed numbers change the model, bad ones are named."""
    heavier = HEXAPOD.replace("piston_mass = 5.0", "piston_mass = 7.5")
    machine = contourfeed.load_machine(_write(tmp_path, heavier))
    builtin = contourfeed.load_machine("hexapod")
    zero = np.zeros((1, 6))
    home = machine.home_pose[None, :]
    assert machine.piston_mass == 7.5
    # heavier pistons hang on the platform: every strut pulls harder at standstill
    assert np.all(machine.inverse_dynamics(home, zero, zero) < builtin.inverse_dynamics(home, zero, zero))
    with pytest.raises(MachineDefinitionError, match="must not be negative") as caught:
        contourfeed.load_machine(_write(tmp_path, HEXAPOD.replace("cylinder_com = 0.25", "cylinder_com = -0.25")))
    assert caught.value.key == "struts.cylinder_com"
    with pytest.raises(MachineDefinitionError, match="expected a list of 6 lists of 3 numbers") as caught:
        contourfeed.load_machine(_write(tmp_path, HEXAPOD.replace("    [-0.1941, -0.7244, 0.0],\n]", "]")))
    assert caught.value.key == "geometry.base_joints"
