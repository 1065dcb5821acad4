"""Worst cases over boxes: the building blocks of the conventional limit derivation.

Two facts make the derivation exact at each sampled pose rather than sampled in velocity:

- the velocity terms of the inverse dynamics are a quadratic form in the velocity, so
  :func:`velocity_quadratic` recovers it from a few inverse-dynamics evaluations
  (polarisation), and :func:`quadratic_box_extrema` finds the exact maximum and minimum of a
  quadratic plus a linear term over a box by enumerating its faces (KKT points);
- a linear function over a box is extreme at a vertex: ``max |m . a| = sum_j |m_j| A_j``.

Positions between grid points are covered by :func:`refine_minimum`, a vectorised zoom around
the worst grid points.
"""

from __future__ import annotations

import itertools
from typing import Callable

import numpy as np

from contourfeed.machines.base import FloatArray

#: Relative tolerance for "a stationary point lies inside its face".
_INSIDE = 1e-12


def velocity_quadratic(force: Callable[[FloatArray], FloatArray], basis: FloatArray) -> FloatArray:
    """The symmetric matrices H (N, n, k, k) of a quadratic ``f(alpha) = alpha^T H alpha``.

    Parameters
    ----------
    force : callable
        ``force(xd)`` for stacked velocities xd (K, N, 6) returns (K, N, n): a function that is
        exactly quadratic in xd (the velocity terms of the dynamics, gravity removed).
    basis : (N, k, 6) array
        Velocity directions per pose: ``xd = sum_j alpha_j basis[:, j]``.

    Returns
    -------
    (N, n, k, k) array, in the force's units per (basis unit)^2.
    """
    k = basis.shape[1]
    pairs = [(j, l) for j in range(k) for l in range(j + 1, k)]
    directions = [basis[:, j] for j in range(k)] + [basis[:, j] + basis[:, l] for j, l in pairs]
    values = force(np.stack(directions))  # (k + pairs, N, n)
    n_points, n = values.shape[1:]
    h = np.empty((n_points, n, k, k))
    for j in range(k):
        h[:, :, j, j] = values[j]
    for p, (j, l) in enumerate(pairs):
        h[:, :, j, l] = h[:, :, l, j] = 0.5 * (values[k + p] - values[j] - values[l])
    return h


def quadratic_slab_extrema(h: FloatArray, linear: FloatArray, rows: FloatArray,
                           bound: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Exact maximum and minimum of ``f(a) = a^T H a + linear . a`` over ``|rows @ a| <= bound``.

    The feasible set is an intersection of m slabs (a box when ``rows`` is the identity), a
    bounded polytope. Every extremum of a quadratic over a polytope is a stationary point of
    its restriction to some face: for an active set S of at most k slabs, each at one of its
    two sides sigma, the KKT system ``2 H a + linear = rows_S^T lambda``,
    ``rows_S a = sigma bound_S``. All such faces are enumerated (3^k for a box); a face whose
    system is singular is skipped (f is then flat along a line of it, so its extremum also
    lies on the face's boundary, which is enumerated too), and a stationary point outside the
    polytope is discarded.

    Parameters
    ----------
    h : (..., k, k) symmetric arrays
    linear : (..., k) arrays
    rows : (..., m, k) arrays (broadcast against h's leading axes)
    bound : (..., m) arrays, >= 0

    Returns
    -------
    (maximum, minimum), each of shape ``h.shape[:-2]``.
    """
    k = h.shape[-1]
    lead = h.shape[:-2]
    rows = np.broadcast_to(rows, lead + rows.shape[-2:])
    bound = np.broadcast_to(bound, lead + rows.shape[-2:-1])
    m = rows.shape[-2]
    linear = np.broadcast_to(linear, lead + (k,))
    best_max = np.full(lead, -np.inf)
    best_min = np.full(lead, np.inf)
    tolerance = _INSIDE * (1.0 + np.abs(bound))
    for size in range(0, min(k, m) + 1):
        for active in itertools.combinations(range(m), size):
            a_rows = rows[..., list(active), :]  # (..., size, k)
            system = np.zeros(lead + (k + size, k + size))
            system[..., :k, :k] = 2.0 * h
            system[..., :k, k:] = -np.swapaxes(a_rows, -1, -2)
            system[..., k:, :k] = a_rows
            scale = np.max(np.abs(system), axis=(-2, -1))
            for sides in itertools.product((1.0, -1.0), repeat=size):
                rhs = np.concatenate((-linear, np.asarray(sides) * bound[..., list(active)]), axis=-1)
                det = np.linalg.det(system / np.where(scale > 0, scale, 1.0)[..., None, None])
                regular = np.abs(det) > 1e-12
                safe = np.where(regular[..., None, None], system, np.eye(k + size))
                a = np.linalg.solve(safe, rhs[..., None])[..., :k, 0]
                inside = regular & np.all(np.abs(np.einsum("...ij,...j->...i", rows, a)) <= bound + tolerance, axis=-1)
                value = np.einsum("...i,...ij,...j->...", a, h, a) + np.einsum("...i,...i->...", linear, a)
                best_max = np.where(inside, np.maximum(best_max, value), best_max)
                best_min = np.where(inside, np.minimum(best_min, value), best_min)
    return best_max, best_min


def quadratic_box_extrema(h: FloatArray, linear: FloatArray, half: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Exact maximum and minimum of ``a^T H a + linear . a`` over the box ``|a_j| <= half_j`` (k,)."""
    k = h.shape[-1]
    return quadratic_slab_extrema(h, linear, np.eye(k), np.asarray(half, dtype=float))


def refine_minimum(
    f: Callable[[FloatArray], FloatArray], points: FloatArray, values: FloatArray,
    lower: FloatArray, upper: FloatArray, step: FloatArray, *, keep: int = 8, levels: int = 4,
) -> tuple[float, FloatArray]:
    """Zoom in on the smallest values of ``f`` over a box, starting from grid samples.

    Around each of the ``keep`` worst points a local 5 x 5 x 5 grid spanning one grid step
    either side (clipped to the box) is evaluated; the step halves on each of ``levels``
    levels. This finds minima between grid points (for smooth f) at a few hundred
    evaluations per level, all vectorised.

    Parameters
    ----------
    f : callable
        (N, 3) positions in m -> (N,) values.
    points : (N, 3) array and values : (N,) array
        The grid samples and their values.
    lower, upper : (3,) arrays
        The box, m.
    step : (3,) array
        The grid step, m.

    Returns
    -------
    (minimum, position (3,)).
    """
    offsets = np.stack(np.meshgrid(*[np.linspace(-1.0, 1.0, 5)] * 3, indexing="ij"), -1).reshape(-1, 3)
    all_points, all_values = points, values
    order = np.argsort(values)[:keep]
    centres = points[order]
    step = np.asarray(step, dtype=float)
    for _ in range(levels):
        trial = np.clip(centres[:, None, :] + offsets[None] * step, lower, upper).reshape(-1, 3)
        trial_values = f(trial)
        all_points = np.concatenate((all_points, trial))
        all_values = np.concatenate((all_values, trial_values))
        order = np.argsort(trial_values)[:keep]
        centres = trial[order]
        step = step / 2.0
    worst = int(np.argmin(all_values))
    return float(all_values[worst]), all_points[worst]
