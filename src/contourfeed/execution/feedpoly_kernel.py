"""Compiled pieces of :func:`contourfeed.execution.feedpoly.part_duration` (one part at a time).

The fit asks for one part's duration after every fitted part; in numpy its stall scan and its
quadrature were a dozen calls on arrays of a few hundred values. These kernels do the same IEEE
operations in the same order (Horner's rule per point, no fast-math), so the results are those
of :meth:`~contourfeed.execution.feedpoly.PiecewiseFeed.part_durations` to the last bit; the
final sum stays numpy's (pairwise) in the caller.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _horner(c: np.ndarray, x: float) -> float:
    value = c[c.size - 1]
    for k in range(c.size - 2, -1, -1):
        value = value * x + c[k]
    return value


@njit(cache=True)
def stalls(c: np.ndarray, stall_sigma: np.ndarray) -> bool:
    """True where P (ascending coefficients c (D+1,)) comes to rest inside the part or stays at
    rest at an end (:meth:`PiecewiseFeed.stalls` for one part, the same operations).

    ``stall_sigma`` (M,): the scan points strictly inside (0, 1).
    """
    top = c.size - 1
    low, where_low, largest = np.inf, 0, 0.0
    for i in range(stall_sigma.size):
        value = _horner(c, stall_sigma[i])
        if value < low:
            low, where_low = value, i
        largest = max(largest, abs(value))
    abs_sum, total = 0.0, 0.0
    for k in range(c.size):
        abs_sum += abs(c[k])
        total += c[k]
    scale = max(largest, abs_sum) * 1e-12
    d1 = np.empty(top)
    for k in range(1, top + 1):
        d1[k - 1] = c[k] * float(k)
    d2 = np.empty(max(top - 1, 1))
    if top >= 2:
        for k in range(1, top):
            d2[k - 1] = d1[k] * float(k)
    else:
        d2[0] = 0.0
    x = stall_sigma[where_low]
    for _ in range(8):
        f1 = _horner(d1, x)
        f2 = _horner(d2, x)
        x = min(max(x - (f1 / f2 if f2 > 0 else 0.0), 1e-9), 1 - 1e-9)
    start, end = c[0], total
    rest = (x <= 1e-9 and start <= scale and _horner(d1, 0.0) > 0) or (
        x >= 1 - 1e-9 and end <= scale and _horner(d1, 1.0) < 0)
    # Newton at a stop's simple zero (an end at rest, left with P' != 0): not a stall
    if not rest:
        low = min(low, _horner(c, x))
    return (low <= scale or (start <= scale and _horner(d1, 0.0) <= 0)
            or (end <= scale and _horner(d1, 1.0) >= 0))


@njit(cache=True)
def duration_integrand(c: np.ndarray, sigma: np.ndarray, weights: np.ndarray, out: np.ndarray) -> None:
    """out[i] = weights[i] / sqrt(P(sigma[i])), inf where P <= 0 (the quadrature's terms)."""
    for i in range(sigma.size):
        value = _horner(c, sigma[i])
        out[i] = weights[i] / np.sqrt(value) if value > 0.0 else np.inf


@njit(cache=True)
def horner_points(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """P(x[i]) (M,) for one polynomial c (D+1,) by Horner's rule (the operations of
    :func:`contourfeed.execution.feedpoly.polyval_sigma`)."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = _horner(c, x[i])
    return out


@njit(cache=True)
def stalls_many(coefficients: np.ndarray, stall_sigma: np.ndarray, out: np.ndarray) -> None:
    """out[i] = :func:`stalls` of part i, coefficients (K, D+1)."""
    for i in range(coefficients.shape[0]):
        out[i] = stalls(coefficients[i], stall_sigma)


@njit(cache=True)
def duration_integrand_many(coefficients: np.ndarray, sigma: np.ndarray, weights: np.ndarray,
                            out: np.ndarray) -> None:
    """out[i] = :func:`duration_integrand` of part i, (K, M) for coefficients (K, D+1)."""
    for i in range(coefficients.shape[0]):
        duration_integrand(coefficients[i], sigma, weights, out[i])
