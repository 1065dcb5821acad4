"""Path dynamics: the reduction identity (acceptance check 5), q', q'', friction, errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import contourfeed.dynamics.reduction as dynamics
from contourfeed import load_machine
from contourfeed.dynamics.reduction import SampleContext, path_dynamics
from contourfeed.errors import ConfigurationError, KinematicsError
from contourfeed.machines.base import Friction
from contourfeed.machines import builtin_names

from machines.test_definitions import PointMassMachine
from machines.trajectories import driven


class TiltedHelix:
    """A helix around the home pose with a linear orientation change: analytic x, x', x''.

    x(s) = home + (r cos(s/r) - r, r sin(s/r), p s, k s) for s in m; orientation rates k (rad/m).
    Not parametrised by arc length: the reduction holds for any parameter.
    """

    def __init__(self, machine, radius: float = 0.08, pitch: float = 0.02) -> None:
        self.home, self.r, self.p = np.array(machine.home_pose, float), radius, pitch
        self.k = np.array([0.3, -0.2, 0.5]) * driven(machine)[3:]

    def __call__(self, s: np.ndarray):
        r, t = self.r, s / self.r
        zero, one = np.zeros_like(s), np.ones_like(s)
        x = self.home + np.column_stack((r * np.cos(t) - r, r * np.sin(t), self.p * s,
                                         np.outer(s, self.k)))
        dx = np.column_stack((-np.sin(t), np.cos(t), self.p * one, np.outer(one, self.k)))
        ddx = np.column_stack((-np.cos(t) / r, -np.sin(t) / r, zero, zero, zero, zero))
        return x, dx, ddx


@pytest.mark.parametrize("name", builtin_names())
def test_reduction_identity(name: str) -> None:
    """ID(x, x' sd, x'' sd^2 + x' sdd) = m sdd + b sd^2 + c sd + g + w (relative 1e-9)."""
    machine = load_machine(name)
    rng = np.random.default_rng(7)
    s = rng.uniform(0.0, 0.5, 500)
    x, dx, ddx = TiltedHelix(machine)(s)
    sd, sdd = rng.uniform(0.01, 2.0, 500), rng.uniform(-20.0, 20.0, 500)
    result = path_dynamics(machine, x, dx, ddx)
    expected = machine.inverse_dynamics(x, dx * sd[:, None], ddx * sd[:, None] ** 2 + dx * sdd[:, None])
    error = np.max(np.abs(result.force(sdd, sd) - expected)) / np.max(np.abs(expected))
    assert error < 1e-9, error


@pytest.mark.parametrize("name", builtin_names())
def test_actuator_derivatives_match_finite_differences(name: str) -> None:
    machine = load_machine(name)
    s = np.linspace(0.0, 0.5, 50)
    path = TiltedHelix(machine)
    result = path_dynamics(machine, *path(s))
    h = 1e-4
    q = [machine.inverse_kinematics(path(s + k * h)[0]) for k in (-2, -1, 0, 1, 2)]
    dq = (q[0] - 8 * q[1] + 8 * q[3] - q[4]) / (12 * h)
    ddq = (-q[0] + 16 * q[1] - 30 * q[2] + 16 * q[3] - q[4]) / (12 * h * h)
    np.testing.assert_allclose(result.q, q[2], rtol=0, atol=1e-14)
    assert np.max(np.abs(result.dq - dq)) / np.max(np.abs(dq)) < 1e-8
    assert np.max(np.abs(result.ddq - ddq)) / np.max(np.abs(ddq)) < 1e-5


def test_friction_terms() -> None:
    machine = load_machine("hexaglide")
    x, dx, ddx = TiltedHelix(machine)(np.linspace(0.0, 0.5, 40))
    result = path_dynamics(machine, x, dx, ddx)
    np.testing.assert_array_equal(result.c, 40.0 * result.dq)
    np.testing.assert_array_equal(result.w, 100.0 * np.sign(result.dq))
    # Coulomb friction vanishes at sd = 0 (eq. 6): the force is ID from rest, friction included
    sdd = np.full(40, 3.0)
    np.testing.assert_allclose(result.force(sdd, np.zeros(40)),
                               machine.inverse_dynamics(x, 0 * dx, 3.0 * dx), rtol=1e-12, atol=1e-9)
    sign = -np.ones((40, 6))
    flipped = path_dynamics(machine, x, dx, ddx, friction_sign=sign)
    np.testing.assert_array_equal(flipped.w, -100.0)
    np.testing.assert_array_equal(flipped.m, result.m)
    with pytest.raises(ConfigurationError, match="friction_sign"):
        path_dynamics(machine, x, dx, ddx, friction_sign=np.full((40, 6), 0.5))


def test_many_chunks_equal_one(monkeypatch: pytest.MonkeyPatch) -> None:
    machine = load_machine("hexapod")
    x, dx, ddx = TiltedHelix(machine)(np.linspace(0.0, 0.5, 101))
    whole = path_dynamics(machine, x, dx, ddx)
    monkeypatch.setattr(dynamics, "CHUNK", 7)
    pieces = path_dynamics(machine, x, dx, ddx)
    for name in ("q", "dq", "ddq", "m", "b", "c", "g", "w"):
        np.testing.assert_allclose(getattr(pieces, name), getattr(whole, name), rtol=1e-13, atol=1e-12)


def test_python_class_without_stacking() -> None:
    machine = PointMassMachine()
    s = np.linspace(0.0, 1.0, 30)
    x = np.column_stack((np.cos(s), np.sin(s), s, 0 * s, 0 * s, 0 * s))
    dx = np.column_stack((-np.sin(s), np.cos(s), 1 + 0 * s, 0 * s, 0 * s, 0 * s))
    ddx = np.column_stack((-np.cos(s), -np.sin(s), 0 * s, 0 * s, 0 * s, 0 * s))
    result = path_dynamics(machine, x, dx, ddx)
    np.testing.assert_allclose(result.m, 5.0 * dx[:, :3])
    np.testing.assert_allclose(result.b, 5.0 * ddx[:, :3])
    np.testing.assert_allclose(result.g, np.tile([0.0, 0.0, 5.0 * 9.81], (30, 1)))


def test_unreachable_pose_names_block_line_s_pose_and_strut() -> None:
    machine = load_machine("hexaglide")
    s = np.linspace(0.0, 1.0, 11)
    x = np.tile(machine.home_pose, (11, 1))
    x[:, 1] = s  # y from 0 to 1 m: beyond reach at the end
    dx = np.zeros_like(x)
    dx[:, 1] = 1.0
    context = SampleContext(block=np.full(11, 4), line=np.full(11, 17), s=s, file="part.ngc")
    with pytest.raises(KinematicsError) as caught:
        path_dynamics(machine, x, dx, np.zeros_like(x), context=context)
    k = int(np.argmin(machine.reachable(x).all(axis=1)))
    message = caught.value.format()
    assert message.startswith("part.ngc:17: error: block 4, line 17, s = ")
    assert f"s = {s[k]:.6g} m" in message and f"y, z) = (0, {s[k]:.6g}, -1) m" in message
    assert "is unreachable for actuator 'slider 1': strut 1 cannot reach its rail" in message


def test_near_singular_pose_is_an_error_naming_the_place() -> None:
    machine = load_machine("hexaglide")
    x, dx, ddx = TiltedHelix(machine)(np.linspace(0.0, 0.2, 5))
    result = path_dynamics(machine, x, dx, ddx)
    bound = float(np.max(result.condition)) * 0.999
    with pytest.raises(KinematicsError, match=r"block 2, line 9, s = .* near-singular .*condition number"):
        path_dynamics(machine, x, dx, ddx, jacobian_condition_limit=bound,
                      context=SampleContext(block=np.full(5, 2), line=np.full(5, 9), s=np.linspace(0, 0.2, 5)))


def test_bad_shapes_are_configuration_errors() -> None:
    machine = load_machine("cartesian")
    with pytest.raises(ConfigurationError, match="dx has shape"):
        path_dynamics(machine, np.zeros((3, 6)), np.zeros((4, 6)), np.zeros((3, 6)))
    with pytest.raises(ConfigurationError, match="not finite at sample 1"):
        path_dynamics(machine, np.array([[0.0] * 6, [np.nan] + [0.0] * 5]), np.zeros((2, 6)), np.zeros((2, 6)))


def test_compiled_hexaglide_terms_equal_the_inverse_dynamics_route() -> None:
    """The Hexaglide's fused kernel against three numpy inverse-dynamics evaluations."""
    machine = load_machine("hexaglide")
    rng = np.random.default_rng(2)
    x, dx, ddx = TiltedHelix(machine, radius=0.15)(rng.uniform(0.0, 1.0, 300))
    dx[:, 3:] += rng.normal(0.0, 0.3, (300, 3))  # any direction, not only the helix's
    ddx += rng.normal(0.0, 1.0, (300, 6))
    compiled = machine.path_terms(x, dx, ddx)
    reference = dynamics.terms_from_inverse_dynamics(machine, x, dx, ddx)
    for name in ("q", "dq", "ddq", "m", "b", "g", "condition"):
        scale = np.max(np.abs(reference[name]))
        assert np.max(np.abs(compiled[name] - reference[name])) <= 1e-12 * scale, name
    assert compiled["reachable"].all()


