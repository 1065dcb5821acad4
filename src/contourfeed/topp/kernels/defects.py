"""Repair of lattice defects: window trials, reruns of the passes and the box search.

Where the greedy profile breaks a row that is not closed under componentwise max (a lattice
defect), these kernels search for the fastest profile that keeps it, window by window."""

from __future__ import annotations

import numpy as np
from numba import njit

from contourfeed.topp.kernels.common import (
    EMPTY_CONTROLLABLE,
    END_CAP,
    MERGE_TOL,
    OK,
    START_NOT_CONTROLLABLE,
    _tol,
)
from contourfeed.topp.kernels.passes import _forward_value
from contourfeed.topp.kernels.rows import duration
from contourfeed.topp.kernels.stage import (
    _relax,
    _scratch,
    fill_stage,
    forward_range,
    stage_backward,
    stage_backward_at,
)


@njit(cache=True)
def window_trial(rows, layout, delta, stage, flags, cap, klo, khi, v, v_start, k_low, cap_low,
                 cap_high, wlo, whi, wv, commit, span, wmap):
    """Change in duration when the caps at grid points k_low, k_low + 1 become cap_low, cap_high.

    The base (klo, khi, v) solves the problem with the caps ``cap`` (read elsewhere only).
    K_j changes only for j <= k_low + 1; going backward it is recomputed until it holds the
    base v_j again (before that, the base profile stays inside the new sets, so the new
    greedy profile is the base one); v changes only from there until it agrees with the base
    again going forward.  K_j below the window are not updated by ``commit`` (they may be
    larger than the new ones; the caller recomputes the final profile, :func:`rerun_passes`).
    Only that window is recomputed (scratch arrays wlo, whi, wv of length N + 1).  With
    ``commit`` the window is written into klo, khi, v.  ``span`` (2,) receives the grid
    points j_stop .. k_last the trial read (the base outside them does not enter; all of
    0 .. N when infeasible) and a commit wrote (inside them).  ``wmap`` (N, 3), scratch: the
    one-step maps that the window's sets evaluated (:func:`stage_backward_at`), which the
    window's forward part takes where it arrives at their v (on the new braking curve), as
    :func:`forward_pass` does.

    Returns
    -------
    change : float
        New duration minus base duration (s); +inf if the new caps make it infeasible.
    """
    n = delta.size
    end = layout[2]
    al, be, cs, ga, pu, qu, pl, ql = _scratch(layout)
    span[0] = 0
    span[1] = n
    k_high = k_low + 1
    if k_high == n:
        if cap_high < klo[n] - _tol(cap_high, klo[n]):
            return np.inf
        wlo[n] = klo[n]
        whi[n] = klo[n]  # K_N = {v_end}
    else:
        fill_stage(rows, layout, delta, k_high, al, be, cs, ga)
        st = stage[k_high]
        lo, hi, ok, at, x_lo, x_hi = stage_backward_at(
            al, be, cs, ga, end, flags[k_high] & 1 == 1, st[0], st[1], st[2], st[3],
            klo[k_high + 1], khi[k_high + 1], cap_high, pu, qu, pl, ql)
        if not ok:
            return np.inf
        wlo[k_high] = lo
        whi[k_high] = hi
        wmap[k_high, 0], wmap[k_high, 1], wmap[k_high, 2] = at, x_lo, x_hi
    j_stop = -1
    j = k_low
    while j >= 0:
        capj = cap_low if j == k_low else cap[j]
        fill_stage(rows, layout, delta, j, al, be, cs, ga)
        st = stage[j]
        lo, hi, ok, at, x_lo, x_hi = stage_backward_at(
            al, be, cs, ga, end, flags[j] & 1 == 1, st[0], st[1], st[2], st[3], wlo[j + 1],
            whi[j + 1], capj, pu, qu, pl, ql)
        if not ok:
            return np.inf
        wlo[j] = lo
        whi[j] = hi
        wmap[j, 0], wmap[j, 1], wmap[j, 2] = at, x_lo, x_hi
        # the base profile up to j stays inside the new sets (they are the pre-images of the
        # new K_j, which holds v_j), so the new greedy profile equals it up to j
        if j < k_low and lo <= v[j] <= hi:
            j_stop = j
            break
        j -= 1
    if j_stop < 0:
        if v_start > whi[0] + _tol(v_start, whi[0]) or v_start < wlo[0] - _tol(v_start, wlo[0]):
            return np.inf
        j_stop = 0
    change = 0.0
    wv[j_stop] = v[j_stop]
    k_last = n
    for k in range(j_stop, n):
        if k + 1 <= k_high:
            lo_n, hi_n = wlo[k + 1], whi[k + 1]
        else:
            lo_n, hi_n = klo[k + 1], khi[k + 1]
        if k < n and k <= k_high and wv[k] == wmap[k, 0]:
            # the map the window's set K_k evaluated at this v, with the same K_k+1
            lo, hi = wmap[k, 1], wmap[k, 2]
        else:
            fill_stage(rows, layout, delta, k, al, be, cs, ga)
            lo, hi = forward_range(al, be, cs, ga, end, wv[k], lo_n, hi_n)
        x = _forward_value(lo, hi, lo_n, hi_n)
        wv[k + 1] = x
        s_new = np.sqrt(max(wv[k], 0.0)) + np.sqrt(max(x, 0.0))
        s_old = np.sqrt(max(v[k], 0.0)) + np.sqrt(max(v[k + 1], 0.0))
        if s_new <= 0.0:
            return np.inf
        change += 2.0 * delta[k] / s_new - (2.0 * delta[k] / s_old if s_old > 0.0 else np.inf)
        if k + 1 > k_high and abs(x - v[k + 1]) <= MERGE_TOL * x:
            k_last = k + 1
            break
    span[0] = j_stop
    span[1] = k_last
    if commit:
        _commit_window(klo, khi, v, wlo, whi, wv, j_stop, k_last, k_high)
    return change


