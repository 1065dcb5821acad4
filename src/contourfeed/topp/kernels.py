"""Compiled kernels for the sequential passes of the solver (numba, cached).

All kernels take the constraints of :class:`~contourfeed.topp.halfplanes.HalfPlanes`:
``alpha v + beta v' + csq sqrt(x) <= gamma`` per interval, x = v (end 0) or v' (end 1).

One-step maps
-------------
``forward_range(k, v)`` is the exact set of v' admissible after v on interval k and
``reverse_range(k, v')`` the exact set of v before v'.  Without a sqrt term in the unknown the
rows are linear in it; a sqrt term in the unknown makes a row quadratic in w = sqrt(unknown),
solved in closed form (:func:`quad_clip`).  A quadratic row with a negative leading coefficient
admits ``w <= r1`` or ``w >= r2``; where both pieces meet the current interval the upper piece
is kept.  That can only drop speeds with ``w <= r1 <= |C| / |A|``, i.e. sd below about
``viscous * q' * 2 Δ / m``: a sliver next to standstill (and standstill itself, w = 0, is kept
whenever the lower piece is the only one left, so stops remain reachable).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Relative tolerance of the emptiness tests on v (m^2/s^2).
REL_TOL = 1e-10
#: Absolute floor of the emptiness tests.
ABS_TOL = 1e-16
#: Relative difference below which a trial window counts as merged with the base solution.
MERGE_TOL = 1e-14
#: Codes of failures returned by the kernels.
OK, EMPTY_INTERVAL, EMPTY_CONTROLLABLE, START_NOT_CONTROLLABLE, END_CAP = 0, 1, 2, 3, 4


@njit(cache=True)
def _tol(lo, hi):
    return REL_TOL * max(abs(lo), abs(hi) if hi < np.inf else 0.0) + ABS_TOL


@njit(cache=True)
def quad_clip(lo, hi, qa, qb, r):
    """Intersect [lo, hi] (in x = w^2) with {w >= 0 : qa w^2 + qb w <= r}."""
    if qa == 0.0:
        if qb > 0.0:
            if r < 0.0:
                return 1.0, -1.0
            w = r / qb
            return lo, min(hi, w * w)
        if qb < 0.0:
            if r >= 0.0:
                return lo, hi
            w = r / qb
            return max(lo, w * w), hi
        if r < 0.0:
            return 1.0, -1.0
        return lo, hi
    if qa > 0.0:
        disc = qb * qb + 4.0 * qa * r
        if disc < 0.0:
            return 1.0, -1.0
        sq = np.sqrt(disc)
        # stable roots of qa w^2 + qb w - r = 0
        if qb >= 0.0:
            t = -0.5 * (qb + sq)
        else:
            t = -0.5 * (qb - sq)
        if t == 0.0:
            w1, w2 = 0.0, 0.0
        else:
            w1, w2 = t / qa, -r / t
        if w1 > w2:
            w1, w2 = w2, w1
        if w2 < 0.0:
            return 1.0, -1.0
        w1 = max(w1, 0.0)
        return max(lo, w1 * w1), min(hi, w2 * w2)
    # qa < 0: feasible w <= r1 or w >= r2 with r1, r2 roots of |qa| w^2 - qb w + r = 0
    pa = -qa
    disc = qb * qb - 4.0 * pa * r
    if disc <= 0.0:
        return lo, hi
    sq = np.sqrt(disc)
    r1 = (qb - sq) / (2.0 * pa)
    r2 = (qb + sq) / (2.0 * pa)
    if r2 <= 0.0:
        return lo, hi
    g2 = r2 * r2
    if r1 <= 0.0:
        return max(lo, g2), hi
    g1 = r1 * r1
    if hi < g2:
        return lo, min(hi, g1)
    if lo > g1:
        return max(lo, g2), hi
    return max(lo, g2), hi


@njit(cache=True)
def forward_range(al, be, cs, ga, end, k, v, lo, hi):
    """The admissible v' after v on interval k, intersected with [lo, hi] (empty: lo > hi)."""
    sv = np.sqrt(max(v, 0.0))
    for i in range(al.shape[1]):
        b = be[k, i]
        c = cs[k, i]
        if c != 0.0 and end[i] == 1:
            lo, hi = quad_clip(lo, hi, b, c, ga[k, i] - al[k, i] * v)
            continue
        if b == 0.0:
            continue
        g = ga[k, i] - al[k, i] * v - c * sv
        if b > 0.0:
            hi = min(hi, g / b)
        else:
            lo = max(lo, g / b)
    return lo, hi


