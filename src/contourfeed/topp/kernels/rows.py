"""Kernels vectorised over the whole grid: half planes, projections, step-1 curves, tightest
rows, profile arrays, folded bounds, column masks and the duration."""

from __future__ import annotations

import numpy as np
from numba import njit

from contourfeed.topp.kernels.stage import fill_stage, quad_clip, stage_projections


@njit(cache=True)
def build_half_planes(rows, layout, delta):
    """All intervals' constraints as arrays (N, 2 K + 4), plus has_sqrt (N,) (diagnostics)."""
    n = delta.size
    m = 2 * layout[0].size + 4
    al = np.zeros((n, m))
    be = np.zeros((n, m))
    cs = np.zeros((n, m))
    ga = np.zeros((n, m))
    sq = np.zeros(n, np.bool_)
    for k in range(n):
        sq[k] = fill_stage(rows, layout, delta, k, al[k], be[k], cs[k], ga[k])
    return al, be, cs, ga, sq


@njit(cache=True)
def all_projections(al, be, cs, ga, end, has_sqrt):
    """Projections onto v of every interval, (plo, phi) of shape (N,) (diagnostics)."""
    n, m = al.shape
    plo = np.zeros(n)
    phi = np.zeros(n)
    pu, qu, pl, ql = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for k in range(n):
        a, b, c, d = stage_projections(al[k], be[k], cs[k], ga[k], end, has_sqrt[k], pu, qu, pl, ql)
        plo[k] = a
        phi[k] = b
    return plo, phi


@njit(cache=True)
def step_one_curves(a, b, c, d, lower, upper):
    """Boundary feed and maximum-velocity curve at both ends of every interval, (N, 2) each.

    Each row side is ``A u + B w^2 + C w + E <= 0`` in u = sdd and w = sd.  The boundary feed
    takes u = 0: every side is a quadratic in w.  The maximum-velocity curve eliminates u
    between every pair of sides with opposite signs of A (Fourier-Motzkin), which leaves
    quadratics in w again; sides with A = 0 are such already.  The admissible w of each
    quadratic form an interval (the upper piece where there are two, see :func:`quad_clip`);
    the curve is the top of their intersection, 0 where it is empty.
    """
    n, _, r = a.shape
    bf = np.zeros((n, 2))
    mvc = np.zeros((n, 2))
    m = 2 * r
    sa = np.empty(m)
    sb = np.empty(m)
    sc = np.empty(m)
    se = np.empty(m)
    for k in range(n):
        for e in range(2):
            cnt = 0
            for j in range(r):
                up = upper[k, e, j]
                lo = lower[k, e, j]
                if up < np.inf:
                    sa[cnt], sb[cnt], sc[cnt], se[cnt] = a[k, e, j], b[k, e, j], c[k, e, j], d[k, e, j] - up
                    cnt += 1
                if lo > -np.inf:
                    sa[cnt], sb[cnt], sc[cnt], se[cnt] = -a[k, e, j], -b[k, e, j], -c[k, e, j], lo - d[k, e, j]
                    cnt += 1
            lo0, hi0 = 0.0, np.inf
            lo1, hi1 = 0.0, np.inf
            for i in range(cnt):
                lo0, hi0 = quad_clip(lo0, hi0, sb[i], sc[i], -se[i])
                ai = sa[i]
                if ai == 0.0:
                    lo1, hi1 = quad_clip(lo1, hi1, sb[i], sc[i], -se[i])
                    continue
                if ai < 0.0:
                    continue
                for jj in range(cnt):
                    aj = sa[jj]
                    if aj >= 0.0:
                        continue
                    qa = sb[i] / ai + sb[jj] / -aj
                    qb = sc[i] / ai + sc[jj] / -aj
                    qc = se[i] / ai + se[jj] / -aj
                    lo1, hi1 = quad_clip(lo1, hi1, qa, qb, -qc)
            # quad_clip works in x = w^2
            bf[k, e] = np.sqrt(hi0) if lo0 <= hi0 else 0.0
            mvc[k, e] = np.sqrt(hi1) if lo1 <= hi1 else 0.0
    return bf, mvc