@njit(cache=True)
def tight_defects(rows, layout, delta, flags, v, rel):
    """Non-lattice constraints (alpha, beta > 0) tight (or violated) in v: k, (alpha, beta, gamma).

    A constraint counts when alpha v_k + beta v_k+1 >= gamma - rel * scale; rel < 0 lists the
    violated ones only.
    """
    n = delta.size
    al, be, cs, ga, _, _, _, _ = _scratch(layout)
    n_defect = 0
    for k in range(n):
        if flags[k] & 2 != 0:
            n_defect += 1
    count = 0
    # at most every constraint of every flagged interval (allocated once: arrays grown inside
    # the loop would be reference-counted at every step)
    out_k = np.zeros(n_defect * al.size, np.int64)
    out = np.zeros((n_defect * al.size, 3))
    for k in range(n):
        if flags[k] & 2 == 0:
            continue
        fill_stage(rows, layout, delta, k, al, be, cs, ga)
        for i in range(al.size):
            if al[i] > 0.0 and be[i] > 0.0 and ga[i] < np.inf:
                lhs = al[i] * v[k] + be[i] * v[k + 1]
                scale = abs(al[i] * v[k]) + abs(be[i] * v[k + 1]) + abs(ga[i])
                if lhs >= ga[i] - rel * scale:
                    out_k[count] = k
                    out[count, 0] = al[i]
                    out[count, 1] = be[i]
                    out[count, 2] = ga[i]
                    count += 1
    return out_k[:count], out[:count]


