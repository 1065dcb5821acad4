"""The compiled evaluation of :class:`contourfeed.path.batch.BlendBatch` (many blends at once).

Every evaluation of a blend inverts its arc-length table: a binary search for the panel, the
table's linear interpolation as the start, and Newton steps whose integrals sum the speed
|q'_xyz(u)| at Gauss nodes. It is the inner loop of every path evaluation on smoothing blocks
(the fit's checks, the writer's chords, the verification), and numpy spends most of it on
temporaries: one compiled pass per sample does the same steps (the same stopping rule, the
same clipping) with loop-order sums, so the values agree with the numpy formulas and with
:meth:`contourfeed.path.blend.Blend.evaluate` to rounding (tests/path/test_blend_batch.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _speed(velocity: np.ndarray, u: float) -> float:
    """|q'_xyz(u)| of one blend: Horner per coordinate on ``velocity`` (5, 3), highest power first."""
    total = 0.0
    for axis in range(3):
        p = velocity[0, axis] * u + velocity[1, axis]
        for k in range(2, 5):
            p = p * u + velocity[k, axis]
        total += p * p
    return np.sqrt(total)


@njit(cache=True)
def _parameter(velocity: np.ndarray, breaks: np.ndarray, cumulative: np.ndarray, panels: int,
               length: float, s: float, nodes: np.ndarray, weights: np.ndarray,
               iterations: int, tolerance: float) -> float:
    """The polynomial parameter at arc length ``s`` of one blend (its table ``breaks``,
    ``cumulative`` (panels + 1,)): the steps of :meth:`ArcLengthTable.t_of_s`."""
    s = min(max(s, 0.0), length)
    lo, hi = 0, panels
    while hi - lo > 1:  # cumulative[lo] <= s < cumulative[hi]
        mid = (lo + hi) // 2
        if cumulative[mid] <= s:
            lo = mid
        else:
            hi = mid
    t_lo, t_hi = breaks[lo], breaks[lo + 1]
    s_lo, s_hi = cumulative[lo], cumulative[lo + 1]
    t = t_lo + (s - s_lo) / (s_hi - s_lo) * (t_hi - t_lo)
    for _ in range(iterations):
        half = 0.5 * (t - t_lo)
        middle = 0.5 * (t_lo + t)
        integral = 0.0
        for j in range(nodes.size):
            integral += _speed(velocity, middle + half * nodes[j]) * weights[j]
        residual = s_lo + half * integral - s
        t = min(max(t - residual / _speed(velocity, t), t_lo), t_hi)
        # like the numpy code: the step is taken, then a converged sample stops
        if abs(residual) <= tolerance * length:
            break
    return t


@njit(cache=True)
def blend_evaluate(coefficients: np.ndarray, velocity: np.ndarray, breaks: np.ndarray,
                   cumulative: np.ndarray, panels: np.ndarray, length: np.ndarray, row: np.ndarray,
                   s: np.ndarray, nodes: np.ndarray, weights: np.ndarray, iterations: int,
                   tolerance: float, x: np.ndarray, dx: np.ndarray, ddx: np.ndarray) -> None:
    """Fill the pose x, x' and x'' (N, 6) at arc length s (N,) of blends ``row`` (N,).

    ``coefficients`` (B, 6, 6) are the blends' polynomials (ascending powers of u, one column
    per coordinate), ``velocity`` (B, 5, 3) their translational velocity (descending powers),
    ``breaks``/``cumulative`` (B, W) their arc-length tables with ``panels`` (B,) panels, and
    ``length`` (B,) their lengths (m). x' and x'' are with respect to arc length: the
    derivatives in u rescaled by the speed, x'' without its component along x'.
    """
    for i in range(s.size):
        r = row[i]
        u = _parameter(velocity[r], breaks[r], cumulative[r], panels[r], length[r], s[i],
                       nodes, weights, iterations, tolerance)
        c = coefficients[r]
        for d in range(6):  # Horner on q, q' and q'' (u**k, k u**(k-1), k (k-1) u**(k-2))
            q = c[5, d]
            dq = 5.0 * c[5, d]
            ddq = 20.0 * c[5, d]
            for k in range(4, -1, -1):
                q = q * u + c[k, d]
                if k >= 1:
                    dq = dq * u + k * c[k, d]
                if k >= 2:
                    ddq = ddq * u + (k * (k - 1)) * c[k, d]
            x[i, d] = q
            dx[i, d] = dq
            ddx[i, d] = ddq
        speed2 = dx[i, 0] * dx[i, 0] + dx[i, 1] * dx[i, 1] + dx[i, 2] * dx[i, 2]
        along = (dx[i, 0] * ddx[i, 0] + dx[i, 1] * ddx[i, 1] + dx[i, 2] * ddx[i, 2]) / speed2
        speed = np.sqrt(speed2)
        for d in range(6):
            ddx[i, d] = (ddx[i, d] - dx[i, d] * along) / speed2
            dx[i, d] = dx[i, d] / speed
