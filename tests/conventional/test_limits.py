"""The conventional constant limits: closed form on a linear machine, safe and tight on the Hexaglide."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from contourfeed import load_machine
from contourfeed.conventional import actuator_limits, derive_tool_limits, tool_limits
from contourfeed.errors import ConfigurationError
from contourfeed.machines.base import Friction


@pytest.fixture(scope="module")
def hexaglide():
    return load_machine("hexaglide")


@pytest.fixture(scope="module")
def hexaglide_tool(hexaglide):
    return tool_limits(hexaglide)


def frictionless(machine):
    n = len(machine.actuator_names)
    return dataclasses.replace(machine, friction=Friction(np.zeros(n), np.zeros(n)))


def test_cartesian_without_friction_gives_the_closed_form() -> None:
    """Force = moving mass x acceleration (+ weight on Z); speeds are the drives' own."""
    machine = frictionless(load_machine("cartesian"))
    mx, my, mz = machine.stage_masses
    fx, fy, fz = machine.limits.force
    closed = np.array([fx / (mx + my + mz), fy / (my + mz), (fz - mz * machine.gravity) / mz])
    tool = tool_limits(machine, points_per_axis=3)
    assert tool.source == "derived"
    np.testing.assert_allclose(tool.velocity[:3], machine.limits.speed, rtol=1e-12)
    np.testing.assert_allclose(tool.acceleration[:3], closed, rtol=1e-9)
    assert np.all(tool.velocity[3:] == 0) and np.all(tool.acceleration[3:] == 0)
    actuator = actuator_limits(machine, points_per_axis=3)
    np.testing.assert_allclose(actuator.speed, machine.limits.speed, rtol=0)
    np.testing.assert_allclose(actuator.acceleration, closed, rtol=1e-9)


def test_hexaglide_single_axis_figures_match_the_reference(hexaglide_tool) -> None:
    """hexaglide.md: over the working volume +-Y about 3.7 and +-Z about 1.9 m/s^2 from standstill,
    feed about 94 m/min along Y and 57 along Z (given to two significant digits)."""
    t = hexaglide_tool
    assert round(min(t.single_acceleration_plus[1], t.single_acceleration_minus[1]), 1) == 3.7
    assert round(min(t.single_acceleration_plus[2], t.single_acceleration_minus[2]), 1) == 1.9
    assert round(60 * t.single_velocity[1]) == 94
    assert round(60 * t.single_velocity[2]) == 57
    # The box that holds for every combination is smaller than the single-axis figures.
    assert np.all(t.velocity[:3] < t.single_velocity[:3])
    assert np.all(t.acceleration[:3] < np.minimum(t.single_acceleration_plus, t.single_acceleration_minus)[:3])


