"""Machine definition files (TOML): reading, validation, and the built-in definitions.

A definition names its model family in ``machine.kind`` (``hexaglide``, ``hexapod`` or
``cartesian``); the family's builder reads the keys it needs through a :class:`Reader`,
which checks presence, type, shape and sign, and records every value with its unit and
meaning (printed by ``contourfeed machines NAME``). Any problem raises
:class:`~contourfeed.errors.MachineDefinitionError` naming the file and the dotted key.
"""

from __future__ import annotations

import importlib
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np

from contourfeed.errors import ConfigurationError, ContourfeedError, MachineDefinitionError
from contourfeed.machines.base import FloatArray, Machine

#: Jacobian condition number above which a home pose counts as singular.
SINGULAR_CONDITION = 1e6


@dataclass(frozen=True)
class Entry:
    """One value of a definition: dotted key, value, unit, meaning."""

    key: str
    value: Any
    unit: str
    meaning: str


class Reader:
    """Typed access to a parsed TOML document that names the file and key on every error.

    Parameters
    ----------
    data : dict
        The parsed document.
    file : str
        The file name (or built-in name) for messages.
    """

    def __init__(self, data: dict[str, Any], file: str) -> None:
        self.data = data
        self.file = file
        self.entries: list[Entry] = []
        self._used: set[str] = set()

    def error(self, key: str, message: str) -> MachineDefinitionError:
        return MachineDefinitionError(message, file=self.file, key=key)

    def raw(self, key: str, required: bool) -> Any:
        """The value at a dotted key (None if absent and not required), marked as used."""
        node: Any = self.data
        parts = key.split(".")
        for depth, part in enumerate(parts):
            if not isinstance(node, dict):
                raise self.error(".".join(parts[:depth]), "expected a table")
            if part not in node:
                if required:
                    raise self.error(key, "missing key")
                return None
            node = node[part]
        self._used.add(key)
        return node

    def record(self, key: str, value: Any, unit: str, meaning: str) -> None:
        """Remember a value read, with its unit and meaning (for ``contourfeed machines NAME``)."""
        self.entries.append(Entry(key, value, unit, meaning))

    def string(self, key: str, meaning: str, default: str | None = None) -> str:
        raw = self.raw(key, default is None)
        if raw is None:
            raw = default
        if not isinstance(raw, str):
            raise self.error(key, f"expected a string, got {type(raw).__name__} {raw!r}")
        self.record(key, raw, "", meaning)
        return raw

    def array(self, key: str, shape: tuple[int, ...], unit: str, meaning: str, *,
              sign: str = "any", required: bool = True, scalar_ok: bool = False) -> FloatArray | None:
        """A number array of ``shape``; ``sign`` is "any", "positive" or "nonnegative".

        With ``scalar_ok`` a single number stands for all entries.
        """
        raw = self.raw(key, required)
        if raw is None:
            return None
        if scalar_ok and _is_number(raw):
            self._numbers(key, raw, (), unit)  # a non-finite scalar is named by its own key
            raw = np.full(shape, float(raw)).tolist()
        value = self._numbers(key, raw, shape, unit)
        if sign == "positive" and np.any(value <= 0):
            raise self.error(key, f"must be positive, got {_show(value)}")
        if sign == "nonnegative" and np.any(value < 0):
            raise self.error(key, f"must not be negative, got {_show(value)}")
        self.record(key, value, unit, meaning)
        return value

    def number(self, key: str, unit: str, meaning: str, *, sign: str = "any",
               default: float | None = None) -> float:
        if default is not None and self.raw(key, False) is None:
            self.record(key, np.array(default), unit, meaning + " (default)")
            return default
        return float(self.array(key, (), unit, meaning, sign=sign))  # type: ignore[arg-type]

    def _numbers(self, key: str, raw: Any, shape: tuple[int, ...], unit: str = "") -> FloatArray:
        # values are plain numbers in the schema's (SI) unit, which the message names
        in_unit = f" in {unit}" if unit else ""
        if not shape:
            if not _is_number(raw):
                raise self.error(key, f"expected a number{in_unit}, got {type(raw).__name__} {raw!r}")
            if not np.isfinite(float(raw)):
                raise self.error(key, f"must be a finite number{in_unit}, got {raw!r}")
            return np.array(float(raw))
        if not isinstance(raw, list) or len(raw) != shape[0]:
            got = f"{len(raw)} entries" if isinstance(raw, list) else f"{type(raw).__name__} {raw!r}"
            raise self.error(key, f"expected a list of {shape[0]} " +
                             ("numbers" if len(shape) == 1 else f"lists of {shape[1]} numbers") + f"{in_unit}, got {got}")
        return np.array([self._numbers(f"{key}[{i}]", item, shape[1:], unit) for i, item in enumerate(raw)])

    def check_unused(self) -> None:
        """Reject keys the family does not know (a typo must not pass silently)."""
        def walk(node: dict[str, Any], prefix: str) -> None:
            for name, value in node.items():
                key = f"{prefix}{name}"
                if isinstance(value, dict):
                    walk(value, key + ".")
                elif key not in self._used:
                    raise self.error(key, "unknown key")
        walk(self.data, "")