@njit(cache=True)
def reverse_range(al, be, cs, ga, end, k, vp, lo, hi):
    """The admissible v before v' on interval k, intersected with [lo, hi] (empty: lo > hi)."""
    sv = np.sqrt(max(vp, 0.0))
    for i in range(al.shape[1]):
        a = al[k, i]
        c = cs[k, i]
        if c != 0.0 and end[i] == 0:
            lo, hi = quad_clip(lo, hi, a, c, ga[k, i] - be[k, i] * vp)
            continue
        g = ga[k, i] - be[k, i] * vp - c * sv
        if a > 0.0:
            hi = min(hi, g / a)
        elif a < 0.0:
            lo = max(lo, g / a)
        elif g < -_tol(ga[k, i], be[k, i] * vp):
            return 1.0, -1.0
    return lo, hi


@njit(cache=True)
def _pure_v_bound(al, be, cs, ga, k, which):
    """Upper bound on v (which = 0) or v' (which = 1) from rows on that variable alone."""
    ub = np.inf
    for i in range(al.shape[1]):
        coef = al[k, i] if which == 0 else be[k, i]
        other = be[k, i] if which == 0 else al[k, i]
        if other == 0.0 and cs[k, i] == 0.0 and coef > 0.0:
            ub = min(ub, ga[k, i] / coef)
    return ub


@njit(cache=True)
def _nonempty(al, be, cs, ga, end, k, x, which):
    if which == 0:
        lo, hi = forward_range(al, be, cs, ga, end, k, x, 0.0, np.inf)
        # rows on v alone are not seen by forward_range: check them here
        for i in range(al.shape[1]):
            if be[k, i] == 0.0 and not (cs[k, i] != 0.0 and end[i] == 1):
                g = al[k, i] * x + cs[k, i] * np.sqrt(max(x, 0.0))
                if g > ga[k, i] + _tol(g, ga[k, i]):
                    return False
    else:
        lo, hi = reverse_range(al, be, cs, ga, end, k, x, 0.0, np.inf)
    return lo <= hi + _tol(lo, hi)


@njit(cache=True)
def _projection_1d(al, be, cs, ga, end, k, which):
    """Projection of P_k onto v (which = 0) or v' (which = 1) for an interval with sqrt terms.

    A geometric scan from the largest bound from rows on that variable alone finds admissible
    points; bisection then locates the ends of the admissible interval to machine precision.
    """
    ub = _pure_v_bound(al, be, cs, ga, k, which)
    if not ub < np.inf:
        ub = 1e12
    n_scan = 64
    best_hi = -1
    best_lo = -1
    for j in range(n_scan + 1):
        x = 0.0 if j == n_scan else ub * 0.5**j
        if _nonempty(al, be, cs, ga, end, k, x, which):
            if best_hi < 0:
                best_hi = j
            best_lo = j
    if best_hi < 0:
        return 1.0, -1.0
    x_hi = 0.0 if best_hi == n_scan else ub * 0.5**best_hi
    if best_hi > 0:
        a, b = x_hi, ub * 0.5 ** (best_hi - 1)
        for _ in range(200):
            mid = 0.5 * (a + b)
            if mid <= a or mid >= b:
                break
            if _nonempty(al, be, cs, ga, end, k, mid, which):
                a = mid
            else:
                b = mid
        x_hi = a
    if best_lo == n_scan:
        x_lo = 0.0
    else:
        a = 0.0 if best_lo == n_scan - 1 else ub * 0.5 ** (best_lo + 1)
        b = ub * 0.5**best_lo
        for _ in range(200):
            mid = 0.5 * (a + b)
            if mid <= a or mid >= b:
                break
            if _nonempty(al, be, cs, ga, end, k, mid, which):
                b = mid
            else:
                a = mid
        x_lo = b
    return x_lo, x_hi