@njit(cache=True)
def rerun_passes(rows, layout, delta, stage, flags, cap_base, cap_new, v_end, v_start, klo, khi,
                 v, relax):
    """Both passes for the caps ``cap_new`` (and with ``relax`` the non-lattice rows relaxed,
    see :func:`_relax`), given the passes (klo, khi, v) for ``cap_base`` without relaxation.

    Only what changes is recomputed: going backward, K_k is computed where the cap at k or
    the constraints of interval k differ or K_k+1 differs from the base; elsewhere it is the
    base set (the same inputs give bitwise the same result).  The forward pass likewise
    recomputes v_k+1 only where v_k, K_k+1 or interval k differ.  The result is bitwise that
    of :func:`backward_pass` and :func:`forward_pass` with cap_new (and relax), at the cost of
    the windows around the changes.

    Returns
    -------
    klo, khi, v : ndarray, shape (N + 1,)
    code : int
        OK, END_CAP, EMPTY_CONTROLLABLE or START_NOT_CONTROLLABLE.
    """
    n = delta.size
    end = layout[2]
    klo2 = klo.copy()
    khi2 = khi.copy()
    v2 = v.copy()
    if v_end > cap_new[n] + _tol(v_end, cap_new[n]):
        return klo2, khi2, v2, END_CAP
    al, be, cs, ga, pu, qu, pl, ql = _scratch(layout)
    same = True  # K_k+1 equals the base set
    for k in range(n - 1, -1, -1):
        own = cap_new[k] != cap_base[k] or (relax and flags[k] & 2 == 2)
        if same and not own:
            continue
        sq = fill_stage(rows, layout, delta, k, al, be, cs, ga)
        if relax and not sq:
            _relax(al, be, cs, ga)
        st = stage[k]
        lo, hi, ok = stage_backward(al, be, cs, ga, end, sq, st[0], st[1], st[2], st[3],
                                    klo2[k + 1], khi2[k + 1], cap_new[k], pu, qu, pl, ql)
        if not ok:
            return klo2, khi2, v2, EMPTY_CONTROLLABLE
        klo2[k] = lo
        khi2[k] = hi
        same = lo == klo[k] and hi == khi[k]
    if v_start > khi2[0] + _tol(v_start, khi2[0]) or v_start < klo2[0] - _tol(v_start, klo2[0]):
        return klo2, khi2, v2, START_NOT_CONTROLLABLE
    same = True  # v_k equals the base value
    for k in range(n):
        own = relax and flags[k] & 2 == 2
        if same and not own and klo2[k + 1] == klo[k + 1] and khi2[k + 1] == khi[k + 1]:
            continue
        sq = fill_stage(rows, layout, delta, k, al, be, cs, ga)
        if relax and not sq:
            _relax(al, be, cs, ga)
        lo, hi = forward_range(al, be, cs, ga, end, v2[k], klo2[k + 1], khi2[k + 1])
        x = _forward_value(lo, hi, klo2[k + 1], khi2[k + 1])
        v2[k + 1] = x
        same = x == v[k + 1]
    return klo2, khi2, v2, OK


@njit(cache=True)
def _box_caps(cap, dk, dal, dbe, dga, theta, d, th, k):
    """Caps at grid points k, k + 1: the given caps and the boxes of the defects near k,
    defect d at th and the others at theta (see :func:`resolve_boxes`)."""
    c_low = cap[k]
    c_high = cap[k + 1]
    for e in range(dk.size):
        j = dk[e]
        if j < k - 1 or j > k + 1:
            continue
        t = th if e == d else theta[e]
        if j == k:
            c_low = min(c_low, t)
            c_high = min(c_high, max((dga[e] - dal[e] * t) / dbe[e], 0.0))
        elif j == k + 1:
            c_high = min(c_high, t)
        else:
            c_low = min(c_low, max((dga[e] - dal[e] * t) / dbe[e], 0.0))
    return c_low, c_high


@njit(cache=True)
def _commit_window(klo, khi, v, wlo, whi, wv, j_stop, k_last, k_high):
    """Write the window of the last :func:`window_trial` (scratch wlo, whi, wv) into the base,
    as its ``commit`` does."""
    for j in range(j_stop + 1, k_high + 1):
        klo[j] = wlo[j]
        khi[j] = whi[j]
    for j in range(j_stop + 1, k_last + 1):
        v[j] = wv[j]


@njit(cache=True)
def _touch(clean, read_lo, read_hi, span):
    """A commit wrote grid points span[0] .. span[1]: the checks that read there are stale."""
    for e in range(clean.size):
        if clean[e] and read_lo[e] <= span[1] and read_hi[e] >= span[0]:
            clean[e] = False


@njit(cache=True)
def _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v, v_start, cap, dk,
                dal, dbe, dga, theta, d, th, wlo, whi, wv, span):
    k = dk[d]
    c_low, c_high = _box_caps(cap, dk, dal, dbe, dga, theta, d, th, k)
    return window_trial(rows, layout, delta, stage, flags, base_caps, klo, khi, v, v_start, k,
                        c_low, c_high, wlo, whi, wv[0], False, span, wv[1])