def _is_number(raw: Any) -> bool:
    return isinstance(raw, (int, float)) and not isinstance(raw, bool)


def _show(value: FloatArray) -> str:
    return np.array2string(np.asarray(value), precision=6, separator=", ")


@dataclass(frozen=True)
class MachineDefinition:
    """A loaded definition: the machine and every value read, with units."""

    file: str
    kind: str
    description: str
    machine: Machine
    entries: tuple[Entry, ...]
    #: Default files for interpreting programs on this machine (the optional ``[nc]`` table:
    #: ``tool_table``, ``parameters``, ``ini``), paths relative to the definition's folder.
    nc_files: dict[str, str] = field(default_factory=dict)


#: Model family -> module whose ``build(reader, name)`` makes the machine.
FAMILIES: dict[str, str] = {
    "hexaglide": "contourfeed.machines.hexaglide_definition",
    "hexapod": "contourfeed.machines.hexapod_definition",
    "cartesian": "contourfeed.machines.cartesian_definition",
}


def _builder(kind: str) -> Callable[[Reader, str], Machine]:
    return importlib.import_module(FAMILIES[kind]).build


def builtin_names() -> tuple[str, ...]:
    """Names of the definitions shipped in ``contourfeed/machines/data``."""
    folder = resources.files("contourfeed.machines") / "data"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def read_definition(name_or_path: str | Path) -> MachineDefinition:
    """Read and validate a built-in definition (by name) or a TOML file (by path).

    Raises
    ------
    MachineDefinitionError
        Naming the file and the key: missing key, wrong type, bad sign or shape, unknown key,
        an unreachable home pose, a singular geometry.
    """
    text_name = str(name_or_path)
    if isinstance(name_or_path, str) and name_or_path in builtin_names():
        file = f"<built-in {name_or_path}>"
        text = (resources.files("contourfeed.machines") / "data" / f"{name_or_path}.toml").read_text()
    else:
        path = Path(name_or_path)
        file = text_name
        if not path.is_file():
            raise MachineDefinitionError(
                f"no such machine file, and not a built-in machine ({', '.join(builtin_names())})",
                file=file, key="(file)")
        text = path.read_text()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise MachineDefinitionError(f"not valid TOML: {error}", file=file, key="(file)") from None
    reader = Reader(data, file)
    kind = reader.string("machine.kind", "model family: " + ", ".join(FAMILIES))
    if kind not in FAMILIES:
        raise reader.error("machine.kind", f"unknown kind {kind!r}; expected one of {', '.join(FAMILIES)}")
    name = reader.string("machine.name", "name shown in reports")
    description = reader.string("machine.description", "one-line description", default="")
    machine = _builder(kind)(reader, name)
    nc_files = _nc_files(reader, None if file.startswith("<built-in") else Path(name_or_path).resolve().parent)
    reader.check_unused()
    check_home_pose(reader, machine)
    return MachineDefinition(file, kind, description, machine, tuple(reader.entries), nc_files)


#: The ``[nc]`` keys: default files of ``--tool-table``, ``--parameters``, ``--ini``.
NC_FILE_KEYS = {"tool_table": "LinuxCNC tool table (.tbl)", "parameters": "LinuxCNC parameter file (.var)",
                "ini": "LinuxCNC INI file"}