@njit(cache=True, error_model="numpy")
def tightest_rows(a, b, c, d, lower, upper, u, v):
    """Per grid point the row with the least relative slack and that slack, shapes (N + 1,).

    Slack is scaled like :meth:`ConstraintRows.violation`; both ends touching a point count.
    (The slacks of one end are computed branch-free, which vectorises; no division by zero can
    occur, the scales are >= 1e-300.)
    """
    n, _, r = a.shape
    best = np.full(n + 1, np.inf)
    idx = np.full(n + 1, -1)
    slacks = np.empty(r)
    for k in range(n):
        for e in range(2):
            x = v[k + e]
            sx = np.sqrt(max(x, 0.0))
            uk = u[k]
            for j in range(r):
                t1 = a[k, e, j] * uk
                t2 = b[k, e, j] * x
                t3 = c[k, e, j] * sx
                dd = d[k, e, j]
                val = t1 + t2 + t3 + dd
                scale = abs(t1) + abs(t2) + abs(t3) + abs(dd)
                up = upper[k, e, j]
                lo = lower[k, e, j]
                has_up = up < np.inf
                has_lo = lo > -np.inf
                up_c = up if has_up else 0.0
                lo_c = lo if has_lo else 0.0
                up_f = abs(up_c)
                lo_f = abs(lo_c)
                s_up = (up_c - val) / max(scale + up_f + lo_f, 1e-300)
                s_lo = (val - lo_c) / max(scale + lo_f + up_f, 1e-300)
                s_up = s_up if has_up else np.inf
                s_lo = s_lo if has_lo else np.inf
                slacks[j] = min(s_up, s_lo)
            top = best[k + e]
            at = idx[k + e]
            for j in range(r):
                if slacks[j] < top:
                    top = slacks[j]
                    at = j
            best[k + e] = top
            idx[k + e] = at
    return idx, best


@njit(cache=True)
def profile_arrays(v, delta):
    """sd (N + 1,), sdd (N,) and t (N + 1,) of the speeds v = sd^2 >= 0 on the grid, and the
    first interval with zero speed at both ends (-1 if none; t is then not complete)."""
    n = delta.size
    sd = np.sqrt(v)
    u = np.empty(n)
    t = np.empty(n + 1)
    t[0] = 0.0
    total = 0.0
    for k in range(n):
        u[k] = (v[k + 1] - v[k]) / (2.0 * delta[k])
    for k in range(n):
        speed_sum = sd[k] + sd[k + 1]
        if speed_sum <= 0.0:
            return sd, u, t, k
        total += 2.0 * delta[k] / speed_sum
        t[k + 1] = total
    return sd, u, t, -1




@njit(cache=True)
def _fold_interval(b, d, lower, upper, fold_e, fold_r, k, out):
    """Bounds vlo, vhi, wlo, whi of interval k into out (4,) (see :func:`fold_bounds`)."""
    vlo = 0.0
    vhi = np.inf
    wlo = 0.0
    whi = np.inf
    for j in range(fold_e.size):
        e = fold_e[j]
        r = fold_r[j]
        coef = b[k, e, r]
        up = upper[k, e, r] - d[k, e, r]
        lo = lower[k, e, r] - d[k, e, r]
        if coef > 0.0:
            x_hi, x_lo = up / coef, lo / coef
        elif coef < 0.0:
            x_hi, x_lo = lo / coef, up / coef
        else:
            x_hi, x_lo = np.inf, -np.inf
            if up < 0.0 or lo > 0.0:
                x_hi = -1.0
        if e == 0:
            vhi = min(vhi, x_hi)
            vlo = max(vlo, x_lo)
        else:
            whi = min(whi, x_hi)
            wlo = max(wlo, x_lo)
    out[0] = vlo
    out[1] = vhi
    out[2] = wlo
    out[3] = whi


@njit(cache=True)
def fold_bounds(b, d, lower, upper, fold_e, fold_r):
    """Bounds vlo, vhi, wlo, whi (N, 4) on v and v' from the rows ``b x + d`` with a = c = 0.

    Elementwise over intervals; compiled because the rows are gathered with strides.  An
    impossible row (b = 0, d outside [lower, upper]) gives vhi = -1 (empty).
    """
    n = b.shape[0]
    out = np.empty((n, 4))
    for k in range(n):
        _fold_interval(b, d, lower, upper, fold_e, fold_r, k, out[k])
    return out


@njit(cache=True)
def column_masks(a, c, lower, upper):
    """Per (end, row): any finite bound (present) and a = c = 0 on every interval (pure), (2, R).

    One sweep over the intervals without early exit: rows of speed limits (a = c = 0) are
    read to the end anyway, and the branch-free sweep is vectorised.
    """
    n, _, r = a.shape
    m = 2 * r
    a2 = a.reshape(n, m)
    c2 = c.reshape(n, m)
    lo2 = lower.reshape(n, m)
    up2 = upper.reshape(n, m)
    finite = np.zeros(m, np.bool_)
    moving = np.zeros(m, np.bool_)
    for k in range(n):
        for j in range(m):
            finite[j] |= (up2[k, j] < np.inf) | (lo2[k, j] > -np.inf)
            moving[j] |= (a2[k, j] != 0.0) | (c2[k, j] != 0.0)
    return finite.reshape(2, r), ~moving.reshape(2, r)


@njit(cache=True)
def duration(v, delta):
    """T = sum 2 Δ_k / (sqrt(v_k) + sqrt(v_k+1)) (s); +inf if an interval has zero speed."""
    total = 0.0
    sa = np.sqrt(max(v[0], 0.0))
    for k in range(delta.size):
        sb = np.sqrt(max(v[k + 1], 0.0))
        if sa + sb <= 0.0:
            return np.inf
        total += 2.0 * delta[k] / (sa + sb)
        sa = sb
    return total
