"""Step 1 of the paper: the boundary feed and the maximum-velocity curve, vectorised.

Both are evaluated at both ends of every interval with that interval's own rows, shape (N, 2),
so that jumps at block joins and friction reversals (C0 discontinuities) are kept.

- boundary feed: the largest sd with sdd = 0 that meets every row (the paper's step 1);
- maximum-velocity curve: the largest sd at which *some* sdd meets every row at that point.

In w = sd a row side is ``A w^2 + B w + C <= 0`` (sdd fixed) or, after eliminating sdd between
a pair of sides with opposite signs of their sdd coefficient, again such a quadratic (exact
Fourier-Motzkin for the one variable sdd).  A set {w >= 0: A w^2 + B w + C <= 0} with A < 0 can
have two pieces; the upper one (unbounded) is taken, as in the solver.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.topp.constraints import ConstraintRows

FloatArray = NDArray[np.float64]


def quadratic_set(qa: FloatArray, qb: FloatArray, qc: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Interval [lo, hi] of {w >= 0 : qa w^2 + qb w + qc <= 0} (upper piece; empty: lo > hi)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lo = np.zeros(np.shape(qa))
        hi = np.full(np.shape(qa), np.inf)
        empty = np.zeros(np.shape(qa), bool)
        lin = qa == 0.0
        root = -qc / qb
        lin_pos = lin & (qb > 0)
        lin_neg = lin & (qb < 0)
        lin_zero = lin & (qb == 0)
        hi = np.where(lin_pos, root, hi)
        lo = np.where(lin_neg, np.maximum(root, 0.0), lo)
        empty |= lin_zero & (qc > 0)
        disc = qb * qb - 4.0 * qa * qc
        sq = np.sqrt(np.maximum(disc, 0.0))
        t = -0.5 * (qb + np.where(qb >= 0, sq, -sq))
        r_a = np.where(t != 0, t / qa, 0.0)
        r_b = np.where(t != 0, qc / t, 0.0)
        r1 = np.minimum(r_a, r_b)
        r2 = np.maximum(r_a, r_b)
        up = qa > 0
        empty |= up & ((disc < 0) | (r2 < 0))
        lo = np.where(up, np.maximum(r1, 0.0), lo)
        hi = np.where(up, r2, hi)
        down = (qa < 0) & (disc > 0) & (r2 > 0)
        lo = np.where(down, r2, lo)
        lo = np.where(empty, 1.0, lo)
        hi = np.where(empty, -1.0, hi)
    return lo, hi


def _sides(rows: ConstraintRows, sl: slice) -> tuple[FloatArray, ...]:
    """Sides ``a u + b w^2 + c w + e <= 0`` of the rows, shape (n, 2, 2R)."""
    a, b, c, d = rows.a[sl], rows.b[sl], rows.c[sl], rows.d[sl]
    up, lo = rows.upper[sl], rows.lower[sl]
    e_up = np.where(np.isfinite(up), d - np.where(np.isfinite(up), up, 0.0), -np.inf)
    e_lo = np.where(np.isfinite(lo), np.where(np.isfinite(lo), lo, 0.0) - d, -np.inf)
    cat = lambda x, y: np.concatenate([x, y], axis=2)  # noqa: E731
    present = cat(np.isfinite(up), np.isfinite(lo))
    sa, sb, sc, se = cat(a, -a), cat(b, -b), cat(c, -c), cat(e_up, e_lo)
    sa, sb, sc = (np.where(present, x, 0.0) for x in (sa, sb, sc))
    se = np.where(present, se, -1.0)
    return sa, sb, sc, se


def boundary_feed(rows: ConstraintRows) -> FloatArray:
    """The largest sd with sdd = 0 meeting every row, shape (N, 2) (0 where none does)."""
    sa, sb, sc, se = _sides(rows, slice(None))
    lo, hi = quadratic_set(sb, sc, se)
    lo, hi = lo.max(axis=2), hi.min(axis=2)
    return np.where(lo <= hi, np.minimum(hi, np.finfo(float).max), 0.0)


def max_velocity_curve(rows: ConstraintRows) -> FloatArray:
    """The largest sd at which some sdd meets every row, shape (N, 2) (0 where none)."""
    from contourfeed.topp.kernels import max_velocity

    sa, sb, sc, se = _sides(rows, slice(None))
    n, _, m = sa.shape
    flat = [np.ascontiguousarray(x.reshape(2 * n, m)) for x in (sa, sb, sc, se)]
    out = max_velocity(*flat).reshape(n, 2)
    return np.minimum(out, np.finfo(float).max)