def worst_tool_utilisation(machine, velocity, acceleration, samples: int, seed: int) -> tuple[float, float]:
    """Largest |tau|/force and |qd|/speed over random poses of the working volume (its corners
    included) and velocities/accelerations in the boxes (half at vertices, half inside)."""
    rng = np.random.default_rng(seed)
    volume = machine.working_volume
    corners = np.array(list(itertools.product(*zip(volume.lower, volume.upper))))
    positions = np.concatenate((rng.uniform(volume.lower, volume.upper, (samples, 3)),
                                np.repeat(corners, samples // 8, axis=0)))
    n = len(positions)
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))

    def in_box(limit: np.ndarray, vertex_share: float) -> np.ndarray:
        inside = rng.uniform(-1.0, 1.0, (n, 3))
        vertex = signs[rng.integers(0, 8, n)]
        return np.where(rng.random((n, 1)) < vertex_share, vertex, inside) * limit[:3]

    x, xd, xdd = (np.zeros((n, 6)) for _ in range(3))
    x[:, :3], xd[:, :3], xdd[:, :3] = positions, in_box(velocity, 0.5), in_box(acceleration, 0.7)
    tau = machine.inverse_dynamics(x, xd, xdd, friction=True)
    qd = np.einsum("nij,nj->ni", machine.jacobian(x), xd)
    return float(np.max(np.abs(tau) / machine.limits.force)), float(np.max(np.abs(qd) / machine.limits.speed))


def test_hexaglide_tool_limits_are_safe(hexaglide, hexaglide_tool) -> None:
    force, speed = worst_tool_utilisation(hexaglide, hexaglide_tool.velocity, hexaglide_tool.acceleration,
                                          20000, seed=1)
    assert force <= 1 + 1e-9 and speed <= 1 + 1e-9
    # ... and tight: some sample reaches 99 % of a force limit and 100 % of a speed limit.
    assert force >= 0.99 and speed >= 1 - 1e-9


@pytest.mark.parametrize(("velocity_factor", "acceleration_factor"), [(1.1, 1.0), (1.0, 1.1)])
def test_hexaglide_tool_limits_ten_percent_larger_are_unsafe(hexaglide, hexaglide_tool, velocity_factor,
                                                              acceleration_factor) -> None:
    force, speed = worst_tool_utilisation(hexaglide, velocity_factor * hexaglide_tool.velocity,
                                          acceleration_factor * hexaglide_tool.acceleration, 20000, seed=2)
    assert max(force, speed) > 1.0


def worst_actuator_utilisation(machine, speed, acceleration, samples: int, seed: int) -> float:
    """Largest |tau|/force over random motions of X Y Z within |qd| <= speed, |qdd| <= acceleration.

    Velocities: random directions at random speeds up to the speed limit; accelerations: an
    actuator acceleration u in the box (half at vertices), pose acceleration J^+ (u - Jdot xd),
    kept where the resulting |qdd| is within the limit (exactly u when u - Jdot xd is in J's range).
    """
    rng = np.random.default_rng(seed)
    volume = machine.working_volume
    corners = np.array(list(itertools.product(*zip(volume.lower, volume.upper))))
    positions = np.concatenate((rng.uniform(volume.lower, volume.upper, (samples, 3)),
                                np.repeat(corners, samples // 8, axis=0)))
    n = len(positions)
    x, xd, xdd = (np.zeros((n, 6)) for _ in range(3))
    x[:, :3] = positions
    jac = machine.jacobian(x)[:, :, :3]
    e = rng.normal(size=(n, 3))
    e /= np.linalg.norm(e, axis=1, keepdims=True)
    top = np.min(speed / np.abs(np.einsum("nij,nj->ni", jac, e)), axis=1)
    xd[:, :3] = e * (top * np.sqrt(rng.random(n)))[:, None]
    r = machine.actuator_motion(x, xd, np.zeros_like(xd))[2]
    share = np.where(rng.random((n, 1)) < 0.5, 1.0, rng.random(r.shape))
    u = np.where(rng.random(r.shape) < 0.5, -1.0, 1.0) * acceleration * share
    xdd[:, :3] = np.einsum("nij,nj->ni", np.linalg.pinv(jac), u - r)
    qdd = machine.actuator_motion(x, xd, xdd)[2]
    keep = np.all(np.abs(qdd) <= acceleration * (1 + 1e-9), axis=1)
    assert keep.sum() > samples // 4
    tau = machine.inverse_dynamics(x[keep], xd[keep], xdd[keep], friction=True)
    return float(np.max(np.abs(tau) / machine.limits.force))


def test_hexaglide_actuator_limits_are_safe(hexaglide) -> None:
    limits = actuator_limits(hexaglide, points_per_axis=5)
    assert np.all(limits.speed == hexaglide.limits.speed)
    utilisation = worst_actuator_utilisation(hexaglide, limits.speed, limits.acceleration, 20000, seed=3)
    # Safe, and within a stated margin of tight: random motions reach 90 % of a force limit.
    assert 0.9 <= utilisation <= 1 + 1e-9


def test_cartesian_actuator_limits_with_friction_are_safe_and_tight() -> None:
    machine = load_machine("cartesian")
    limits = actuator_limits(machine, points_per_axis=3)
    assert worst_actuator_utilisation(machine, limits.speed, limits.acceleration, 8000, seed=4) <= 1 + 1e-9
    assert worst_actuator_utilisation(machine, limits.speed, 1.1 * limits.acceleration, 8000, seed=5) > 1.0


def test_limits_from_the_machine_file_are_used_as_given() -> None:
    machine = load_machine("cartesian")
    given = dataclasses.replace(machine.limits, axis_velocity=[0.2, 0.2, 0.1, 0, 0, 0],
                                axis_acceleration=[1.0, 1.5, 2.0, 0, 0, 0], acceleration=[1.0, 2.0, 3.0])
    machine = dataclasses.replace(machine, limits=given)
    tool = tool_limits(machine)
    assert tool.source == "machine file"
    np.testing.assert_array_equal(tool.velocity, given.axis_velocity)
    np.testing.assert_array_equal(tool.acceleration, given.axis_acceleration)
    assert "machine file" in tool.describe()
    actuator = actuator_limits(machine)
    assert actuator.source == "machine file"
    np.testing.assert_array_equal(actuator.acceleration, given.acceleration)
    assert tool_limits(machine, derive=True, points_per_axis=3).source == "derived"


def test_half_given_tool_limits_are_an_error() -> None:
    machine = load_machine("cartesian")
    machine = dataclasses.replace(machine, limits=dataclasses.replace(machine.limits, axis_velocity=[0.2] * 6))
    with pytest.raises(ConfigurationError, match="without axis_acceleration"):
        tool_limits(machine)


def test_describe_prints_method_grid_and_values(hexaglide_tool) -> None:
    text = hexaglide_tool.describe()
    assert "9^3 regular grid over X -300..300, Y -300..300, Z -1200..-800 mm" in text
    assert f"{60 * hexaglide_tool.velocity[1]:8.2f} m/min" in text
    assert f"{hexaglide_tool.acceleration[2]:8.3f} m/s^2" in text


def test_bad_axes_are_rejected(hexaglide) -> None:
    with pytest.raises(ConfigurationError, match="derived axes must be distinct letters"):
        derive_tool_limits(hexaglide, axes="XQ")