@njit(cache=True)
def sqrt_projections(al, be, cs, ga, end, has_sqrt, plo, phi):
    """Projections onto v and v' of the intervals with sqrt terms (others: left as given).

    Returns
    -------
    plo, phi, qlo, qhi : ndarray, shape (N,)
        [plo, phi] the projection onto v, [qlo, qhi] onto v' (the latter only where has_sqrt).
    """
    n = al.shape[0]
    qlo = np.zeros(n)
    qhi = np.full(n, np.inf)
    for k in range(n):
        if has_sqrt[k]:
            plo[k], phi[k] = _projection_1d(al, be, cs, ga, end, k, 0)
            qlo[k], qhi[k] = _projection_1d(al, be, cs, ga, end, k, 1)
    return plo, phi, qlo, qhi


@njit(cache=True)
def backward_pass(al, be, cs, ga, end, has_sqrt, plo, phi, qlo, qhi, cap, vlo_end, vhi_end):
    """Controllable sets K_k = [klo_k, khi_k]: speeds from which the end can be reached.

    K_N = [vlo_end, vhi_end] (the end condition); K_k is the projection onto v of P_k with v' restricted to K_k+1 and v to
    v <= cap_k.  Linear intervals: Fourier-Motzkin with the two bounds of K_k+1 added to the
    precomputed pairs of P_k (exact).  Intervals with sqrt terms: P_k is a lattice (see
    :mod:`contourfeed.topp.solver`), so the largest v is the largest v before the largest
    admissible v' in K_k+1, and likewise for the smallest.

    Returns
    -------
    klo, khi : ndarray, shape (N + 1,)
    code : int
        OK, END_CAP (vlo_end > cap_N) or EMPTY_CONTROLLABLE.
    where : int
        Grid index of the failure (-1 if none).
    """
    n = al.shape[0]
    klo = np.zeros(n + 1)
    khi = np.zeros(n + 1)
    if vlo_end > cap[n] + _tol(vlo_end, cap[n]):
        return klo, khi, END_CAP, n
    klo[n] = vlo_end
    khi[n] = min(vhi_end, cap[n])
    m = al.shape[1]
    for k in range(n - 1, -1, -1):
        lo_n = klo[k + 1]
        hi_n = khi[k + 1]
        if has_sqrt[k]:
            top = min(hi_n, qhi[k])
            bottom = max(lo_n, qlo[k])
            if bottom > top + _tol(bottom, top):
                return klo, khi, EMPTY_CONTROLLABLE, k
            bottom = min(bottom, top)
            _, hi = reverse_range(al, be, cs, ga, end, k, top, plo[k], phi[k])
            lo, _ = reverse_range(al, be, cs, ga, end, k, bottom, plo[k], phi[k])
        else:
            lo = plo[k]
            hi = phi[k]
            for i in range(m):
                b = be[k, i]
                if b > 0.0:
                    rhs = ga[k, i] - b * lo_n
                elif b < 0.0:
                    rhs = ga[k, i] - b * hi_n
                else:
                    continue
                a = al[k, i]
                if a > 0.0:
                    hi = min(hi, rhs / a)
                elif a < 0.0:
                    lo = max(lo, rhs / a)
                elif rhs < -_tol(ga[k, i], b * hi_n if b < 0.0 else b * lo_n):
                    return klo, khi, EMPTY_CONTROLLABLE, k
        hi = min(hi, cap[k])
        lo = max(lo, 0.0)
        if lo > hi + _tol(lo, hi):
            return klo, khi, EMPTY_CONTROLLABLE, k
        klo[k] = min(lo, hi)
        khi[k] = hi
    return klo, khi, OK, -1


@njit(cache=True)
def forward_pass(al, be, cs, ga, end, klo, khi, v_start):
    """Greedy forward pass: v_k+1 = the largest admissible v' after v_k inside K_k+1.

    Returns
    -------
    v : ndarray, shape (N + 1,)
    code : int
        OK or START_NOT_CONTROLLABLE.
    """
    n = al.shape[0]
    v = np.zeros(n + 1)
    if v_start > khi[0] + _tol(v_start, khi[0]) or v_start < klo[0] - _tol(v_start, klo[0]):
        return v, START_NOT_CONTROLLABLE
    v[0] = v_start
    for k in range(n):
        lo, hi = forward_range(al, be, cs, ga, end, k, v[k], klo[k + 1], khi[k + 1])
        # lo > hi only by rounding here (v_k is in K_k): keep the value inside K_k+1
        v[k + 1] = max(min(hi, khi[k + 1]), klo[k + 1]) if lo <= hi else min(max(lo, klo[k + 1]), khi[k + 1])
    return v, OK


