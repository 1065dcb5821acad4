"""A Stewart-Gough hexapod (6-UPS): six struts of variable length between base and platform.

Strut i joins the base joint ``B_i`` (universal joint, world frame) with the platform joint
``P_i = p + R b_i`` (spherical joint); the actuators are the strut lengths ``q_i = |P_i - B_i|``.
Each strut is a cylinder (on the base side, centre of mass at ``e_c`` from ``B_i``) and a
piston (on the platform side, centre of mass at ``e_p`` from ``P_i``) sliding in it; both turn
with the strut, without spin about its axis (the universal joint stops it), so only their
transverse inertia about their centres of mass matters.

Dynamics by virtual power: each strut's inertial and gravity loads reduce to a force at its
platform joint, ``F_P = F_p + (I - u u^T)(e_c F_c - e_p F_p)/q + (N x u)/q``, with the
cylinder's and piston's d'Alembert forces ``F_c``, ``F_p`` and their moment ``N``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contourfeed.machines.base import (
    ActuatorLimits, BoolArray, Box, FloatArray, Friction, freeze_arrays, as_poses, raise_unreachable,
)
from contourfeed.machines.pkm import pose_jacobian, project_wrench
from contourfeed.machines.rigid import (
    RigidBody, body_wrench_about_tcp, cross, dot, platform_point_motion, platform_points,
)


@dataclass(frozen=True, eq=False)
class Hexapod:
    """A 6-UPS Stewart-Gough platform.

    Parameters
    ----------
    name, actuator_names, limits, friction, working_volume, home_pose
        As in the machine protocol; ``limits.travel_min/max`` are the strut length range (m).
    base_joints : (6, 3) array
        B_i in the world frame, m.
    platform_joints : (6, 3) array
        b_i in the platform frame, m.
    tcp : (3,) array
        TCP in the platform frame, m.
    platform : RigidBody
        Centre of mass in the platform frame (m), inertia about it (kg m^2).
    cylinder_mass, piston_mass : float
        kg, per strut.
    cylinder_com : float
        Distance of the cylinder's centre of mass from the base joint along the strut, m.
    piston_com : float
        Distance of the piston's centre of mass from the platform joint along the strut, m.
    cylinder_inertia, piston_inertia : float
        Transverse moments of inertia about their centres of mass, kg m^2.
    gravity : float
        m/s^2 along -Z.
    """

    name: str
    actuator_names: tuple[str, ...]
    limits: ActuatorLimits
    friction: Friction
    working_volume: Box
    home_pose: FloatArray
    base_joints: FloatArray
    platform_joints: FloatArray
    tcp: FloatArray
    platform: RigidBody
    cylinder_mass: float
    piston_mass: float
    cylinder_com: float
    piston_com: float
    cylinder_inertia: float
    piston_inertia: float
    gravity: float = 9.81

    accepts_stacked_motion = True

    def __post_init__(self) -> None:
        freeze_arrays(self)

    def _joints_from_tcp(self) -> FloatArray:
        return self.platform_joints - self.tcp

    def _struts(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Platform joint offsets from the TCP, strut vectors d = P - B (N, 6, 3), lengths (N, 6)."""
        joints, offset = platform_points(x, self._joints_from_tcp())
        strut = joints - self.base_joints
        return offset, strut, np.sqrt(dot(strut, strut))

    def reachable(self, x: FloatArray) -> BoolArray:
        """(N, 6) mask: strut length within its range (any length if no range is given)."""
        _, _, length = self._struts(as_poses(x))
        ok = length > 0.0
        if self.limits.travel_min is not None:
            ok &= length >= self.limits.travel_min
        if self.limits.travel_max is not None:
            ok &= length <= self.limits.travel_max
        return ok

    def _solve(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        offset, strut, length = self._struts(x)
        ok = self.reachable(x)
        if not ok.all():
            point, i = np.argwhere(~ok)[0]
            raise_unreachable(self.name, self.actuator_names, x, ok,
                              f"strut {i + 1} length {length[point, i]:.6g} m is outside "
                              f"[{self.limits.travel_min[i]:g}, {self.limits.travel_max[i]:g}] m")
        return offset, strut, length

    def inverse_kinematics(self, x: FloatArray) -> FloatArray:
        """Strut lengths q (N, 6), m."""
        return self._solve(as_poses(x))[2]

    @staticmethod
    def _twist_jacobian(offset: FloatArray, unit: FloatArray) -> FloatArray:
        return np.concatenate((unit, cross(offset, unit)), axis=-1)

    def twist_jacobian(self, x: FloatArray) -> FloatArray:
        """J_t (N, 6, 6): row i is ``(u_i, r_i x u_i)``."""
        offset, strut, length = self._solve(as_poses(x))
        return self._twist_jacobian(offset, strut / length[..., None])

    def jacobian(self, x: FloatArray) -> FloatArray:
        """J (N, 6, 6) with ``qdot = J @ xdot`` (pose coordinates)."""
        x = as_poses(x)
        return pose_jacobian(self.twist_jacobian(x), x)

    def _motion(self, x: FloatArray, xd: FloatArray, xdd: FloatArray):  # noqa: ANN202
        offset, strut, length = self._solve(x)
        unit = strut / length[..., None]
        points, _, _ = platform_point_motion(x, xd, xdd, self._joints_from_tcp())
        qd = dot(unit, points.velocity)
        unit_rate = (points.velocity - qd[..., None] * unit) / length[..., None]
        qdd = dot(unit, points.acceleration) + length * dot(unit_rate, unit_rate)
        unit_accel = (points.acceleration - qdd[..., None] * unit
                      - 2.0 * qd[..., None] * unit_rate) / length[..., None]
        return offset, unit, length, points, qd, qdd, unit_accel

    def actuator_motion(
        self, x: FloatArray, xd: FloatArray, xdd: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Strut lengths, their rates and accelerations, each (..., N, 6) (m, m/s, m/s^2)."""
        x = as_poses(x)
        _, _, q, _, qd, qdd, _ = self._motion(x, np.asarray(xd, float), np.asarray(xdd, float))
        return np.broadcast_to(q, qd.shape), qd, qdd

    def inverse_dynamics(
        self, x: FloatArray, xd: FloatArray, xdd: FloatArray, friction: bool = True
    ) -> FloatArray:
        """Strut forces tau (..., N, 6) in N (positive pushes the platform away from the base)."""
        x = as_poses(x)
        xd, xdd = np.asarray(xd, float), np.asarray(xdd, float)
        motion = self._motion(x, xd, xdd)
        tau = self._forces(x, xd, xdd, motion)
        if friction:
            tau = tau + self.friction.force(motion[4])
        return tau

    def motion_and_forces(self, x: FloatArray, xd: FloatArray,
                          xdd: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Strut rates, accelerations and forces without friction, each (..., N, 6): the numbers
        of :meth:`actuator_motion` and ``inverse_dynamics(friction=False)``, the motion computed
        once (see :func:`contourfeed.machines.base.motion_and_forces`)."""
        x = as_poses(x)
        xd, xdd = np.asarray(xd, float), np.asarray(xdd, float)
        motion = self._motion(x, xd, xdd)
        return motion[4], motion[5], self._forces(x, xd, xdd, motion)

    def _forces(self, x: FloatArray, xd: FloatArray, xdd: FloatArray, motion) -> FloatArray:  # noqa: ANN001
        """Strut forces without friction (..., N, 6) from :meth:`_motion`'s result."""
        offset, unit, length, points, _, _, unit_accel = motion
        g = np.array([0.0, 0.0, -self.gravity])
        cylinder = self.cylinder_mass * (self.cylinder_com * unit_accel - g)
        piston = self.piston_mass * (points.acceleration - self.piston_com * unit_accel - g)
        moment = (self.cylinder_inertia + self.piston_inertia) * cross(unit, unit_accel)
        lever = self.cylinder_com * cylinder - self.piston_com * piston
        lever = lever - dot(lever, unit)[..., None] * unit
        at_joint = piston + (lever + cross(moment, unit)) / length[..., None]
        force, torque = body_wrench_about_tcp(self.platform_from_tcp, x, xd, xdd, g)
        force = force + at_joint.sum(axis=-2)
        torque = torque + cross(offset, at_joint).sum(axis=-2)
        return project_wrench(self.name, x, self._twist_jacobian(offset, unit), force, torque)

    @property
    def platform_from_tcp(self) -> RigidBody:
        """The platform body with its centre of mass relative to the TCP (m)."""
        return RigidBody(self.platform.mass, self.platform.center_of_mass - self.tcp,
                         self.platform.inertia)
