"""Rows of an interval as constraints on the pair (v_k, v_k+1), and their projections.

With ``u_k = (v_k+1 - v_k) / (2 Δ_k)`` a row at end 0 of interval k reads

    (b - a/2Δ) v_k + (a/2Δ) v_k+1 + c sqrt(v_k) + d     in [lower, upper]

and at end 1

    (-a/2Δ) v_k + (b + a/2Δ) v_k+1 + c sqrt(v_k+1) + d  in [lower, upper].

Each side of a row is one constraint ``alpha v + beta v' + C sqrt(x) <= gamma`` with ``x = v``
(end 0) or ``x = v'`` (end 1); the whole interval is the set P_k of admissible pairs.  Every
constraint is scaled to unit size (max of |alpha|, |beta|, |C|), which changes nothing but the
rounding.  Four more constraints bound v and v' (v >= 0, v' >= 0 at least).

For intervals without sqrt terms P_k is a convex polygon, and its projection onto v (the speeds
from which *some* admissible step exists) is computed exactly by Fourier-Motzkin elimination of
v' (:func:`contourfeed.topp.kernels.linear_projection`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.topp.constraints import ConstraintRows

FloatArray = NDArray[np.float64]

#: |beta| below this (after scaling to unit size) counts as zero: the constraint is on v alone.
BETA_ZERO = 1e-12


@dataclass(frozen=True)
class HalfPlanes:
    """Constraints ``alpha v + beta v' + csq sqrt(x) <= gamma`` of every interval.

    Attributes
    ----------
    alpha, beta, csq, gamma : ndarray, shape (N, M)
        Up to 4 R + 4 constraints per interval (two sides of R rows at two ends, then the
        bounds v >= vlo, v <= vhi, v' >= wlo, v' <= whi into which constraints on v alone or
        v' alone are folded); an absent side (infinite bound) is ``0 <= +inf``.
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


def half_planes(rows: ConstraintRows, delta: FloatArray, compact: bool = True) -> HalfPlanes:
    """Turn rows into constraints on (v_k, v_k+1).

    Parameters
    ----------
    rows : ConstraintRows
        Rows of shape (N, 2, R).
    delta : ndarray, shape (N,)
        Interval lengths s_k+1 - s_k (> 0).
    compact : bool
        Fold rows with a = c = 0 on every interval (bounds on v alone or v' alone) into four
        bounds per interval; their row identity is lost (use False to find which row makes an
        interval infeasible).
    """
    from contourfeed.topp.kernels import build_half_planes

    r = rows.n_rows
    present = np.isfinite(rows.upper).any(axis=0) | np.isfinite(rows.lower).any(axis=0)  # (2, R)
    pure = np.all((rows.a == 0.0) & (rows.c == 0.0), axis=0) if compact else np.zeros((2, r), bool)
    keep_e, keep_r = np.nonzero(present & ~pure)
    fold_e, fold_r = np.nonzero(present & pure)
    al, be, cs, ga = build_half_planes(
        rows.a, rows.b, rows.c, rows.d, rows.lower, rows.upper, np.ascontiguousarray(delta, float),
        keep_e.astype(np.int64), keep_r.astype(np.int64), fold_e.astype(np.int64),
        fold_r.astype(np.int64), BETA_ZERO,
    )
    end = np.concatenate([np.repeat(keep_e, 2), [0, 0, 1, 1]]).astype(np.int64)
    row = np.concatenate([np.repeat(keep_r, 2), [-1, -1, -1, -1]]).astype(np.int64)
    has_sqrt = np.any(cs != 0.0, axis=1)
    return HalfPlanes(al, be, cs, ga, end, row, has_sqrt)


def linear_projection(hp: HalfPlanes) -> tuple[FloatArray, FloatArray]:
    """Exact projection onto v of every interval's polygon (see :func:`kernels.linear_projection`)."""
    from contourfeed.topp.kernels import linear_projection as kernel

    return kernel(hp.alpha, hp.beta, hp.gamma)
