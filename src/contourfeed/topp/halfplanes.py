"""Rows of an interval as constraints on the pair (v_k, v_k+1), and their projections.

With ``u_k = (v_k+1 - v_k) / (2 Δ_k)`` a row at end 0 of interval k reads

    (b - a/2Δ) v_k + (a/2Δ) v_k+1 + c sqrt(v_k) + d     in [lower, upper]

and at end 1

    (-a/2Δ) v_k + (b + a/2Δ) v_k+1 + c sqrt(v_k+1) + d  in [lower, upper].

Each side of a row is one constraint ``alpha v + beta v' + C sqrt(x) <= gamma`` with ``x = v``
(end 0) or ``x = v'`` (end 1); the whole interval is the set P_k of admissible pairs.  Rows
without sdd and sqrt terms (speed limits, tool feed) fold into four bounds on v and v'
(v >= 0, v' >= 0 at least).  The kernels build these constraints interval by interval
(:func:`contourfeed.topp.kernels.fill_stage`); this module chooses the layout and gives the
whole arrays for diagnostics.

For intervals without sqrt terms P_k is a convex polygon, and its projection onto v (the speeds
from which *some* admissible step exists) is computed exactly by Fourier-Motzkin elimination of
v' (:func:`contourfeed.topp.kernels.linear_projection`), interval by interval inside the passes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.topp.constraints import ConstraintRows

FloatArray = NDArray[np.float64]



Layout = tuple[NDArray[np.int64], ...]


def rows_tuple(rows: ConstraintRows, compact: bool = True,
               fold: bool = True) -> tuple[tuple, Layout, NDArray[np.int64]]:
    """The kernels' view of the rows: ((a, b, c, d, lower, upper, bounds), layout, row).

    With ``fold`` False the bounds (N, 4) are left for
    :func:`contourfeed.topp.kernels.backward_pass` to fill (it must run first).
    """
    layout, row = stage_layout(rows, compact)
    from contourfeed.topp.kernels import fold_bounds

    if fold:
        bounds = fold_bounds(rows.b, rows.d, rows.lower, rows.upper, layout[3], layout[4])
    else:
        bounds = np.empty((rows.n_intervals, 4))
    return (rows.a, rows.b, rows.c, rows.d, rows.lower, rows.upper, bounds), layout, row


def stage_layout(rows: ConstraintRows, compact: bool = True):
    """Which (end, row) pairs become constraints and which fold into bounds on v or v'.

    Parameters
    ----------
    rows : ConstraintRows
    compact : bool
        Fold rows with a = c = 0 on every interval (bounds on v alone or v' alone) into four
        bounds per interval; their identity is lost (use False to find which row makes an
        interval infeasible).

    Returns
    -------
    layout : tuple
        (keep_e, keep_r, end, fold_e, fold_r) for :func:`contourfeed.topp.kernels.fill_stage`;
        fold_e, fold_r: the folded (end, row) pairs.
    row : ndarray of int, shape (2 K + 4,)
        Row index of every constraint column (-1 for the four bounds).
    """
    from contourfeed.topp.kernels import column_masks

    present, pure = column_masks(rows.a, rows.c, rows.lower, rows.upper)
    if not compact:
        pure[:] = False
    keep_e, keep_r = (x.astype(np.int64) for x in np.nonzero(present & ~pure))
    fold_e, fold_r = (x.astype(np.int64) for x in np.nonzero(present & pure))
    end = np.concatenate([np.repeat(keep_e, 2), [0, 0, 1, 1]]).astype(np.int64)
    row = np.concatenate([np.repeat(keep_r, 2), [-1, -1, -1, -1]]).astype(np.int64)
    return (keep_e, keep_r, end, fold_e, fold_r), row


@dataclass(frozen=True)
class HalfPlanes:
    """Constraints ``alpha v + beta v' + csq sqrt(x) <= gamma`` of every interval (diagnostics).

    Attributes
    ----------
    alpha, beta, csq, gamma : ndarray, shape (N, M)
        M = 2 K + 4: two sides of K kept (end, row) pairs, then the bounds v >= vlo, v <= vhi,
        v' >= wlo, v' <= whi; an absent side (infinite bound) is ``0 <= +inf``.
    end : ndarray of int, shape (M,)
        0 where the sqrt term is sqrt(v), 1 where it is sqrt(v').
    row : ndarray of int, shape (M,)
        Row index of every constraint (-1 for the bounds).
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
    """All intervals' constraints on (v_k, v_k+1) as arrays (see :func:`stage_layout`)."""
    from contourfeed.topp.kernels import build_half_planes

    kernel_rows, layout, row = rows_tuple(rows, compact)
    al, be, cs, ga, sq = build_half_planes(kernel_rows, layout, np.ascontiguousarray(delta, float))
    return HalfPlanes(al, be, cs, ga, layout[2], row, sq)


def projections(hp: HalfPlanes) -> tuple[FloatArray, FloatArray]:
    """Exact projection [lo, hi] onto v of every interval's admissible set, shapes (N,)."""
    from contourfeed.topp.kernels import all_projections

    return all_projections(hp.alpha, hp.beta, hp.csq, hp.gamma, hp.end, hp.has_sqrt)
