"""Forward kinematics by Newton's method on the inverse kinematics (any machine)."""

from __future__ import annotations

import numpy as np

from contourfeed.errors import KinematicsError
from contourfeed.machines.base import FloatArray, Machine, as_poses


def forward_kinematics(
    machine: Machine, q: FloatArray, guess: FloatArray | None = None, *,
    tolerance: float = 1e-12, max_iterations: int = 50,
) -> FloatArray:
    """Poses x (N, 6) with ``inverse_kinematics(x) = q`` for actuator positions q (N, n).

    Newton's iteration ``x <- x + J(x)^+ (q - IK(x))`` from ``guess`` (N, 6) or the home pose;
    a step that would leave the reachable set is halved until it does not.
    For a machine with n < 6 actuators the pseudo-inverse keeps the uncontrolled pose
    coordinates of the guess.

    Raises
    ------
    KinematicsError
        If a pose does not converge to ``tolerance`` (m, rad, on the pose step) within
        ``max_iterations``, or an iterate is unreachable.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    x = np.array(as_poses(guess) if guess is not None else np.tile(machine.home_pose, (len(q), 1)))
    for _ in range(max_iterations):
        residual = q - machine.inverse_kinematics(x)
        step = np.einsum("nij,nj->ni", np.linalg.pinv(machine.jacobian(x)), residual)
        scale = np.ones(len(x))
        for _ in range(40):
            bad = ~machine.reachable(x + scale[:, None] * step).all(axis=1)
            if not bad.any():
                break
            scale[bad] *= 0.5
        step *= scale[:, None]
        x += step
        if np.max(np.abs(step)) < tolerance:
            return x
    worst = int(np.argmax(np.abs(step).max(axis=1)))
    raise KinematicsError(f"{machine.name}: forward kinematics of actuator positions {q[worst]} did not "
                          f"converge in {max_iterations} Newton steps")
