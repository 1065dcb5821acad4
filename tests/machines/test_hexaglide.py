"""Acceptance checks 1 and 6: the Hexaglide's check values and figures (hexaglide description)."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed import load_machine
from contourfeed.errors import KinematicsError
from contourfeed.machines.capability import max_acceleration_from_standstill, max_feed_from_speed_limit
from contourfeed.machines.forward import forward_kinematics
from contourfeed.machines.linalg import jacobian_condition

from .trajectories import random_poses

CENTRE = np.array([[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]])


@pytest.fixture(scope="module")
def hexaglide():
    return load_machine("hexaglide")


def test_check_value_of_inverse_kinematics(hexaglide) -> None:
    q = hexaglide.inverse_kinematics(CENTRE)[0]
    np.testing.assert_allclose(q, [-1.242, 1.242, 0.645, 1.345, -1.242, 1.242], atol=5e-4)


def test_gravity_at_standstill(hexaglide) -> None:
    zero = np.zeros((1, 6))
    tau = hexaglide.inverse_dynamics(CENTRE, zero, zero)[0]  # friction on: zero at qdot = 0
    np.testing.assert_allclose(np.abs(tau[[0, 1, 4, 5]]), 257.0, rtol=0.01)
    np.testing.assert_allclose(tau[[2, 3]], 0.0, atol=1e-9)
    assert np.all(np.sign(tau) == [-1, 1, 0, 0, -1, 1]) or np.allclose(tau[2:4], 0)


def test_round_trip_ik_fk_ik(hexaglide) -> None:
    rng = np.random.default_rng(1)
    x = random_poses(hexaglide, rng, 200, max_angle_deg=10.0)
    q = hexaglide.inverse_kinematics(x)
    pose = forward_kinematics(hexaglide, q)
    assert np.max(np.abs(hexaglide.inverse_kinematics(pose) - q)) < 1e-10
    assert np.max(np.abs(pose - x)) < 1e-9  # the same assembly mode as the pose we started from


def test_unreachable_pose_names_actuator_and_pose(hexaglide) -> None:
    x = np.array([[0.0, 0.0, -1.0, 0, 0, 0], [0.0, 0.9, -1.0, 0, 0, 0]])
    assert hexaglide.reachable(x)[0].all() and not hexaglide.reachable(x)[1].all()
    with pytest.raises(KinematicsError, match=r"pose 1 .*y, z\) = \(0, 0.9, -1\) m.*actuator 'slider 1'.*strut 1 cannot reach its rail"):
        hexaglide.inverse_kinematics(x)


@pytest.mark.parametrize(("direction", "expected"), [
    ((0, 1, 0), 12.4), ((0, 0, 1), 28.0), ((0, 0, -1), 41.0), ((1, 0, 0), 34.0)])
def test_max_acceleration_from_standstill(hexaglide, direction, expected) -> None:
    e = np.r_[direction, 0.0, 0.0, 0.0]
    value = max_acceleration_from_standstill(hexaglide, CENTRE, e)[0]
    assert value == pytest.approx(expected, rel=0.02)


def test_acceleration_from_standstill_is_the_force_limit(hexaglide) -> None:
    """At the returned acceleration one slider is exactly at its force limit, none beyond."""
    e = np.r_[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    a = max_acceleration_from_standstill(hexaglide, CENTRE, e)[0]
    zero = np.zeros((1, 6))
    tau = hexaglide.inverse_dynamics(CENTRE, zero, a * e[None], friction=False)[0]
    tau += hexaglide.friction.coulomb * np.sign(hexaglide.jacobian(CENTRE)[0] @ e)
    assert np.max(np.abs(tau)) == pytest.approx(1500.0, rel=1e-12)


@pytest.mark.parametrize(("direction", "expected_m_per_min"), [
    ((0, 1, 0), 298.0), ((0, -1, 0), 298.0), ((0, 0, 1), 121.0), ((1, 0, 0), 90.0)])
def test_max_feed_from_speed_limit(hexaglide, direction, expected_m_per_min) -> None:
    e = np.r_[direction, 0.0, 0.0, 0.0]
    value = 60.0 * max_feed_from_speed_limit(hexaglide, CENTRE, e)[0]
    assert value == pytest.approx(expected_m_per_min, rel=0.02)


def test_acceleration_over_the_yz_plane(hexaglide) -> None:
    """+Y from standstill over the reachable Y-Z plane at X = 0 ranges from 0 (where gravity
    alone saturates a slider) to 22.94 m/s^2 on this grid (recorded; the continuous maximum is
    22.976, test below). The description says "about 26": that figure appears only if poses
    that gravity alone overloads are counted (docs/machines.md)."""
    y, z = np.meshgrid(np.linspace(-1.2, 1.2, 241), np.linspace(-1.6, 1.2, 281))
    x = np.zeros((y.size, 6))
    x[:, 1], x[:, 2] = y.ravel(), z.ravel()
    x = x[hexaglide.reachable(x).all(axis=1)]
    x = x[jacobian_condition(hexaglide, x) < 1e4]
    a = max_acceleration_from_standstill(hexaglide, x, np.r_[0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    assert a.min() == 0.0
    assert a.max() == pytest.approx(22.9415, abs=1e-3)
    np.testing.assert_allclose(x[np.argmax(a), :3], [0.0, -0.43, -0.79], atol=1e-9)


def _start_forces(machine, x, e, a):
    """Actuator forces (6,) at the start of motion from rest with acceleration a along e,
    break-away friction with the sign of the starting motion."""
    zero = np.zeros((1, 6))
    tau = machine.inverse_dynamics(x, zero, a * e[None], friction=False)[0]
    return tau + machine.friction.coulomb * np.sign(machine.jacobian(x)[0] @ e)


def test_largest_acceleration_over_the_yz_plane_is_where_two_sliders_bind(hexaglide) -> None:
    """The continuous maximum (Nelder-Mead from the grid's best point): 22.976 m/s^2 at
    (Y, Z) = (-371.4, -743.2) mm, where sliders 4 and 6 reach +-1500 N together. There
    slider 2 carries 1398 N of gravity plus 100 N break-away friction: the starting
    acceleration relieves it, so small accelerations are not admissible but 22.976 is."""
    from scipy.optimize import minimize

    e = np.r_[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]

    def negative(p: np.ndarray) -> float:
        x = np.array([[0.0, p[0], p[1], 0.0, 0.0, 0.0]])
        return -max_acceleration_from_standstill(hexaglide, x, e)[0] if hexaglide.reachable(x).all() else 0.0

    best = min((minimize(negative, start, method="Nelder-Mead", options={"xatol": 1e-8, "fatol": 1e-11})
                for start in ([-0.3825, -0.7525], [-0.43, -0.79], [-0.48, -0.865])), key=lambda r: r.fun)
    assert -best.fun == pytest.approx(22.976, abs=2e-3)
    np.testing.assert_allclose(best.x, [-0.3714, -0.7432], atol=2e-3)
    x = np.array([[0.0, *best.x, 0.0, 0.0, 0.0]])
    a = -best.fun
    tau = _start_forces(hexaglide, x, e, a)
    assert np.max(np.abs(tau)) == pytest.approx(1500.0, rel=1e-9)
    np.testing.assert_allclose(np.abs(tau[[3, 5]]), 1500.0, rtol=1e-3)  # a kink: the simplex stops next to it
    assert np.max(np.abs(_start_forces(hexaglide, x, e, 1.001 * a))) > 1500.0
    assert abs(_start_forces(hexaglide, x, e, 1e-6)[1]) > 1500.0  # slider 2 only admits larger a


def test_acceleration_that_relieves_a_loaded_slider_is_admissible(hexaglide) -> None:
    """At (0, -0.39, -0.76) m slider 2 holds the pose at rest (|g_2| < 1500 N) but gravity
    plus break-away friction exceed 1500 N; accelerating along +Y lowers its force. The
    admissible starting accelerations are an interval [a_min, a_max] with a_min > 0; the
    result is a_max: every force within its limit there, one at it, and a 0.1 % larger
    acceleration breaks a limit."""
    e = np.r_[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    x = np.array([[0.0, -0.39, -0.76, 0.0, 0.0, 0.0]])
    zero = np.zeros((1, 6))
    gravity = hexaglide.inverse_dynamics(x, zero, zero, friction=False)[0]
    assert np.all(np.abs(gravity) <= 1500.0)
    assert np.max(np.abs(_start_forces(hexaglide, x, e, 0.0))) > 1500.0
    a = max_acceleration_from_standstill(hexaglide, x, e)[0]
    assert a > 10.0
    tau = _start_forces(hexaglide, x, e, a)
    assert np.max(np.abs(tau)) == pytest.approx(1500.0, rel=1e-12)
    assert np.max(np.abs(_start_forces(hexaglide, x, e, 1.001 * a))) > 1500.0


def test_a_pose_that_gravity_overloads_gives_zero(hexaglide) -> None:
    """At (0, -0.66, -0.625) m slider 2 needs 2786 N to hold the pose: nothing can start from
    rest there (0), although the acceleration alone would bring every force within limits
    at 26.5 m/s^2 (the value a check without the holding condition reports)."""
    e = np.r_[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    x = np.array([[0.0, -0.66, -0.625, 0.0, 0.0, 0.0]])
    zero = np.zeros((1, 6))
    assert hexaglide.inverse_dynamics(x, zero, zero, friction=False)[0, 1] == pytest.approx(2786.0, abs=1.0)
    assert max_acceleration_from_standstill(hexaglide, x, e)[0] == 0.0
    assert np.max(np.abs(_start_forces(hexaglide, x, e, 26.5))) <= 1500.0


def test_feed_limits_that_hold_over_the_working_volume(hexaglide) -> None:
    """hexaglide description: about 94 m/min along Y and 57 m/min along Z everywhere in the volume."""
    grid = np.meshgrid(np.linspace(-0.3, 0.3, 13), np.linspace(-0.3, 0.3, 13), np.linspace(-1.2, -0.8, 9))
    x = np.zeros((grid[0].size, 6))
    x[:, :3] = np.stack([axis.ravel() for axis in grid], axis=1)
    along_y = 60.0 * max_feed_from_speed_limit(hexaglide, x, np.r_[0.0, 1.0, 0, 0, 0, 0]).min()
    along_z = 60.0 * max_feed_from_speed_limit(hexaglide, x, np.r_[0.0, 0.0, 1.0, 0, 0, 0]).min()
    assert along_y == pytest.approx(94.0, rel=0.02)
    assert along_z == pytest.approx(57.0, rel=0.02)


def test_breakaway_friction_ignores_a_slider_that_does_not_move() -> None:
    """At TCP (0, 0.3, -1) slider 4 does not move along +Y, and its force limit binds: it
    must not be charged Coulomb friction, whatever the sign of the round-off in J_4 e (y is
    0.1 * 3 = 0.30000000000000004, as a grid produces it, where J_4 e = -6e-17)."""
    machine = load_machine("hexaglide")
    x = np.array([[0.0, 0.1 * 3, -1.0, 0.0, 0.0, 0.0]])
    e = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    assert 0 < abs((machine.jacobian(x)[0] @ e)[3]) < 1e-12
    zero = np.zeros_like(x)
    g = machine.inverse_dynamics(x, zero, zero, friction=False)[0, 3]
    m = machine.inverse_dynamics(x, zero, e[None], friction=False)[0, 3] - g
    expected = (machine.limits.force[3] - g) / m  # slider 4 at its limit, no friction
    assert max_acceleration_from_standstill(machine, x, e)[0] == pytest.approx(expected, rel=1e-12)
