"""What the parallel kinematic machines share: the virtual-power projection onto actuators.

For a PKM with n = 6 actuators, the platform twist (TCP velocity v, angular velocity omega)
maps to actuator speeds by the twist Jacobian ``qdot = J_t @ (v, omega)``. Virtual power of
all bodies' inertial and gravity loads (d'Alembert) reduced to a wrench W = (F, M_tcp) on the
platform gives ``J_t^T tau = W``.
"""

from __future__ import annotations

import numpy as np

from contourfeed.errors import KinematicsError
from contourfeed.machines.base import FloatArray, format_pose
from contourfeed.machines.linalg import solve_transposed
from contourfeed.machines.rigid import angular_rate_matrix


def pose_jacobian(twist_jacobian: FloatArray, x: FloatArray) -> FloatArray:
    """``J = J_t @ blockdiag(I, E)`` (N, n, 6) from the twist Jacobian (N, n, 6)."""
    rate = angular_rate_matrix(x[:, 3:6])
    return np.concatenate(
        (twist_jacobian[:, :, 0:3], twist_jacobian[:, :, 3:6] @ rate), axis=2
    )


def project_wrench(
    machine_name: str, x: FloatArray, twist_jacobian: FloatArray, force: FloatArray, moment: FloatArray
) -> FloatArray:
    """Actuator forces that balance a platform wrench: solve ``J_t^T tau = (F, M)``.

    Parameters
    ----------
    x : (N, 6) poses (for the error message).
    twist_jacobian : (N, n, 6).
    force, moment : (..., N, 3) wrench about the TCP, N and N m.

    Returns
    -------
    tau : (..., N, n), N.
    """
    wrench = np.concatenate((force, moment), axis=-1)
    lead = wrench.shape[:-2]
    rhs = np.moveaxis(wrench.reshape((-1,) + wrench.shape[-2:]), 0, -1)  # (N, 6, K)
    tau, ok = solve_transposed(twist_jacobian, rhs)
    if not ok.all():
        point = int(np.argmin(ok))
        raise KinematicsError(f"{machine_name}: pose {point} {format_pose(x[point])} is singular "
                              "(the Jacobian has no inverse)")
    return np.moveaxis(tau, -1, 0).reshape(lead + tau.shape[:2])
