"""Kinetic and potential energy of the built-in machines from body positions and velocities.

Deliberately independent of the models' inverse-dynamics code: own rotation matrices (as a
product of elementary rotations), own inverse kinematics, body velocities by complex-step
differentiation of body positions (exact to rounding), rods as Gauss-point masses. Written
with plain numpy so that complex poses pass through.
"""

from __future__ import annotations

import numpy as np

STEP = 1e-30  # complex step


def rotation(angles: np.ndarray) -> np.ndarray:
    a, b, c = angles
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


def platform_bodies(machine, pose: np.ndarray) -> dict:
    """Platform rotation, its centre of mass and platform joints for one pose (6,)."""
    r = rotation(pose[3:6])
    origin = pose[0:3] - r @ machine.tcp
    return {"R": r, "com": origin + r @ machine.platform.center_of_mass,
            "joints": origin + machine.platform_joints @ r.T}


def hexaglide_bodies(machine, pose: np.ndarray) -> dict:
    bodies = platform_bodies(machine, pose)
    joints = bodies["joints"]
    rails = machine.rails
    q = joints[:, 0] + machine.branches * np.sqrt(
        machine.strut_length**2 - (joints[:, 1] - rails[:, 0]) ** 2 - (joints[:, 2] - rails[:, 1]) ** 2)
    bodies["q"] = q
    bodies["sliders"] = np.stack([q, rails[:, 0] + 0 * q, rails[:, 1] + 0 * q], axis=1)
    return bodies


def hexapod_bodies(machine, pose: np.ndarray) -> dict:
    bodies = platform_bodies(machine, pose)
    strut = bodies["joints"] - machine.base_joints
    length = np.sqrt(np.sum(strut * strut, axis=1))
    u = strut / length[:, None]
    bodies["q"] = length
    bodies["u"] = u
    bodies["cylinders"] = machine.base_joints + machine.cylinder_com * u
    bodies["pistons"] = bodies["joints"] - machine.piston_com * u
    return bodies


def _velocity(bodies_of, machine, pose, rate):
    """Complex-step derivative of every body quantity along ``rate``."""
    moved = bodies_of(machine, pose.astype(complex) + 1j * STEP * rate)
    return {k: np.imag(v) / STEP for k, v in moved.items()}, {k: np.real(v) for k, v in moved.items()}


def _platform_energy(machine, pos, vel):
    r, rd = pos["R"], vel["R"]
    skew = rd @ r.T
    omega = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
    inertia = r @ machine.platform.inertia @ r.T
    mass = machine.platform.mass
    kinetic = 0.5 * mass * vel["com"] @ vel["com"] + 0.5 * omega @ inertia @ omega
    return kinetic, mass * machine.gravity * pos["com"][2]


GAUSS = (0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0))


def hexaglide_energy(machine, pose: np.ndarray, rate: np.ndarray) -> tuple[float, float]:
    """(T, V) in J for one pose (6,) and pose velocity (6,)."""
    vel, pos = _velocity(hexaglide_bodies, machine, pose, rate)
    kinetic, potential = _platform_energy(machine, pos, vel)
    kinetic += 0.5 * machine.slider_mass * np.sum(vel["sliders"] ** 2)
    for lam in GAUSS:  # a uniform rod as two Gauss-point masses (exact for |v|^2 linear in lam)
        v = (1 - lam) * vel["sliders"] + lam * vel["joints"]
        kinetic += 0.5 * 0.5 * machine.strut_mass * np.sum(v * v)
    potential += machine.gravity * machine.strut_mass * np.sum(0.5 * (pos["sliders"][:, 2] + pos["joints"][:, 2]))
    potential += machine.gravity * machine.slider_mass * np.sum(pos["sliders"][:, 2])
    return kinetic, potential


def hexapod_energy(machine, pose: np.ndarray, rate: np.ndarray) -> tuple[float, float]:
    vel, pos = _velocity(hexapod_bodies, machine, pose, rate)
    kinetic, potential = _platform_energy(machine, pos, vel)
    spin = np.sum(vel["u"] ** 2, axis=1)  # |omega_strut|^2 = |du/dt|^2 (no spin about the axis)
    kinetic += 0.5 * machine.cylinder_mass * np.sum(vel["cylinders"] ** 2)
    kinetic += 0.5 * machine.piston_mass * np.sum(vel["pistons"] ** 2)
    kinetic += 0.5 * (machine.cylinder_inertia + machine.piston_inertia) * np.sum(spin)
    potential += machine.gravity * (machine.cylinder_mass * np.sum(pos["cylinders"][:, 2])
                                    + machine.piston_mass * np.sum(pos["pistons"][:, 2]))
    return kinetic, potential


def cartesian_energy(machine, pose: np.ndarray, rate: np.ndarray) -> tuple[float, float]:
    mx, my, mz = machine.stage_masses
    v = rate[0:3]
    kinetic = 0.5 * (mx * v[0] ** 2 + my * (v[0] ** 2 + v[1] ** 2) + mz * (v @ v))
    for axis, inertia in zip(machine.rotary_axes, machine.rotary_inertia):
        kinetic += 0.5 * inertia * rate[3 + "ABC".index(axis)] ** 2
    return kinetic, mz * machine.gravity * pose[2]


def actuators(machine, pose: np.ndarray) -> np.ndarray:
    """Actuator positions (n,) by the independent kinematics above (complex poses pass)."""
    kind = type(machine).__name__
    if kind == "Hexaglide":
        return hexaglide_bodies(machine, pose)["q"]
    if kind == "Hexapod":
        return hexapod_bodies(machine, pose)["q"]
    return pose[machine.coordinate_indices]


def energy(machine, pose, rate):
    kind = type(machine).__name__
    return {"Hexaglide": hexaglide_energy, "Hexapod": hexapod_energy,
            "Cartesian": cartesian_energy}[kind](machine, pose, rate)


def actuator_jacobian(machine, pose: np.ndarray) -> np.ndarray:
    """J (n, 6) of the independent kinematics by complex step."""
    columns = [np.imag(actuators(machine, pose.astype(complex) + 1j * STEP * e)) / STEP for e in np.eye(6)]
    return np.stack(columns, axis=1)