def _nc_files(reader: Reader, folder: Path | None) -> dict[str, str]:
    files = {}
    for key, meaning in NC_FILE_KEYS.items():
        if reader.raw(f"nc.{key}", False) is None:
            continue
        value = reader.string(f"nc.{key}", f"default {meaning} for programs on this machine")
        if value:
            path = Path(value).expanduser()
            if folder is not None and not path.is_absolute():
                path = folder / path
            files[key] = str(path)
    return files


def check_home_pose(reader: Reader, machine: Machine) -> None:
    """The home pose must be reachable and the geometry non-singular there."""
    from contourfeed.machines.linalg import jacobian_condition

    home = machine.home_pose[None, :]
    try:
        machine.inverse_kinematics(home)
    except ContourfeedError as error:
        raise reader.error("home.pose", f"the home pose is unreachable: {error.message}") from None
    condition = float(jacobian_condition(machine, home)[0])
    if not condition < SINGULAR_CONDITION:
        raise reader.error("geometry", f"the geometry is singular at the home pose (Jacobian condition "
                                       f"number {condition:.3g} >= {SINGULAR_CONDITION:g})")


def load_machine(name_or_path: str | Path | Machine) -> Machine:
    """The machine of a built-in name, a TOML file, a ``"module:attribute"`` or an object.

    Parameters
    ----------
    name_or_path : str, Path or Machine
        ``"hexaglide"``, ``"hexapod"``, ``"cartesian"``; a path to a TOML definition; a
        ``"package.module:Class"`` naming a class (instantiated without arguments) or an
        instance implementing :class:`~contourfeed.machines.base.Machine`; or such an instance.
    """
    if isinstance(name_or_path, Machine):
        return name_or_path
    if not isinstance(name_or_path, (str, Path)):
        raise ConfigurationError(f"machine: expected a name, a file path or a machine object, got "
                                 f"{type(name_or_path).__name__} {name_or_path!r}")
    text = str(name_or_path)
    if isinstance(name_or_path, str) and ":" in text and not text.lower().endswith(".toml") \
            and not Path(text).exists():
        module_name, _, attribute = text.partition(":")
        try:
            target = getattr(importlib.import_module(module_name), attribute)
        except (ImportError, AttributeError) as error:
            raise MachineDefinitionError(f"cannot import: {error}", file=text, key=attribute) from None
        machine = target() if isinstance(target, type) else target
        if not isinstance(machine, Machine):
            raise MachineDefinitionError("does not implement the machine protocol "
                                         "(contourfeed.machines.base.Machine)", file=text, key=attribute)
        return machine
    return read_definition(name_or_path).machine


def read_actuator_names(reader: Reader, n: int) -> tuple[str, ...]:
    raw = reader.raw("actuators.names", True)
    if not isinstance(raw, list) or len(raw) != n or not all(isinstance(v, str) for v in raw):
        raise reader.error("actuators.names", f"expected a list of {n} strings, got {raw!r}")
    if len(set(raw)) != n:
        raise reader.error("actuators.names", f"names must be distinct, got {raw!r}")
    reader.record("actuators.names", tuple(raw), "", "actuator names, in order")
    return tuple(raw)


