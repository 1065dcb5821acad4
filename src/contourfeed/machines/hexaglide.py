"""The Hexaglide: six constant-length struts whose base points glide on parallel rails.

Geometry, masses and limits are parameters (see ``data/hexaglide.toml``); the default values
are the assumptions of the project's Hexaglide description. Strut i joins slider i at
``A_i = (q_i, y_i, z_i)`` on its rail (parallel to X) with the platform joint
``P_i = p + R b_i``; ``|P_i - A_i| = L``. The slider's position is
``q_i = P_ix + sigma_i sqrt(L^2 - (P_iy - y_i)^2 - (P_iz - z_i)^2)``.

Dynamics by virtual power: platform (mass, centre-of-mass offset, inertia), sliders (moving
along X only), struts as uniform slender rods (inertia ``(m L^2/12)(I - u u^T)``, no spin).
A uniform rod is a line of point masses, so its inertial and gravity load reduces exactly to
its two ends by the consistent mass matrix: ``F_A = m (a_A/3 + a_P/6 - g/2)`` on the slider
end and ``F_P = m (a_A/6 + a_P/3 - g/2)`` on the platform end.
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
class Hexaglide:
    """A Hexaglide parallel kinematic machine (six sliders on rails parallel to X).

    Parameters
    ----------
    name : str
    actuator_names : tuple of 6 str
    limits : ActuatorLimits
        Slider speed (m/s), force (N), travel (m).
    friction : Friction
        Slider Coulomb (N) and viscous (N s/m) friction.
    working_volume : Box
        m.
    home_pose : (6,) array
        m, rad.
    strut_length : float
        L, m.
    rails : (6, 2) array
        (y, z) of each strut's rail, m.
    platform_joints : (6, 3) array
        b_i in the platform frame, m.
    branches : (6,) array of +-1
        sigma_i: +1 puts the slider at larger X than its platform joint.
    tcp : (3,) array
        TCP in the platform frame, m.
    platform : RigidBody
        Platform and spindle; centre of mass in the platform frame (m), inertia about it (kg m^2).
    slider_mass : float
        kg.
    strut_mass : float
        kg.
    gravity : float
        m/s^2, along -Z.
    """

    name: str
    actuator_names: tuple[str, ...]
    limits: ActuatorLimits
    friction: Friction
    working_volume: Box
    home_pose: FloatArray
    strut_length: float
    rails: FloatArray
    platform_joints: FloatArray
    branches: FloatArray
    tcp: FloatArray
    platform: RigidBody
    slider_mass: float
    strut_mass: float
    gravity: float = 9.81

    #: inverse_dynamics accepts motions with a leading stack axis (K, N, 6).
    accepts_stacked_motion = True

    def __post_init__(self) -> None:
        freeze_arrays(self)

    # --- kinematics -------------------------------------------------------------------------
    def _joints_from_tcp(self) -> FloatArray:
        return self.platform_joints - self.tcp

    def _radicand(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        joints, offset = platform_points(x, self._joints_from_tcp())
        dy = joints[..., 1] - self.rails[:, 0]
        dz = joints[..., 2] - self.rails[:, 1]
        return joints, offset, self.strut_length**2 - dy * dy - dz * dz

    def reachable(self, x: FloatArray) -> BoolArray:
        """(N, n) mask: strut i reaches its rail (positive radicand) within slider travel."""
        joints, _, radicand = self._radicand(as_poses(x))
        return self._reachable(joints, radicand)

    def _reachable(self, joints: FloatArray, radicand: FloatArray) -> BoolArray:
        ok = radicand > 0.0
        q = joints[..., 0] + self.branches * np.sqrt(np.where(ok, radicand, 0.0))
        if self.limits.travel_min is not None:
            ok &= q >= self.limits.travel_min
        if self.limits.travel_max is not None:
            ok &= q <= self.limits.travel_max
        return ok

    def _solve(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Joints P (N, 6, 3), offsets r = P - TCP, slider positions q (N, 6), struts d = P - A."""
        joints, offset, radicand = self._radicand(x)
        ok = self._reachable(joints, radicand)
        if not ok.all():
            point, strut = np.argwhere(~ok)[0]
            if radicand[point, strut] <= 0.0:
                why = (f"strut {strut + 1} cannot reach its rail "
                       f"(L^2 - dy^2 - dz^2 = {radicand[point, strut]:.4g} m^2 <= 0)")
            else:
                slider = joints[point, strut, 0] + self.branches[strut] * np.sqrt(radicand[point, strut])
                why = (f"slider position {slider:.6g} m is outside the travel "
                       f"[{self.limits.travel_min[strut]:g}, {self.limits.travel_max[strut]:g}] m")
            raise_unreachable(self.name, self.actuator_names, x, ok, why)
        root = np.sqrt(radicand)
        q = joints[..., 0] + self.branches * root
        strut = np.stack((-self.branches * root, joints[..., 1] - self.rails[:, 0],
                          joints[..., 2] - self.rails[:, 1]), axis=-1)
        return joints, offset, q, strut

    def inverse_kinematics(self, x: FloatArray) -> FloatArray:
        """Slider positions q (N, 6), m."""
        return self._solve(as_poses(x))[2]

    def twist_jacobian(self, x: FloatArray) -> FloatArray:
        """J_t (N, 6, 6): ``qdot = J_t @ (v_tcp, omega)``; row i is ``(d_i, r_i x d_i) / d_ix``."""
        x = as_poses(x)
        _, offset, _, strut = self._solve(x)
        return self._twist_jacobian(offset, strut)

    @staticmethod
    def _twist_jacobian(offset: FloatArray, strut: FloatArray) -> FloatArray:
        return np.concatenate((strut, cross(offset, strut)), axis=-1) / strut[..., 0:1]

    def jacobian(self, x: FloatArray) -> FloatArray:
        """J (N, 6, 6) with ``qdot = J @ xdot`` (pose coordinates)."""
        x = as_poses(x)
        return pose_jacobian(self.twist_jacobian(x), x)

    def _motion(self, x: FloatArray, xd: FloatArray, xdd: FloatArray):  # noqa: ANN202
        _, offset, q, strut = self._solve(x)
        points, omega, alpha = platform_point_motion(x, xd, xdd, self._joints_from_tcp())
        qd = dot(strut, points.velocity) / strut[..., 0]
        strut_rate = points.velocity.copy()
        strut_rate[..., 0] -= qd
        qdd = (dot(strut, points.acceleration) + dot(strut_rate, strut_rate)) / strut[..., 0]
        return offset, strut, points, q, qd, qdd

    def actuator_motion(
        self, x: FloatArray, xd: FloatArray, xdd: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Slider positions, speeds and accelerations, each (..., N, 6) (m, m/s, m/s^2)."""
        x = as_poses(x)
        _, _, _, q, qd, qdd = self._motion(x, np.asarray(xd, float), np.asarray(xdd, float))
        return np.broadcast_to(q, qd.shape), qd, qdd

    # --- dynamics ---------------------------------------------------------------------------
    def inverse_dynamics(
        self, x: FloatArray, xd: FloatArray, xdd: FloatArray, friction: bool = True
    ) -> FloatArray:
        """Slider forces tau (..., N, 6) in N for poses x (N, 6) and motions (..., N, 6).

        Gravity is included; with ``friction`` the sliders' ``coulomb * sign(qd) + viscous * qd``.
        """
        x = as_poses(x)
        xd, xdd = np.asarray(xd, float), np.asarray(xdd, float)
        motion = self._motion(x, xd, xdd)
        tau = self._forces(x, xd, xdd, motion)
        if friction:
            tau = tau + self.friction.force(motion[4])
        return tau

    def motion_and_forces(self, x: FloatArray, xd: FloatArray,
                          xdd: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Slider speeds, accelerations and forces without friction, each (..., N, 6): the
        numbers of :meth:`actuator_motion` and ``inverse_dynamics(friction=False)``, the motion
        computed once (see :func:`contourfeed.machines.base.motion_and_forces`)."""
        x = as_poses(x)
        xd, xdd = np.asarray(xd, float), np.asarray(xdd, float)
        motion = self._motion(x, xd, xdd)
        return motion[4], motion[5], self._forces(x, xd, xdd, motion)

    def _forces(self, x: FloatArray, xd: FloatArray, xdd: FloatArray, motion) -> FloatArray:  # noqa: ANN001
        """Slider forces without friction (..., N, 6) from :meth:`_motion`'s result."""
        offset, strut, points, _, _, qdd = motion
        g = np.array([0.0, 0.0, -self.gravity])
        m = self.strut_mass
        # Strut loads at their ends (consistent mass of a uniform rod); slider end along X only.
        end_platform = (m / 3.0) * points.acceleration - (m / 2.0) * g
        end_platform[..., 0] += (m / 6.0) * qdd
        direct = (self.slider_mass + m / 3.0) * qdd + (m / 6.0) * points.acceleration[..., 0]
        force, moment = body_wrench_about_tcp(self.platform_from_tcp, x, xd, xdd, g)
        force = force + end_platform.sum(axis=-2)
        moment = moment + cross(offset, end_platform).sum(axis=-2)
        return direct + project_wrench(self.name, x, self._twist_jacobian(offset, strut), force, moment)

    def path_terms(self, x: FloatArray, dx: FloatArray, ddx: FloatArray) -> dict[str, FloatArray]:
        """The path reduction's terms at N samples, compiled (see :mod:`.hexaglide_kernel`).

        Returns arrays q, dq, ddq, m, b, g (N, 6), the friction terms c = viscous q' and
        w = coulomb sign(q') (N, 6), condition (N,) (Frobenius condition number of the pose
        Jacobian) and reachable (N, 6); evaluation stops at the first sample with an
        unreachable actuator or a singular Jacobian (the later rows are then undefined).
        """
        from contourfeed.machines.hexaglide_kernel import hexaglide_path_terms

        x, dx, ddx = (np.ascontiguousarray(a, dtype=float) for a in (x, dx, ddx))
        n = len(x)
        out = {name: np.empty((n, 6)) for name in ("q", "dq", "ddq", "m", "b", "c", "g", "w")}
        out["condition"] = np.full(n, np.inf)
        out["reachable"] = np.ones((n, 6), dtype=np.bool_)
        travel_min = self.limits.travel_min if self.limits.travel_min is not None else np.full(6, -np.inf)
        travel_max = self.limits.travel_max if self.limits.travel_max is not None else np.full(6, np.inf)
        hexaglide_path_terms(
            x, dx, ddx, np.ascontiguousarray(self._joints_from_tcp()), np.ascontiguousarray(self.rails),
            np.ascontiguousarray(self.branches, dtype=float), float(self.strut_length),
            np.ascontiguousarray(travel_min, dtype=float), np.ascontiguousarray(travel_max, dtype=float),
            np.ascontiguousarray(self.platform.center_of_mass - self.tcp), np.ascontiguousarray(self.platform.inertia),
            float(self.platform.mass), float(self.slider_mass), float(self.strut_mass), float(self.gravity),
            np.ascontiguousarray(self.friction.viscous, dtype=float),
            np.ascontiguousarray(self.friction.coulomb, dtype=float),
            *(out[name] for name in ("q", "dq", "ddq", "m", "b", "c", "g", "w", "condition", "reachable")))
        return out

    @property
    def platform_from_tcp(self) -> RigidBody:
        """The platform body with its centre of mass relative to the TCP (m)."""
        return RigidBody(self.platform.mass, self.platform.center_of_mass - self.tcp,
                         self.platform.inertia)