@njit(cache=True)
def resolve_boxes(rows, layout, delta, stage, flags, cap, klo, khi, v, v_start, v_greedy,
                  khi_greedy, dk, dal, dbe, dga, groups, t_relaxed, gap_tol, iterations, sweeps):
    """Block coordinate descent over the boxes of the defects (:func:`solver._resolve_defects`).

    Defect e is ``dal v_k + dbe v_k+1 <= dga`` at k = dk[e], replaced by the box
    ``v_k <= theta_e``, ``v_k+1 <= (dga - dal theta_e) / dbe``; theta starts at the greedy v_k.
    Each defect of each group (groups[g] lists defect indices, -1 padded) gets a
    golden-section search on its theta over windows of the grid (:func:`window_trial`), in
    sweeps until the duration stops improving; a group is skipped once the duration is within
    gap_tol of the relaxation's (t_relaxed > 0).  A defect whose greedy v_k is on its braking
    curve (v_k = khi_k) tests the bottom end of its box first, where such boxes usually end
    up.  klo, khi, v are updated in place.

    Returns
    -------
    base_caps : ndarray, shape (N + 1,)
        The caps with the chosen boxes.
    """
    n = delta.size
    theta = np.empty(dk.size)
    for e in range(dk.size):
        theta[e] = v[dk[e]]
    base_caps = cap.copy()
    wlo = np.empty(n + 1)
    whi = np.empty(n + 1)
    # the trial's profile and its one-step maps (window_trial's wv and wmap)
    wv = (np.empty(n + 1), np.full((n, 3), np.nan))
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    best_t = duration(v, delta)
    # defects found at their minimum, and the grid points their checks read: until a commit
    # writes there, checking again would give the same answer
    clean = np.zeros(dk.size, np.bool_)
    read_lo = np.zeros(dk.size, np.int64)
    read_hi = np.zeros(dk.size, np.int64)
    span = np.zeros(2, np.int64)
    for g in range(groups.shape[0]):
        if t_relaxed > 0 and best_t - t_relaxed <= gap_tol * best_t:
            break
        for _ in range(sweeps):
            start_t = best_t
            for gi in range(groups.shape[1]):
                d = groups[g, gi]
                if d < 0:
                    break
                if clean[d]:
                    continue
                k = dk[d]
                al, be, ga = dal[d], dbe[d], dga[d]
                # theta above the greedy v_k only lowers the cap on v_k+1
                top = min(v_greedy[k], ga / al)
                bottom = max(0.0, (ga - be * khi_greedy[k + 1]) / al)
                if not top > bottom:
                    continue  # stays so: top and bottom do not depend on the others
                here = min(max(theta[d], bottom), top)
                step = 1e-7 * (top - bottom)
                width = ratio**iterations * (top - bottom)
                if here >= top and v_greedy[k] >= khi_greedy[k]:
                    # greedy v_k on its braking curve: the box usually moves to its bottom end,
                    # where v_k+1 reaches its bound; test that end first (the end test below)
                    # and skip the probe next to theta when it is the minimum
                    f_in = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                       v_start, cap, dk, dal, dbe, dga, theta, d,
                                       bottom + width, wlo, whi, wv, span)
                    fb = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                     v_start, cap, dk, dal, dbe, dga, theta, d, bottom, wlo, whi,
                                     wv, span)
                    if fb <= f_in and fb < -1e-15 * best_t:
                        theta[d] = bottom
                        c_low, c_high = _box_caps(cap, dk, dal, dbe, dga, theta, d, bottom, k)
                        _commit_window(klo, khi, v, wlo, whi, wv[0], span[0], span[1], k + 1)
                        base_caps[k] = c_low
                        base_caps[k + 1] = c_high
                        best_t = duration(v, delta)
                        _touch(clean, read_lo, read_hi, span)
                        continue
                c1 = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                 v_start, cap, dk, dal, dbe, dga, theta, d,
                                 max(here - step, bottom), wlo, whi, wv, span)
                read_lo[d], read_hi[d] = span[0], span[1]
                if c1 >= 0.0:
                    if here >= top:
                        clean[d] = True
                        continue
                    c2 = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                     v_start, cap, dk, dal, dbe, dga, theta, d,
                                     min(here + step, top), wlo, whi, wv, span)
                    if c2 >= 0.0:
                        read_lo[d] = min(read_lo[d], span[0])
                        read_hi[d] = max(read_hi[d], span[1])
                        clean[d] = True
                        continue  # g is convex: its minimum is within a step of theta
                # g is convex: where it does not decrease within the final bracket's width of
                # an end, that end is the minimum (to the precision of the search below); the
                # common case, where the box moves to the end that lets v_k+1 reach its bound
                # (the end itself is tried last: its window stays in the scratch arrays, to be
                # committed from there)
                f_in = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                   v_start, cap, dk, dal, dbe, dga, theta, d, bottom + width,
                                   wlo, whi, wv, span)
                fb = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                 v_start, cap, dk, dal, dbe, dga, theta, d, bottom, wlo, whi, wv,
                                 span)
                xb = bottom
                found = fb <= f_in
                if not found:
                    f_in = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                       v_start, cap, dk, dal, dbe, dga, theta, d, top - width,
                                       wlo, whi, wv, span)
                    ft = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                     v_start, cap, dk, dal, dbe, dga, theta, d, top, wlo, whi, wv,
                                     span)
                    if ft <= f_in:
                        fb, xb = ft, top
                        found = True
                if found:
                    if fb < -1e-15 * best_t:
                        theta[d] = xb
                        c_low, c_high = _box_caps(cap, dk, dal, dbe, dga, theta, d, xb, k)
                        _commit_window(klo, khi, v, wlo, whi, wv[0], span[0], span[1], k + 1)
                        base_caps[k] = c_low
                        base_caps[k + 1] = c_high
                        best_t = duration(v, delta)
                        _touch(clean, read_lo, read_hi, span)
                    continue
                # golden-section search on [bottom, top]; ties go to the smaller theta
                lo, hi = bottom, top
                x1 = hi - ratio * (hi - lo)
                x2 = lo + ratio * (hi - lo)
                f1 = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                 v_start, cap, dk, dal, dbe, dga, theta, d, x1, wlo, whi, wv, span)
                f2 = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                 v_start, cap, dk, dal, dbe, dga, theta, d, x2, wlo, whi, wv, span)
                fb = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                 v_start, cap, dk, dal, dbe, dga, theta, d, hi, wlo, whi, wv, span)
                xb = hi
                fl = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                 v_start, cap, dk, dal, dbe, dga, theta, d, lo, wlo, whi, wv, span)
                if fl < fb or (fl == fb and lo < xb):
                    fb, xb = fl, lo
                if f1 < fb or (f1 == fb and x1 < xb):
                    fb, xb = f1, x1
                if f2 < fb or (f2 == fb and x2 < xb):
                    fb, xb = f2, x2
                for _ in range(iterations):
                    if f1 <= f2:
                        hi, x2, f2 = x2, x1, f1
                        x1 = hi - ratio * (hi - lo)
                        f1 = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi,
                                         v, v_start, cap, dk, dal, dbe, dga, theta, d, x1,
                                         wlo, whi, wv, span)
                        if f1 < fb or (f1 == fb and x1 < xb):
                            fb, xb = f1, x1
                    else:
                        lo, x1, f1 = x1, x2, f2
                        x2 = lo + ratio * (hi - lo)
                        f2 = _box_change(rows, layout, delta, stage, flags, base_caps, klo, khi,
                                         v, v_start, cap, dk, dal, dbe, dga, theta, d, x2,
                                         wlo, whi, wv, span)
                        if f2 < fb or (f2 == fb and x2 < xb):
                            fb, xb = f2, x2
                if fb < -1e-15 * best_t:
                    theta[d] = xb
                    c_low, c_high = _box_caps(cap, dk, dal, dbe, dga, theta, d, xb, k)
                    window_trial(rows, layout, delta, stage, flags, base_caps, klo, khi, v,
                                 v_start, k, c_low, c_high, wlo, whi, wv[0], True, span, wv[1])
                    base_caps[k] = c_low
                    base_caps[k + 1] = c_high
                    best_t = duration(v, delta)
                    _touch(clean, read_lo, read_hi, span)
            if best_t >= start_t * (1 - 1e-13):
                break
    return base_caps
