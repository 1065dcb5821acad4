"""Pointwise dynamic capacity of a machine: what it can do at a pose, in a direction.

These are the figures that show how a PKM's capacity changes with position and direction
(and that the conventional constant limits must take as their worst case over the working
volume). Directions are pose-space vectors (6,): (x, y, z, a, b, c) components; the result is
the magnitude along the direction in its units (m/s^2 and m/s for a unit translation).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.machines.base import FloatArray, Machine, as_poses


def _direction(direction: FloatArray, n: int) -> FloatArray:
    e = np.asarray(direction, dtype=float)
    if e.shape != (6,) or not np.any(e):
        raise ValueError(f"direction must be a non-zero (6,) vector, got {e!r}")
    return np.broadcast_to(e, (n, 6))


def held_at_rest(machine: Machine, x: FloatArray) -> NDArray[np.bool_]:
    """Whether each pose x (N, 6) can be held at rest: gravity alone within every force limit.

    A pose whose gravity load ``|g_i| = |ID(x, 0, 0)_i|`` exceeds a slider's force limit cannot
    be held; it lies outside the machine's usable region whatever the motion (an acceleration
    figure there is meaningless, not 0).

    Returns
    -------
    (N,) bool array
    """
    x = as_poses(x)
    zero = np.zeros_like(x)
    return _holds(machine.inverse_dynamics(x, zero, zero, friction=False), machine.limits.force)


def _holds(g: FloatArray, force: FloatArray) -> NDArray[np.bool_]:
    """(N,) True where the gravity loads g (N, n) are within the force limits (n,)."""
    return np.all(np.abs(g) <= force, axis=1)


def max_acceleration_from_standstill(
    machine: Machine, x: FloatArray, direction: FloatArray, *, breakaway_friction: bool = True
) -> FloatArray:
    """Largest acceleration ``a >= 0`` along ``direction`` from rest at poses x (N, 6).

    At rest ``tau = g(x) + a * m(x) + w`` with ``g = ID(x, 0, 0)`` and ``m = ID(x, 0, e) - g``
    (friction off). Viscous friction is zero at rest. Coulomb friction ``w``: with
    ``breakaway_friction`` (default) the drives must overcome it to start moving, so it takes
    the sign of the starting motion, ``w = coulomb * sign(J e)`` (the limit of qdot -> 0+
    along the motion); without, ``w = 0`` at ``qdot = 0`` as in the paper's eq. 6 (the
    convention of the path dynamics at sd = 0).

    Each actuator admits the accelerations ``a`` with ``|g_i + w_i + a m_i| <= force_i``, an
    interval; their intersection with ``a >= 0`` is ``[a_min, a_max]``. ``a_min > 0`` where
    gravity and break-away friction together exceed a limit that the acceleration relieves
    (the slider's inertial force opposes its load): the drive holds the pose at rest and
    starts with a step to at least ``a_min``. The result is ``a_max`` (and
    ``|qdd_i| <= acceleration_i`` where the machine has actuator acceleration limits); it is 0
    where the pose cannot be held at rest (``|g_i| > force_i``: gravity alone exceeds a
    limit) or no acceleration along the direction meets every limit.

    Returns
    -------
    (N,) array, in units of the direction per s^2 (m/s^2 for a unit translation).
    """
    x = as_poses(x)
    e = _direction(direction, len(x))
    zero = np.zeros_like(x)
    g = machine.inverse_dynamics(x, zero, zero, friction=False)
    m = machine.inverse_dynamics(x, zero, e, friction=False) - g
    load = g
    if breakaway_friction:
        rate = np.einsum("nij,nj->ni", machine.jacobian(x), e)
        # A slider whose rate along e is round-off (|J_i e| ~ 1e-17) does not start moving.
        still = np.abs(rate) <= 1e-12 * np.max(np.abs(rate), axis=1, keepdims=True)
        load = g + machine.friction.coulomb * np.where(still, 0.0, np.sign(rate))
    limit = np.broadcast_to(machine.limits.force, g.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        upper = np.where(m > 0, (limit - load) / m, np.where(m < 0, (-limit - load) / m, np.inf))
        lower = np.where(m > 0, (-limit - load) / m, np.where(m < 0, (limit - load) / m, -np.inf))
    # An actuator that the acceleration does not load (m_i = 0) admits every a or none.
    empty = (m == 0) & (np.abs(load) > limit)
    a_max = np.min(upper, axis=1)
    a_min = np.maximum(np.max(lower, axis=1), 0.0)
    if machine.limits.acceleration is not None:
        qdd = np.abs(np.einsum("nij,nj->ni", machine.jacobian(x), e))
        with np.errstate(divide="ignore"):
            a_max = np.minimum(a_max, np.min(np.where(qdd > 0, machine.limits.acceleration / qdd, np.inf), axis=1))
    held = _holds(g, machine.limits.force)
    feasible = held & ~np.any(empty, axis=1) & (a_min <= a_max)
    return np.where(feasible, np.maximum(a_max, 0.0), 0.0)


def max_feed_from_speed_limit(machine: Machine, x: FloatArray, direction: FloatArray) -> FloatArray:
    """Largest speed along ``direction`` that keeps every actuator within its speed limit.

    ``qdot = J e v``, so ``v = min_i speed_i / |J_i e|`` at each pose x (N, 6).

    Returns
    -------
    (N,) array, in units of the direction per s (m/s for a unit translation; inf if no
    actuator moves).
    """
    x = as_poses(x)
    e = _direction(direction, len(x))
    rate = np.abs(np.einsum("nij,nj->ni", machine.jacobian(x), e))
    with np.errstate(divide="ignore"):
        return np.min(np.where(rate > 0, machine.limits.speed / rate, np.inf), axis=1)