class GenericRoute:
    """A machine without its compiled path terms: path_dynamics takes the numpy route."""

    def __init__(self, machine) -> None:
        self._machine = machine

    def __getattr__(self, name: str):
        if name == "path_terms":
            raise AttributeError(name)
        return getattr(self._machine, name)


def test_fused_friction_terms_equal_their_definition_through_reversals() -> None:
    """The Hexaglide kernel's c and w against c = viscous q', w = coulomb sign(q') (0 at q' = 0)."""
    machine = load_machine("hexaglide")
    machine = replace(machine, friction=Friction(coulomb=np.array([90.0, 95.0, 100.0, 105.0, 110.0, 115.0]),
                                                 viscous=np.array([30.0, 35.0, 40.0, 45.0, 50.0, 55.0])))
    x, dx, ddx = TiltedHelix(machine)(np.linspace(0.0, 0.6, 401))  # more than one turn of the helix
    dx[::50], ddx[::50] = 0.0, 0.0  # standstill samples: q' = 0 exactly
    fused = path_dynamics(machine, x, dx, ddx)
    generic = path_dynamics(GenericRoute(machine), x, dx, ddx)
    assert "c" in machine.path_terms(x[:2], dx[:2], ddx[:2])  # the fused route is the one tested
    assert (fused.dq > 0).any(axis=0).all() and (fused.dq < 0).any(axis=0).all()  # every actuator reverses
    friction = machine.friction
    np.testing.assert_array_equal(fused.c, friction.viscous * fused.dq)
    np.testing.assert_array_equal(fused.w, friction.coulomb * np.sign(fused.dq))
    np.testing.assert_array_equal(fused.w[::50], 0.0)
    np.testing.assert_array_equal(fused.c[::50], 0.0)
    assert np.max(np.abs(fused.c - generic.c)) <= 1e-12 * np.max(np.abs(generic.c))
    moving = np.abs(generic.dq) > 1e-9 * np.max(np.abs(generic.dq))
    assert moving.sum() == moving.size - 6 * len(x[::50])  # only the standstill samples have q' ~ 0
    np.testing.assert_array_equal(fused.w[moving], generic.w[moving])
    np.testing.assert_array_equal(generic.w[~moving], 0.0)
    # with the solver's sign per sample, w = coulomb * that sign on both routes
    sign = np.where(np.arange(len(x))[:, None] % 3 == 0, 0.0, -np.sign(fused.dq))
    np.testing.assert_array_equal(path_dynamics(machine, x, dx, ddx, friction_sign=sign).w, friction.coulomb * sign)
    np.testing.assert_array_equal(path_dynamics(GenericRoute(machine), x, dx, ddx, friction_sign=sign).w,
                                  friction.coulomb * sign)
