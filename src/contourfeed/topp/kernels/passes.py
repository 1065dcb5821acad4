"""The solver's two sequential passes: the backward controllable sets and the greedy forward pass."""

from __future__ import annotations

import numpy as np
from numba import njit

from contourfeed.topp.kernels.common import (
    EMPTY_CONTROLLABLE,
    END_CAP,
    OK,
    START_NOT_CONTROLLABLE,
    _tol,
)
from contourfeed.topp.kernels.rows import _fold_interval
from contourfeed.topp.kernels.stage import (
    _is_defect,
    _relax,
    _scratch,
    fill_stage,
    forward_range,
    stage_backward_at,
    stage_projections,
)


@njit(cache=True)
def backward_pass(rows, layout, delta, cap, v_end, relax=False, known=None):
    """Controllable sets K_k = [klo_k, khi_k]: speeds from which the end can be reached.

    Fills the folded bounds of the rows (``rows[6]``, :func:`fold_bounds`) on the way: the
    rows are read once, interval by interval, while they are in cache.

    K_N = {v_end}; K_k is the projection onto v of P_k with v' restricted to K_k+1 and v to
    v <= cap_k (:func:`stage_backward`).  With ``relax`` the non-lattice constraints are
    dropped (a relaxation whose greedy profile bounds the optimum from above in speed).
    ``known`` (N, 4), optional: ``stage[:, :4]`` of an earlier pass on the same rows and grid
    without ``relax`` (the projections of the intervals with sqrt terms depend on nothing
    else; about half of a pass with viscous rows): taken instead of computed again.

    Returns
    -------
    klo, khi : ndarray, shape (N + 1,)
    stage : ndarray, shape (N, 7)
        For intervals with sqrt terms: qlo, qhi, plo, phi (projections onto v' and v); then
        at, x_lo, x_hi of :func:`stage_backward_at` (for :func:`forward_pass`).
    flags : ndarray of int8, shape (N,)
        Bit 1: the interval has sqrt terms; bit 2: a non-lattice constraint (alpha, beta > 0).
    code : int
        OK, END_CAP (v_end > cap_N) or EMPTY_CONTROLLABLE.
    where : int
        Grid index of the failure (-1 if none).
    """
    n = delta.size
    end = layout[2]
    klo = np.zeros(n + 1)
    khi = np.zeros(n + 1)
    stage = np.zeros((n, 7))
    stage[:, 4] = np.nan
    flags = np.zeros(n, np.int8)
    if v_end > cap[n] + _tol(v_end, cap[n]):
        return klo, khi, stage, flags, END_CAP, n
    klo[n] = v_end
    khi[n] = v_end
    al, be, cs, ga, pu, qu, pl, ql = _scratch(layout)
    _, b, _, d, lower, upper, bounds = rows
    fold_e, fold_r = layout[3], layout[4]
    for k in range(n - 1, -1, -1):
        _fold_interval(b, d, lower, upper, fold_e, fold_r, k, bounds[k])
        sq = fill_stage(rows, layout, delta, k, al, be, cs, ga)
        flags[k] = (1 if sq else 0) + (2 if (not sq and _is_defect(al, be, ga)) else 0)
        if relax and not sq:
            _relax(al, be, cs, ga)
        if sq:
            if known is not None and not relax:
                stage[k, 0], stage[k, 1], stage[k, 2], stage[k, 3] = known[k, 0], known[k, 1], known[k, 2], known[k, 3]
            else:
                plo, phi, qlo, qhi = stage_projections(al, be, cs, ga, end, sq, pu, qu, pl, ql)
                stage[k, 0], stage[k, 1], stage[k, 2], stage[k, 3] = qlo, qhi, plo, phi
        st = stage[k]
        lo, hi, ok, at, x_lo, x_hi = stage_backward_at(
            al, be, cs, ga, end, sq, st[0], st[1], st[2], st[3], klo[k + 1], khi[k + 1], cap[k],
            pu, qu, pl, ql)
        if not ok:
            return klo, khi, stage, flags, EMPTY_CONTROLLABLE, k
        klo[k] = lo
        khi[k] = hi
        st[4], st[5], st[6] = at, x_lo, x_hi
    return klo, khi, stage, flags, OK, -1


@njit(cache=True)
def _forward_value(lo, hi, lo_n, hi_n):
    # lo > hi only by rounding here (v_k is in K_k): keep the value inside K_k+1
    if lo <= hi:
        return max(min(hi, hi_n), lo_n)
    return min(max(lo, lo_n), hi_n)


@njit(cache=True)
def forward_pass(rows, layout, delta, klo, khi, v_start, stage, relax=False):
    """Greedy forward pass: v_k+1 = the largest admissible v' after v_k inside K_k+1.

    Where v_k is the point at which :func:`backward_pass` (same klo, khi, relax) evaluated the
    one-step map (``stage[k, 4]``; mostly v_k = khi_k, on the braking curves), its result
    ``stage[k, 5:7]`` is taken: bitwise the same, without rebuilding the interval.

    Returns
    -------
    v : ndarray, shape (N + 1,)
    code : int
        OK or START_NOT_CONTROLLABLE.
    """
    n = delta.size
    end = layout[2]
    v = np.zeros(n + 1)
    if v_start > khi[0] + _tol(v_start, khi[0]) or v_start < klo[0] - _tol(v_start, klo[0]):
        return v, START_NOT_CONTROLLABLE
    v[0] = v_start
    al, be, cs, ga, _, _, _, _ = _scratch(layout)
    for k in range(n):
        if v[k] == stage[k, 4]:
            lo, hi = stage[k, 5], stage[k, 6]
        else:
            sq = fill_stage(rows, layout, delta, k, al, be, cs, ga)
            if relax and not sq:
                _relax(al, be, cs, ga)
            lo, hi = forward_range(al, be, cs, ga, end, v[k], klo[k + 1], khi[k + 1])
        v[k + 1] = _forward_value(lo, hi, klo[k + 1], khi[k + 1])
    return v, OK
