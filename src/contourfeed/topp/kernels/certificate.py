"""The per-constraint certificate of a greedy profile (:func:`contourfeed.topp.viscous_sets.
uncertified_intervals`), compiled.

Elementwise the numpy code it replaces (the same IEEE operations per interval and constraint,
NaN handling of ``np.minimum``/``np.fmin`` included), with one difference in work, not in
result: an interval stops at its first constraint that meets none of the three conditions.
The numpy version built some forty (N, M) temporaries; on a 100 k-point grid with viscous rows
it was about a second per call, a third of a solve.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _np_max(a: float, b: float) -> float:
    """np.maximum of two floats (NaN if either is)."""
    if math.isnan(a) or math.isnan(b):
        return np.nan
    return a if a >= b else b


@njit(cache=True)
def _np_min(a: float, b: float) -> float:
    """np.minimum of two floats (NaN if either is)."""
    if math.isnan(a) or math.isnan(b):
        return np.nan
    return a if a <= b else b


@njit(cache=True)
def _parabola_min(qa: float, qb: float, w1: float, w2: float) -> float:
    """min of qa w^2 + qb w over [w1, w2] (w2 may be +inf), as ``_parabola_extremes`` gives it."""
    f1, f2, fv = _parabola_values(qa, qb, w1, w2)
    low = f1 if (f1 < f2 or math.isnan(f1)) else f2  # np.minimum: NaN wins
    if math.isnan(f2):
        low = f2
    if math.isnan(low):  # np.fmin: NaN loses
        return fv
    if math.isnan(fv):
        return low
    return low if low <= fv else fv


@njit(cache=True)
def _parabola_max(qa: float, qb: float, w1: float, w2: float) -> float:
    """max of qa w^2 + qb w over [w1, w2], as ``_parabola_extremes`` gives it."""
    f1, f2, fv = _parabola_values(qa, qb, w1, w2)
    high = f1 if (f1 > f2 or math.isnan(f1)) else f2  # np.maximum: NaN wins
    if math.isnan(f2):
        high = f2
    if math.isnan(high):  # np.fmax: NaN loses
        return fv
    if math.isnan(fv):
        return high
    return high if high >= fv else fv


@njit(cache=True)
def _parabola_values(qa: float, qb: float, w1: float, w2: float) -> tuple[float, float, float]:
    """The values at w1, at w2 (its limit for w2 = inf) and at the vertex inside (else NaN)."""
    f1 = qa * w1 * w1 + qb * w1
    if math.isfinite(w2):
        f2 = qa * w2 * w2 + qb * w2
    elif qa > 0:
        f2 = np.inf
    elif qa < 0:
        f2 = -np.inf
    else:
        sign = 1.0 if qb > 0 else (-1.0 if qb < 0 else (0.0 if qb == 0 else qb))
        f2 = sign * np.inf
    vert = -qb / (2.0 * qa) if qa != 0.0 else -1.0
    fv = qa * vert * vert + qb * vert if (vert > w1 and vert < w2) else np.nan
    return f1, f2, fv


@njit(cache=True)
def uncertified(al: np.ndarray, be: np.ndarray, cs: np.ndarray, ga: np.ndarray, end: np.ndarray,
                v: np.ndarray, klo: np.ndarray, khi: np.ndarray, intervals: np.ndarray,
                out: np.ndarray) -> None:
    """out[i] = True where some constraint of interval ``intervals[i]`` meets none of the
    certificate's three conditions (see ``viscous_sets.uncertified_intervals``).

    al, be, cs, ga : (N, M); end (M,) of int; v, klo, khi (N + 1,); intervals (K,); out (K,).
    """
    m = al.shape[1]
    for i in range(intervals.size):
        k = intervals[i]
        sv0 = np.sqrt(_np_max(v[k], 0.0))
        sv1 = np.sqrt(_np_max(v[k + 1], 0.0))
        slo = np.sqrt(_np_max(_np_min(klo[k], v[k]), 0.0))
        shi = np.sqrt(_np_max(khi[k + 1], v[k + 1]))
        bad = False
        for j in range(m):
            c = cs[k, j]
            c0 = 0.0 if end[j] == 1 else c
            c1 = c if end[j] == 1 else 0.0
            a, b, g = al[k, j], be[k, j], ga[k, j]
            f_v = a * sv0 * sv0 + c0 * sv0
            h_v = b * sv1 * sv1 + c1 * sv1
            f_min = _parabola_min(a, c0, slo, sv0)
            h_max = _parabola_max(b, c1, sv1, shi)
            tol = 1e-12 * (abs(f_v) + abs(h_v) + (abs(g) if math.isfinite(g) else 0.0)) + 1e-300
            ok = (f_v <= f_min + tol or h_max <= h_v + tol or f_v + h_max <= g + tol or not g < np.inf)
            if not ok:
                bad = True
                break
        out[i] = bad


@njit(cache=True)
def linear_relaxation_rows(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, lower: np.ndarray,
                           upper: np.ndarray, v: np.ndarray, floor: float, top: np.ndarray, with_top: bool):
    """The arrays (N, 2, 2R) of ``solver._linear_relaxation`` (upper sides, then lower sides),
    elementwise its numpy operations.

    a, b, c, d, lower, upper : (N, 2, R) rows; v (N + 1,) the profile (tangent points, at least
    ``floor``); top (N + 1,) the speed bounds of the chords (unused without ``with_top``).
    """
    n, _, r = a.shape
    a2 = np.empty((n, 2, 2 * r))
    b2 = np.empty((n, 2, 2 * r))
    c2 = np.zeros((n, 2, 2 * r))
    d2 = np.empty((n, 2, 2 * r))
    lo2 = np.empty((n, 2, 2 * r))
    up2 = np.empty((n, 2, 2 * r))
    for k in range(n):
        for e in range(2):
            x0 = _np_max(_np_max(v[k + e], 0.0), floor)
            root = np.sqrt(x0)
            slope, offset = 0.5 / root, 0.5 * root
            chord = 0.0
            if with_top:
                x1 = _np_max(top[k + e], 0.0)
                if x1 > 0 and math.isfinite(x1):
                    chord = 1.0 / np.sqrt(x1)
            for j in range(r):
                cj = c[k, e, j]
                a2[k, e, j] = a[k, e, j]
                a2[k, e, r + j] = a[k, e, j]
                # upper side (value <= upper): a lower estimate of c sqrt(x); lower side the opposite
                b2[k, e, j] = b[k, e, j] + (cj * slope if cj < 0.0 else cj * chord)
                d2[k, e, j] = d[k, e, j] + (cj * offset if cj < 0.0 else 0.0)
                b2[k, e, r + j] = b[k, e, j] + (cj * slope if cj > 0.0 else cj * chord)
                d2[k, e, r + j] = d[k, e, j] + (cj * offset if cj > 0.0 else 0.0)
                lo2[k, e, j] = -np.inf
                lo2[k, e, r + j] = lower[k, e, j]
                up2[k, e, j] = upper[k, e, j]
                up2[k, e, r + j] = np.inf
    return a2, b2, c2, d2, lo2, up2