def read_common(reader: Reader, n: int, rotary: bool = False) -> dict[str, Any]:
    """The sections every family shares: actuators, friction, working volume, home, conventional.

    With ``rotary`` some actuators are rotary axes (their values in rad and N m).
    """
    from contourfeed.machines.base import ActuatorLimits, Box, Friction

    u = "m (rad for rotary axes)" if rotary else "m"
    speed = "m/s (rad/s for rotary axes)" if rotary else "m/s"
    acceleration = "m/s^2 (rad/s^2 for rotary axes)" if rotary else "m/s^2"
    names = read_actuator_names(reader, n)
    limits = ActuatorLimits(
        speed=reader.array("actuators.speed_limit", (n,), speed, "actuator speed limit (+-)",
                           sign="positive", scalar_ok=True),
        force=reader.array("actuators.force_limit", (n,), "N (N m for rotary axes)" if rotary else "N",
                           "actuator force limit (+-)",
                           sign="positive", scalar_ok=True),
        acceleration=reader.array("actuators.acceleration_limit", (n,), acceleration,
                                  "actuator acceleration limit (+-), optional", sign="positive",
                                  required=False, scalar_ok=True),
        travel_min=reader.array("actuators.travel_min", (n,), u, "lower end of actuator travel",
                                scalar_ok=True, required=False),
        travel_max=reader.array("actuators.travel_max", (n,), u, "upper end of actuator travel",
                                scalar_ok=True, required=False),
        axis_velocity=reader.array("conventional.axis_velocity", (6,), "m/s (x, y, z), rad/s (a, b, c)",
                                   "tool-space axis velocity limits of the conventional methods, optional",
                                   sign="positive", required=False),
        axis_acceleration=reader.array("conventional.axis_acceleration", (6,),
                                       "m/s^2 (x, y, z), rad/s^2 (a, b, c)",
                                       "tool-space axis acceleration limits of the conventional methods, optional",
                                       sign="positive", required=False),
    )
    limits = replace(limits, jerk=read_jerk(reader), force_rate=reader.array(
        "limits.force_rate", (n,), "N/s (N m/s for rotary axes)" if rotary else "N/s",
        "actuator force-rate limit |d tau/dt| (+-), optional", sign="positive", required=False, scalar_ok=True))
    if limits.travel_min is not None and limits.travel_max is not None \
            and np.any(limits.travel_min >= limits.travel_max):
        raise reader.error("actuators.travel_max", "must exceed actuators.travel_min")
    friction = Friction(
        coulomb=reader.array("friction.coulomb", (n,), "N (N m for rotary axes)" if rotary else "N",
                             "Coulomb friction per actuator",
                             sign="nonnegative", scalar_ok=True),
        viscous=reader.array("friction.viscous", (n,), "N s/m (N m s/rad for rotary axes)" if rotary else "N s/m",
                             "viscous friction per actuator",
                             sign="nonnegative", scalar_ok=True),
    )
    lower = reader.array("working_volume.lower", (3,), "m", "working volume, lower corner (x, y, z)")
    upper = reader.array("working_volume.upper", (3,), "m", "working volume, upper corner (x, y, z)")
    if np.any(lower >= upper):
        raise reader.error("working_volume.upper", "must exceed working_volume.lower in x, y and z")
    home = reader.array("home.pose", (6,), "m (x, y, z), rad (a, b, c)", "home pose of the TCP")
    return {"actuator_names": names, "limits": limits, "friction": friction,
            "working_volume": Box(lower, upper), "home_pose": home}


def read_jerk(reader: Reader) -> FloatArray | None:
    """``limits.jerk``: tool jerk per axis, X Y Z (m/s^3) and optionally A B C (deg/s^3, as
    LinuxCNC's MAX_JERK in the axis units), 3 or 6 values or one for X Y Z; returned as (6,) in
    m/s^3 and rad/s^3, ``inf`` where not given."""
    raw = reader.raw("limits.jerk", False)
    if raw is None:
        return None
    shape = (6,) if isinstance(raw, list) and len(raw) == 6 else (3,)
    value = reader.array("limits.jerk", shape, "m/s^3 (X Y Z), deg/s^3 (A B C)",
                         "tool jerk limit per axis (+-), optional", sign="positive", scalar_ok=True)
    out = np.full(6, np.inf)
    out[:3] = value[:3]
    if shape == (6,):
        out[3:] = np.radians(value[3:])
    return out


def read_platform(reader: Reader, section: str = "platform") -> Any:
    """A rigid platform: mass, centre of mass and inertia (about it, platform axes)."""
    from contourfeed.machines.rigid import RigidBody

    mass = reader.number(f"{section}.mass", "kg", "platform mass (with spindle)", sign="positive")
    com = reader.array(f"{section}.center_of_mass", (3,), "m", "centre of mass in the platform frame")
    inertia = reader.array(f"{section}.inertia", (3, 3), "kg m^2",
                           "inertia about the centre of mass, platform axes")
    if not np.allclose(inertia, inertia.T) or np.any(np.linalg.eigvalsh(0.5 * (inertia + inertia.T)) < 0):
        raise reader.error(f"{section}.inertia", "must be symmetric positive semi-definite")
    principal = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if principal[2] > principal[0] + principal[1] + 1e-9 * principal[2]:
        # no mass distribution has one principal moment above the sum of the other two
        raise reader.error(f"{section}.inertia", f"principal moments {_show(principal)} kg m^2 break the "
                                                 "triangle inequality (I3 <= I1 + I2): no rigid body has them")
    return RigidBody(mass, com, inertia)