@njit(cache=True)
def linear_projection(al, be, ga):
    """Exact projection onto v of every interval's polygon P_k (sqrt terms ignored).

    Fourier-Motzkin elimination of v': every pair of an upper bound ``v' <= q_U - p_U v``
    (beta > 0) and a lower bound ``v' >= p_L v - q_L`` (beta < 0) gives
    ``(p_U + p_L) v <= q_U + q_L``; constraints with beta = 0 bound v directly.  The projection
    of a polygon onto one axis is exactly the intersection of these.  Independent per interval
    (compiled because the pairwise step would need N x M x M temporaries in numpy).

    Returns
    -------
    lo, hi : ndarray, shape (N,)
        The projection is [lo, hi] (empty where lo > hi).
    """
    n, m = al.shape
    lo = np.zeros(n)
    hi = np.full(n, np.inf)
    pu = np.empty(m)
    qu = np.empty(m)
    pl = np.empty(m)
    ql = np.empty(m)
    for k in range(n):
        low = 0.0
        high = np.inf
        nu = 0
        nl = 0
        for i in range(m):
            bi = be[k, i]
            g = ga[k, i]
            if not g < np.inf:
                continue
            a = al[k, i]
            if bi == 0.0:
                if a > 0.0:
                    high = min(high, g / a)
                elif a < 0.0:
                    low = max(low, g / a)
                elif g < 0.0:
                    high = -1.0
            elif bi > 0.0:
                inv = 1.0 / bi
                pu[nu] = a * inv
                qu[nu] = g * inv
                nu += 1
            else:
                inv = -1.0 / bi
                pl[nl] = a * inv
                ql[nl] = g * inv
                nl += 1
        for i in range(nu):
            p1 = pu[i]
            q1 = qu[i]
            for j in range(nl):
                kappa = p1 + pl[j]
                rho = q1 + ql[j]
                if kappa > 0.0:
                    if rho < high * kappa:
                        high = rho / kappa
                elif kappa < 0.0:
                    if rho < low * kappa:
                        low = rho / kappa
                elif rho < 0.0:
                    high = -1.0
        lo[k] = low
        hi[k] = high
    return lo, hi


@njit(cache=True)
def max_velocity(sa, sb, sc, se):
    """Largest w = sd with some u meeting every side ``a u + b w^2 + c w + e <= 0``.

    Sides of shape (P, S) (P points, S sides).  Sdd is eliminated between every pair of sides
    with opposite signs of a (Fourier-Motzkin), leaving quadratics in w; sides with a = 0 are
    quadratics already.  Each quadratic's admissible w form an interval (the upper piece where
    there are two, see :func:`quad_clip`).  Returns shape (P,), 0 where no w is admissible.
    """
    p, m = sa.shape
    out = np.zeros(p)
    for k in range(p):
        lo = 0.0
        hi = np.inf
        for i in range(m):
            ai = sa[k, i]
            if ai == 0.0:
                lo, hi = quad_clip(lo, hi, sb[k, i], sc[k, i], -se[k, i])
                continue
            if ai < 0.0:
                continue
            for j in range(m):
                aj = sa[k, j]
                if aj >= 0.0:
                    continue
                qa = sb[k, i] / ai + sb[k, j] / -aj
                qb = sc[k, i] / ai + sc[k, j] / -aj
                qc = se[k, i] / ai + se[k, j] / -aj
                lo, hi = quad_clip(lo, hi, qa, qb, -qc)
        # quad_clip works in x = w^2
        out[k] = np.sqrt(hi) if lo <= hi else 0.0
    return out


