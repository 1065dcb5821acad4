"""A serial Cartesian machine: an XYZ gantry with moving masses per axis, optional rotary axes.

The X stage carries Y, which carries Z: ``tau_x = (m_x + m_y + m_z) xdd``,
``tau_y = (m_y + m_z) ydd``, ``tau_z = m_z (zdd + g)``. Optional rotary axes A, B, C drive the
pose angles directly (``q = a``, ...), each a separate inertia (coupling between rotary axes
is neglected). The kinematics are linear, so this machine is the sanity reference on which
model-based and conventional limits coincide.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from contourfeed.errors import KinematicsError
from contourfeed.machines.base import (
    ActuatorLimits, BoolArray, Box, FloatArray, Friction, freeze_arrays, as_poses, format_pose, raise_unreachable,
)

ROTARY = "ABC"


@dataclass(frozen=True, eq=False)
class Cartesian:
    """An XYZ gantry with optional rotary axes.

    Parameters
    ----------
    name, actuator_names, limits, friction, working_volume, home_pose
        As in the machine protocol (actuators X, Y, Z, then the rotary axes).
    stage_masses : (3,) array
        Mass of the X stage alone (bridge), the Y stage alone (carriage), the Z stage (ram
        with spindle), kg.
    rotary_axes : tuple of str
        Subset of "A", "B", "C", in that order.
    rotary_inertia : (r,) array
        Moment of inertia about each rotary axis, kg m^2.
    gravity : float
        m/s^2 along -Z.
    """

    name: str
    actuator_names: tuple[str, ...]
    limits: ActuatorLimits
    friction: Friction
    working_volume: Box
    home_pose: FloatArray
    stage_masses: FloatArray
    rotary_axes: tuple[str, ...] = ()
    rotary_inertia: FloatArray = field(default_factory=lambda: np.zeros(0))
    gravity: float = 9.81

    accepts_stacked_motion = True

    def __post_init__(self) -> None:
        freeze_arrays(self)

    @property
    def coordinate_indices(self) -> list[int]:
        """Pose coordinate driven by each actuator."""
        return [0, 1, 2] + [3 + ROTARY.index(axis) for axis in self.rotary_axes]

    @property
    def moving_masses(self) -> FloatArray:
        """Inertia each actuator moves: kg (linear), kg m^2 (rotary)."""
        mx, my, mz = self.stage_masses
        return np.r_[mx + my + mz, my + mz, mz, self.rotary_inertia]

    def reachable(self, x: FloatArray) -> BoolArray:
        """(N, n) mask: each axis within its travel."""
        q = as_poses(x)[:, self.coordinate_indices]
        ok = np.ones(q.shape, dtype=bool)
        if self.limits.travel_min is not None:
            ok &= q >= self.limits.travel_min
        if self.limits.travel_max is not None:
            ok &= q <= self.limits.travel_max
        return ok

    def inverse_kinematics(self, x: FloatArray) -> FloatArray:
        """Axis positions q (N, n): m, and rad for rotary axes."""
        x = as_poses(x)
        fixed = [3 + i for i, axis in enumerate(ROTARY) if axis not in self.rotary_axes]
        tilted = np.abs(x[:, fixed]) > 1e-12
        if tilted.any():
            point, column = np.argwhere(tilted)[0]
            raise KinematicsError(f"{self.name}: pose {point} {format_pose(x[point])} needs a rotation about "
                                  f"{'XYZ'[fixed[column] - 3]}, but the machine has no {ROTARY[fixed[column] - 3]} axis")
        ok = self.reachable(x)
        if not ok.all():
            raise_unreachable(self.name, self.actuator_names, x, ok, "outside its travel")
        return x[:, self.coordinate_indices].copy()

    def jacobian(self, x: FloatArray) -> FloatArray:
        """J (N, n, 6): a selection of pose coordinates."""
        x = as_poses(x)
        selection = np.zeros((len(self.coordinate_indices), 6))
        selection[np.arange(len(self.coordinate_indices)), self.coordinate_indices] = 1.0
        return np.broadcast_to(selection, (len(x),) + selection.shape).copy()

    def actuator_motion(
        self, x: FloatArray, xd: FloatArray, xdd: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Axis positions, speeds and accelerations, each (..., N, n)."""
        q = self.inverse_kinematics(x)
        index = self.coordinate_indices
        qd, qdd = np.asarray(xd, float)[..., index], np.asarray(xdd, float)[..., index]
        return np.broadcast_to(q, qd.shape), qd, qdd

    def inverse_dynamics(
        self, x: FloatArray, xd: FloatArray, xdd: FloatArray, friction: bool = True
    ) -> FloatArray:
        """Axis forces (N) and torques (N m), (..., N, n); gravity on Z."""
        _, qd, qdd = self.actuator_motion(x, xd, xdd)
        tau = self.moving_masses * qdd
        tau[..., 2] += self.stage_masses[2] * self.gravity
        if friction:
            tau = tau + self.friction.force(qd)
        return tau
