"""Acceptance checks 2-4 for every built-in machine: Jacobian, power balance, Lagrange.

The reference quantities come from tests/machines/energy.py, which shares no code with the
models' inverse dynamics: body energies from body positions and complex-step velocities.
"""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed import load_machine
from contourfeed.machines import builtin_names

from .energy import actuator_jacobian, energy
from .trajectories import driven, random_poses, random_trajectory, with_rotary_axes

MACHINES = builtin_names() + ("cartesian with A and C",)


def _load(name: str, tmp_path_factory):
    if name == "cartesian with A and C":
        return load_machine(with_rotary_axes(tmp_path_factory.mktemp("machine")))
    return load_machine(name)


@pytest.mark.parametrize("name", MACHINES)
def test_jacobian_matches_finite_differences(name: str, tmp_path_factory) -> None:
    machine = _load(name, tmp_path_factory)
    rng = np.random.default_rng(3)
    x = random_poses(machine, rng, 40)
    analytic = machine.jacobian(x)
    h = 1e-5
    numeric = np.empty_like(analytic)
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        if not driven(machine)[j]:
            numeric[:, :, j] = 0.0  # no actuator moves the orientation
            continue
        # fourth-order central difference: error ~ h^4, rounding ~ 1e-16 / h
        numeric[:, :, j] = (-machine.inverse_kinematics(x + 2 * e) + 8 * machine.inverse_kinematics(x + e)
                            - 8 * machine.inverse_kinematics(x - e) + machine.inverse_kinematics(x - 2 * e)) / (12 * h)
    error = np.max(np.abs(analytic - numeric)) / np.max(np.abs(analytic))
    assert error < 1e-7, error


def _energy_rate(machine, trajectory, t: float, h: float = 1e-3) -> float:
    def total(time: float) -> float:
        x, xd, _ = trajectory(np.array([time]))
        kinetic, potential = energy(machine, x[0], xd[0])
        return kinetic + potential
    return (-total(t + 2 * h) + 8 * total(t + h) - 8 * total(t - h) + total(t - 2 * h)) / (12 * h)


@pytest.mark.parametrize("name", MACHINES)
def test_power_balance(name: str, tmp_path_factory) -> None:
    """sum_i tau_i qdot_i = d/dt (T + V) with friction off (relative 1e-6)."""
    machine = _load(name, tmp_path_factory)
    rng = np.random.default_rng(11)
    power, rate = [], []
    for _ in range(3):
        trajectory = random_trajectory(machine, rng)
        times = rng.uniform(0.0, 2.0, 8)
        x, xd, xdd = trajectory(times)
        tau = machine.inverse_dynamics(x, xd, xdd, friction=False)
        for k, t in enumerate(times):
            qd = actuator_jacobian(machine, x[k]) @ xd[k]
            power.append(tau[k] @ qd)
            rate.append(_energy_rate(machine, trajectory, t))
    power, rate = np.array(power), np.array(rate)
    error = np.max(np.abs(power - rate)) / np.max(np.abs(power))
    assert error < 1e-6, error


def _lagrange_forces(machine, trajectory, t: float, h: float = 1e-3, dx: float = 1e-4) -> np.ndarray:
    """J^-T (d/dt dT/dxd - dT/dx + dV/dx) by numerical differentiation of T(x, xd), V(x)."""
    def momentum(time: float) -> np.ndarray:
        x, xd, _ = trajectory(np.array([time]))
        # T is quadratic in xd: the central difference is exact for any step
        return np.array([(energy(machine, x[0], xd[0] + 0.1 * e)[0] - energy(machine, x[0], xd[0] - 0.1 * e)[0]) / 0.2
                         for e in np.eye(6)])
    dmomentum = (-momentum(t + 2 * h) + 8 * momentum(t + h) - 8 * momentum(t - h) + momentum(t - 2 * h)) / (12 * h)
    x, xd, _ = trajectory(np.array([t]))
    x, xd = x[0], xd[0]

    def lagrangian(pose: np.ndarray) -> float:
        kinetic, potential = energy(machine, pose, xd)
        return kinetic - potential
    dlagrangian = np.array([(-lagrangian(x + 2 * dx * e) + 8 * lagrangian(x + dx * e) - 8 * lagrangian(x - dx * e)
                             + lagrangian(x - 2 * dx * e)) / (12 * dx) for e in np.eye(6)])
    generalised = dmomentum - dlagrangian
    jacobian = actuator_jacobian(machine, x)
    return np.linalg.lstsq(jacobian.T, generalised, rcond=None)[0]


@pytest.mark.parametrize("name", MACHINES)
def test_lagrange_cross_check(name: str, tmp_path_factory) -> None:
    """tau = J^-T (d/dt dT/dxd - dT/dx + dV/dx) with friction off (relative 1e-5)."""
    machine = _load(name, tmp_path_factory)
    rng = np.random.default_rng(5)
    expected, actual = [], []
    for _ in range(2):
        trajectory = random_trajectory(machine, rng)
        times = rng.uniform(0.0, 2.0, 4)
        x, xd, xdd = trajectory(times)
        actual.append(machine.inverse_dynamics(x, xd, xdd, friction=False))
        expected.append(np.array([_lagrange_forces(machine, trajectory, t) for t in times]))
    actual, expected = np.concatenate(actual), np.concatenate(expected)
    error = np.max(np.abs(actual - expected)) / np.max(np.abs(expected))
    assert error < 1e-5, error


@pytest.mark.parametrize("name", ["hexaglide", "hexapod"])
def test_round_trip_inverse_forward_inverse(name: str) -> None:
    """IK -> forward kinematics (Newton) -> IK on random poses with rotations: 1e-10 m."""
    from contourfeed.machines.forward import forward_kinematics

    machine = load_machine(name)
    x = random_poses(machine, np.random.default_rng(4), 100, max_angle_deg=10.0)
    q = machine.inverse_kinematics(x)
    assert np.max(np.abs(machine.inverse_kinematics(forward_kinematics(machine, q)) - q)) < 1e-10


@pytest.mark.parametrize("name", MACHINES + ("plug-in point mass",))
def test_motion_and_forces_is_actuator_motion_and_inverse_dynamics(name: str, tmp_path_factory) -> None:
    """Verification asks for the actuator motion and the forces in one call (the motion computed
    once where the machine can): the same numbers, to the bit, as the two calls."""
    from contourfeed.machines.base import motion_and_forces

    if name == "plug-in point mass":
        machine = load_machine("tests.machines.test_definitions:PointMassMachine")
    else:
        machine = _load(name, tmp_path_factory)
    rng = np.random.default_rng(11)
    x = random_poses(machine, rng, 50)
    xd, xdd = rng.normal(size=(2, 50, 6)) * 0.3
    qd, qdd, tau = motion_and_forces(machine, x, xd, xdd)
    _, qd_ref, qdd_ref = machine.actuator_motion(x, xd, xdd)
    assert np.array_equal(qd, qd_ref)
    assert np.array_equal(qdd, qdd_ref)
    assert np.array_equal(tau, machine.inverse_dynamics(x, xd, xdd, friction=False))
    # and the friction is what inverse_dynamics adds on top
    assert np.array_equal(machine.inverse_dynamics(x, xd, xdd), tau + machine.friction.force(qd_ref))
