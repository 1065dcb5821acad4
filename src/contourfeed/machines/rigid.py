"""Rigid-body kinematics shared by the models: orientation, angular rates, platform motion.

Pose angles are fixed-axis X-Y-Z angles (a, b, c), ``R = Rz(c) @ Ry(b) @ Rx(a)``. Motion arrays
(velocities, accelerations) may carry extra leading axes in front of the N poses, e.g.
(K, N, 6), so that several motions at the same poses share the pose-dependent work.
Vectors sit on the last axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contourfeed.machines.base import FloatArray


def cross(u: FloatArray, v: FloatArray) -> FloatArray:
    """Cross product over the last axis, with broadcasting (faster than ``np.cross``)."""
    u0, u1, u2 = u[..., 0], u[..., 1], u[..., 2]
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    return np.stack((u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0), axis=-1)


def dot(u: FloatArray, v: FloatArray) -> FloatArray:
    """Dot product over the last axis, with broadcasting."""
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def rotation_matrix(angles: FloatArray) -> FloatArray:
    """``R = Rz(c) Ry(b) Rx(a)`` for angles (..., 3) in rad; returns (..., 3, 3)."""
    a, b, c = angles[..., 0], angles[..., 1], angles[..., 2]
    sa, ca, sb, cb, sc, cc = np.sin(a), np.cos(a), np.sin(b), np.cos(b), np.sin(c), np.cos(c)
    rows = (
        (cc * cb, cc * sb * sa - sc * ca, cc * sb * ca + sc * sa),
        (sc * cb, sc * sb * sa + cc * ca, sc * sb * ca - cc * sa),
        (-sb, cb * sa, cb * ca),
    )
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def angular_velocity(angles: FloatArray, rates: FloatArray) -> FloatArray:
    """World-frame angular velocity (..., 3) for angle rates (..., 3) (rad/s).

    ``omega = cdot e_z + bdot Rz(c) e_y + adot Rz(c) Ry(b) e_x``.
    """
    b, c = angles[..., 1], angles[..., 2]
    sb, cb, sc, cc = np.sin(b), np.cos(b), np.sin(c), np.cos(c)
    ad, bd, cd = rates[..., 0], rates[..., 1], rates[..., 2]
    return np.stack((cc * cb * ad - sc * bd, sc * cb * ad + cc * bd, -sb * ad + cd), axis=-1)


def angular_rate_matrix(angles: FloatArray) -> FloatArray:
    """E (..., 3, 3) with ``omega = E @ (adot, bdot, cdot)``."""
    b, c = angles[..., 1], angles[..., 2]
    sb, cb, sc, cc = np.sin(b), np.cos(b), np.sin(c), np.cos(c)
    zero, one = np.zeros_like(b), np.ones_like(b)
    rows = ((cc * cb, -sc, zero), (sc * cb, cc, zero), (-sb, zero, one))
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def angular_acceleration(angles: FloatArray, rates: FloatArray, accels: FloatArray) -> FloatArray:
    """World-frame angular acceleration ``E @ thetadd + Edot @ thetad`` (..., 3), rad/s^2."""
    b, c = angles[..., 1], angles[..., 2]
    sb, cb, sc, cc = np.sin(b), np.cos(b), np.sin(c), np.cos(c)
    ad, bd, cd = rates[..., 0], rates[..., 1], rates[..., 2]
    add, bdd, cdd = accels[..., 0], accels[..., 1], accels[..., 2]
    return np.stack((
        cc * cb * add - sc * bdd + ad * (-sc * cd * cb - cc * sb * bd) - bd * cc * cd,
        sc * cb * add + cc * bdd + ad * (cc * cd * cb - sc * sb * bd) - bd * sc * cd,
        -sb * add + cdd - ad * cb * bd,
    ), axis=-1)


@dataclass(frozen=True)
class PointMotion:
    """Positions, velocities and accelerations of points fixed to the platform.

    Attributes
    ----------
    position : (N, m, 3) array
        World positions, m.
    offset : (N, m, 3) array
        Position relative to the TCP, m.
    velocity, acceleration : (..., N, m, 3) arrays
        m/s and m/s^2.
    """

    position: FloatArray
    offset: FloatArray
    velocity: FloatArray
    acceleration: FloatArray


def platform_points(x: FloatArray, points_from_tcp: FloatArray) -> tuple[FloatArray, FloatArray]:
    """World positions (N, m, 3) and TCP offsets (N, m, 3) of platform points.

    ``points_from_tcp`` (m, 3): the points in the platform frame relative to the TCP, m.
    """
    rotation = rotation_matrix(x[:, 3:6])
    offset = points_from_tcp @ np.swapaxes(rotation, -1, -2)  # (N, m, 3); matmul beats einsum here
    return x[:, None, 0:3] + offset, offset


def platform_point_motion(
    x: FloatArray, xd: FloatArray, xdd: FloatArray, points_from_tcp: FloatArray
) -> tuple[PointMotion, FloatArray, FloatArray]:
    """Motion of platform points and the platform's angular velocity and acceleration.

    Parameters
    ----------
    x : (N, 6) poses; xd, xdd : (..., N, 6) pose velocities and accelerations.
    points_from_tcp : (m, 3) points in the platform frame relative to the TCP, m.

    Returns
    -------
    points : PointMotion
    omega, alpha : (..., N, 3) angular velocity (rad/s) and acceleration (rad/s^2), world frame.
    """
    position, offset = platform_points(x, points_from_tcp)
    angles = x[:, 3:6]
    omega = angular_velocity(angles, xd[..., 3:6])
    alpha = angular_acceleration(angles, xd[..., 3:6], xdd[..., 3:6])
    w = omega[..., None, :]
    velocity = xd[..., None, 0:3] + cross(w, offset)
    acceleration = (xdd[..., None, 0:3] + cross(alpha[..., None, :], offset)
                    + cross(w, cross(w, offset)))
    return PointMotion(position, offset, velocity, acceleration), omega, alpha


@dataclass(frozen=True)
class RigidBody:
    """A rigid body's inertia.

    Parameters
    ----------
    mass : float
        kg.
    center_of_mass : (3,) array
        In the body (platform) frame relative to the TCP, m.
    inertia : (3, 3) array
        About the centre of mass, in body axes, kg m^2.
    """

    mass: float
    center_of_mass: FloatArray
    inertia: FloatArray


def body_wrench_about_tcp(
    body: RigidBody, x: FloatArray, xd: FloatArray, xdd: FloatArray, gravity: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Inertial and gravity load of a platform-fixed rigid body, reduced to the TCP.

    Returns the force ``m (a_c - g)`` (..., N, 3) in N and the moment about the TCP
    ``r_c x m (a_c - g) + I alpha + omega x I omega`` (..., N, 3) in N m: the load that the
    platform's supports must supply (d'Alembert).
    """
    com, omega, alpha = platform_point_motion(x, xd, xdd, body.center_of_mass[None, :])
    rotation = rotation_matrix(x[:, 3:6])
    inertia_world = rotation @ body.inertia @ np.swapaxes(rotation, -1, -2)
    force = body.mass * (com.acceleration[..., 0, :] - gravity)
    spin = ((inertia_world @ alpha[..., None])[..., 0]
            + cross(omega, (inertia_world @ omega[..., None])[..., 0]))
    return force, cross(com.offset[:, 0, :], force) + spin