@njit(cache=True)
def build_half_planes(a, b, c, d, lower, upper, delta, keep_e, keep_r, fold_e, fold_r, beta_zero):
    """Rows (N, 2, R) as constraints on (v, v'), fused (see :mod:`contourfeed.topp.halfplanes`).

    ``keep_e, keep_r`` list the (end, row) pairs kept as constraints (two sides each, upper
    first); ``fold_e, fold_r`` those with a = c = 0 on every interval, folded into the bounds
    vlo <= v <= vhi, wlo <= v' <= whi (the last four columns).

    Returns
    -------
    al, be, cs, ga : ndarray, shape (N, 2 len(keep) + 4)
    """
    n = a.shape[0]
    nk = keep_e.size
    m = 2 * nk + 4
    al = np.zeros((n, m))
    be = np.zeros((n, m))
    cs = np.zeros((n, m))
    ga = np.full((n, m), np.inf)
    for k in range(n):
        h = 0.5 / delta[k]
        for j in range(nk):
            e = keep_e[j]
            r = keep_r[j]
            ak = a[k, e, r]
            if e == 0:
                alpha = b[k, e, r] - ak * h
                beta = ak * h
            else:
                alpha = -ak * h
                beta = b[k, e, r] + ak * h
            cc = c[k, e, r]
            scale = max(abs(alpha), abs(beta), abs(cc))
            if scale == 0.0:
                scale = 1.0
            alpha /= scale
            beta /= scale
            cc /= scale
            if abs(beta) < beta_zero:
                beta = 0.0
            up = upper[k, e, r]
            lo = lower[k, e, r]
            if up < np.inf:
                al[k, 2 * j] = alpha
                be[k, 2 * j] = beta
                cs[k, 2 * j] = cc
                ga[k, 2 * j] = (up - d[k, e, r]) / scale
            if lo > -np.inf:
                al[k, 2 * j + 1] = -alpha
                be[k, 2 * j + 1] = -beta
                cs[k, 2 * j + 1] = -cc
                ga[k, 2 * j + 1] = (d[k, e, r] - lo) / scale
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
        base = 2 * nk
        al[k, base] = -1.0
        ga[k, base] = -vlo
        al[k, base + 1] = 1.0
        ga[k, base + 1] = vhi
        be[k, base + 2] = -1.0
        ga[k, base + 2] = -wlo
        be[k, base + 3] = 1.0
        ga[k, base + 3] = whi
    return al, be, cs, ga


@njit(cache=True)
def tightest_rows(a, b, c, d, lower, upper, u, v):
    """Per grid point the row with the least relative slack and that slack, shapes (N + 1,).

    Slack is scaled like :meth:`ConstraintRows.violation`; both ends touching a point count.
    """
    n, _, r = a.shape
    best = np.full(n + 1, np.inf)
    idx = np.full(n + 1, -1)
    for k in range(n):
        for e in range(2):
            x = v[k + e]
            sx = np.sqrt(max(x, 0.0))
            for j in range(r):
                t1 = a[k, e, j] * u[k]
                t2 = b[k, e, j] * x
                t3 = c[k, e, j] * sx
                val = t1 + t2 + t3 + d[k, e, j]
                scale = abs(t1) + abs(t2) + abs(t3) + abs(d[k, e, j])
                up = upper[k, e, j]
                lo = lower[k, e, j]
                slack = np.inf
                if up < np.inf:
                    slack = (up - val) / max(scale + abs(up) + (abs(lo) if lo > -np.inf else 0.0), 1e-300)
                if lo > -np.inf:
                    slack = min(slack, (val - lo) / max(scale + abs(lo) + (abs(up) if up < np.inf else 0.0), 1e-300))
                if slack < best[k + e]:
                    best[k + e] = slack
                    idx[k + e] = j
    return idx, best


