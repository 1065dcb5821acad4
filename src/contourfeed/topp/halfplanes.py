"""Rows of an interval as constraints on the pair (v_k, v_k+1), and their projections.

With ``u_k = (v_k+1 - v_k) / (2 Δ_k)`` a row at end 0 of interval k reads

    (b - a/2Δ) v_k + (a/2Δ) v_k+1 + c sqrt(v_k) + d     in [lower, upper]

and at end 1

    (-a/2Δ) v_k + (b + a/2Δ) v_k+1 + c sqrt(v_k+1) + d  in [lower, upper].

Each side of a row is one constraint ``alpha v + beta v' + C sqrt(x) <= gamma`` with ``x = v``
(end 0) or ``x = v'`` (end 1); the whole interval is the set P_k of admissible pairs.  Every
constraint is scaled to unit size (max of |alpha|, |beta|, |C|), which changes nothing but the
rounding.  Two more constraints say v >= 0 and v' >= 0.

For intervals without sqrt terms P_k is a convex polygon, and its projection onto v (the speeds
from which *some* admissible step exists) is computed exactly by Fourier-Motzkin elimination of
v', vectorised over intervals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.topp.constraints import ConstraintRows

FloatArray = NDArray[np.float64]

#: |beta| below this (after scaling to unit size) counts as zero: the constraint is on v alone.
BETA_ZERO = 1e-12
_CHUNK = 4096


@dataclass(frozen=True)
class HalfPlanes:
    """Constraints ``alpha v + beta v' + csq sqrt(x) <= gamma`` of every interval.

    Attributes
    ----------
    alpha, beta, csq, gamma : ndarray, shape (N, M)
        M = 4 R + 2 constraints per interval (two sides of R rows at two ends, v >= 0, v' >= 0);
        an absent side (infinite bound) is ``0 <= +inf``.
    end : ndarray of int, shape (M,)
        0 where the sqrt term is sqrt(v), 1 where it is sqrt(v').
    row : ndarray of int, shape (M,)
        Row index of every constraint (-1 for v >= 0, v' >= 0).
    has_sqrt : ndarray of bool, shape (N,)
        Intervals with a viscous (sqrt) term.
    """

    alpha: FloatArray
    beta: FloatArray
    csq: FloatArray
    gamma: FloatArray
    end: NDArray[np.int64]
    row: NDArray[np.int64]
    has_sqrt: NDArray[np.bool_]


def half_planes(rows: ConstraintRows, delta: FloatArray) -> HalfPlanes:
    """Turn rows into constraints on (v_k, v_k+1).

    Parameters
    ----------
    rows : ConstraintRows
        Rows of shape (N, 2, R).
    delta : ndarray, shape (N,)
        Interval lengths s_k+1 - s_k (> 0).
    """
    n, _, r = rows.a.shape
    h = (0.5 / delta)[:, None]
    a0, a1 = rows.a[:, 0], rows.a[:, 1]
    alpha = np.concatenate([rows.b[:, 0] - a0 * h, -a1 * h], axis=1)
    beta = np.concatenate([a0 * h, rows.b[:, 1] + a1 * h], axis=1)
    csq = np.concatenate([rows.c[:, 0], rows.c[:, 1]], axis=1)
    up = np.concatenate([rows.upper[:, 0] - rows.d[:, 0], rows.upper[:, 1] - rows.d[:, 1]], axis=1)
    lo = np.concatenate([rows.d[:, 0] - rows.lower[:, 0], rows.d[:, 1] - rows.lower[:, 1]], axis=1)
    end = np.repeat([0, 1], r)
    row = np.tile(np.arange(r), 2)
    al = np.concatenate([alpha, -alpha], axis=1)
    be = np.concatenate([beta, -beta], axis=1)
    cs = np.concatenate([csq, -csq], axis=1)
    ga = np.concatenate([up, lo], axis=1)
    absent = ~np.isfinite(ga)
    al[absent] = be[absent] = cs[absent] = 0.0
    ga[absent] = np.inf
    scale = np.maximum(np.maximum(np.abs(al), np.abs(be)), np.abs(cs))
    scale[scale == 0.0] = 1.0
    al /= scale
    be /= scale
    cs /= scale
    ga /= scale
    be[np.abs(be) < BETA_ZERO] = 0.0
    # v >= 0 and v' >= 0
    extra_al = np.tile([-1.0, 0.0], (n, 1))
    extra_be = np.tile([0.0, -1.0], (n, 1))
    al = np.concatenate([al, extra_al], axis=1)
    be = np.concatenate([be, extra_be], axis=1)
    cs = np.concatenate([cs, np.zeros((n, 2))], axis=1)
    ga = np.concatenate([ga, np.zeros((n, 2))], axis=1)
    end = np.concatenate([np.tile(end, 2), [0, 1]]).astype(np.int64)
    row = np.concatenate([np.tile(row, 2), [-1, -1]]).astype(np.int64)
    has_sqrt = np.any(cs != 0.0, axis=1)
    return HalfPlanes(
        np.ascontiguousarray(al), np.ascontiguousarray(be), np.ascontiguousarray(cs),
        np.ascontiguousarray(ga), end, row, has_sqrt,
    )


def linear_projection(hp: HalfPlanes) -> tuple[FloatArray, FloatArray]:
    """Exact projection onto v of every interval's polygon P_k (sqrt terms ignored).

    Fourier-Motzkin: every pair of an upper bound ``v' <= q_U - p_U v`` (beta > 0) and a lower
    bound ``v' >= p_L v - q_L`` (beta < 0) gives ``(p_U + p_L) v <= q_U + q_L``; constraints
    with beta = 0 bound v directly.  The projection of a polygon is exactly the intersection of
    these (the elimination is exact for one variable).

    Returns
    -------
    lo, hi : ndarray, shape (N,)
        The projection is [lo, hi] (empty where lo > hi).
    """
    n = hp.alpha.shape[0]
    lo = np.zeros(n)
    hi = np.full(n, np.inf)
    for start in range(0, n, _CHUNK):
        sl = slice(start, min(start + _CHUNK, n))
        al, be, ga = hp.alpha[sl], hp.beta[sl], hp.gamma[sl]
        pos, neg, zero = be > 0, be < 0, be == 0
        absb = np.where(zero, 1.0, np.abs(be))
        p = al / absb
        q = ga / absb
        p_u = np.where(pos, p, 0.0)
        q_u = np.where(pos, q, np.inf)
        p_l = np.where(neg, p, 0.0)
        q_l = np.where(neg, q, np.inf)
        kappa = np.concatenate(
            [(p_u[:, :, None] + p_l[:, None, :]).reshape(al.shape[0], -1),
             np.where(zero, al, 0.0)], axis=1)
        rho = np.concatenate(
            [(q_u[:, :, None] + q_l[:, None, :]).reshape(al.shape[0], -1),
             np.where(zero, ga, np.inf)], axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = rho / kappa
        up = np.where(kappa > 0, bound, np.inf).min(axis=1)
        down = np.where(kappa < 0, bound, -np.inf).max(axis=1)
        impossible = np.any((kappa == 0) & (rho < 0), axis=1)
        lo[sl] = np.maximum(down, 0.0)
        hi[sl] = np.where(impossible, -1.0, up)
    return lo, hi