@njit(cache=True)
def _backward_step(al, be, cs, ga, end, has_sqrt, plo, phi, qlo, qhi, k, lo_n, hi_n, capk):
    """One stage of :func:`backward_pass`: K_k from K_k+1 = [lo_n, hi_n]; (lo, hi, ok)."""
    if has_sqrt[k]:
        top = min(hi_n, qhi[k])
        bottom = max(lo_n, qlo[k])
        if bottom > top + _tol(bottom, top):
            return 0.0, 0.0, False
        bottom = min(bottom, top)
        _, hi = reverse_range(al, be, cs, ga, end, k, top, plo[k], phi[k])
        lo, _ = reverse_range(al, be, cs, ga, end, k, bottom, plo[k], phi[k])
    else:
        lo = plo[k]
        hi = phi[k]
        for i in range(al.shape[1]):
            b = be[k, i]
            if b > 0.0:
                rhs = ga[k, i] - b * lo_n
            elif b < 0.0:
                rhs = ga[k, i] - b * hi_n
            else:
                continue
            a = al[k, i]
            if a > 0.0:
                hi = min(hi, rhs / a)
            elif a < 0.0:
                lo = max(lo, rhs / a)
            elif rhs < -_tol(ga[k, i], b * hi_n if b < 0.0 else b * lo_n):
                return 0.0, 0.0, False
    hi = min(hi, capk)
    lo = max(lo, 0.0)
    if lo > hi + _tol(lo, hi):
        return 0.0, 0.0, False
    return min(lo, hi), hi, True


@njit(cache=True)
def window_trial(al, be, cs, ga, end, has_sqrt, plo, phi, qlo, qhi, cap, klo, khi, v, delta,
                 v_start, k_low, cap_low, cap_high, wlo, whi, wv):
    """Change in duration when the caps at grid points k_low, k_low + 1 become cap_low, cap_high.

    The base (klo, khi, v) solves the problem with the caps ``cap`` (only read elsewhere).  K_j changes only for
    j <= k_low + 1 and only until it agrees with the base again going backward; v changes only
    from there until it agrees with the base again going forward.  Only that window is
    recomputed (scratch arrays wlo, whi, wv of length N + 1; entries outside it are not read).

    Returns
    -------
    change : float
        New duration minus base duration (s); +inf if the new caps make it infeasible.
    """
    n = al.shape[0]
    k_high = k_low + 1
    # K_k_high: only its cap changes (K_k_high+1 is the base one)
    if k_high == n:
        if cap_high < klo[n] - _tol(cap_high, klo[n]):
            return np.inf
        wlo[n] = klo[n]
        whi[n] = klo[n]  # K_N = {v_end}
    else:
        lo, hi, ok = _backward_step(al, be, cs, ga, end, has_sqrt, plo, phi, qlo, qhi, k_high,
                                    klo[k_high + 1], khi[k_high + 1], cap_high)
        if not ok:
            return np.inf
        wlo[k_high] = lo
        whi[k_high] = hi
    j_stop = -1
    j = k_low
    while j >= 0:
        capj = cap_low if j == k_low else cap[j]
        lo, hi, ok = _backward_step(al, be, cs, ga, end, has_sqrt, plo, phi, qlo, qhi, j,
                                    wlo[j + 1], whi[j + 1], capj)
        if not ok:
            return np.inf
        wlo[j] = lo
        whi[j] = hi
        if j < k_low and abs(lo - klo[j]) <= MERGE_TOL * hi and abs(hi - khi[j]) <= MERGE_TOL * hi:
            j_stop = j
            break
        j -= 1
    if j_stop < 0:
        if v_start > whi[0] + _tol(v_start, whi[0]) or v_start < wlo[0] - _tol(v_start, wlo[0]):
            return np.inf
        j_stop = 0
    change = 0.0
    wv[j_stop] = v[j_stop]
    for k in range(j_stop, n):
        if k + 1 <= k_high:
            lo_n, hi_n = wlo[k + 1], whi[k + 1]
        else:
            lo_n, hi_n = klo[k + 1], khi[k + 1]
        lo, hi = forward_range(al, be, cs, ga, end, k, wv[k], lo_n, hi_n)
        if lo <= hi:
            x = max(min(hi, hi_n), lo_n)
        else:
            x = min(max(lo, lo_n), hi_n)
        wv[k + 1] = x
        s_new = np.sqrt(max(wv[k], 0.0)) + np.sqrt(max(x, 0.0))
        s_old = np.sqrt(max(v[k], 0.0)) + np.sqrt(max(v[k + 1], 0.0))
        if s_new <= 0.0:
            return np.inf
        change += 2.0 * delta[k] / s_new - (2.0 * delta[k] / s_old if s_old > 0.0 else np.inf)
        if k + 1 > k_high and abs(x - v[k + 1]) <= MERGE_TOL * x:
            break
    return change
