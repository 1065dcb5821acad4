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
#: Machine epsilon of float64.
EPS = float(np.finfo(np.float64).eps)
#: Codes of failures returned by the kernels.
OK, EMPTY_INTERVAL, EMPTY_CONTROLLABLE, START_NOT_CONTROLLABLE, END_CAP = 0, 1, 2, 3, 4


@njit(cache=True)
def _tol(lo, hi):
    return REL_TOL * max(abs(lo), abs(hi) if hi < np.inf else 0.0) + ABS_TOL


@njit(cache=True)
def _ulps(lo, hi):
    return 16.0 * EPS * max(abs(lo), abs(hi) if hi < np.inf else 0.0) + ABS_TOL


@njit(cache=True)
def quad_clip(lo, hi, qa, qb, r):
    """Intersect [lo, hi] (in x = w^2) with {w >= 0 : qa w^2 + qb w <= r}."""
    if qb == 0.0:  # linear in x (no viscous term)
        if qa > 0.0:
            return lo, min(hi, r / qa)
        if qa < 0.0:
            return max(lo, r / qa), hi
        if r < 0.0:
            return 1.0, -1.0
        return lo, hi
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
    # the upper piece is kept wherever it meets [lo, hi], within the emptiness tolerance: a
    # bound hi that equals g2 up to rounding (a speed on the braking curve computed by the
    # reverse map) must not fall back to the lower piece, which the other rows may exclude
    if hi < g2 - _tol(g2, hi):
        return lo, min(hi, g1)
    return max(lo, g2), hi


# --------------------------------------------------------------------------------------------
# One interval ("stage"): its constraints alpha v + beta v' + csq sqrt(x) <= gamma in small
# arrays, built on the fly from the rows (no N x M arrays: the passes stay in cache).
# ``rows`` = (a, b, c, d, lower, upper, bounds): the rows (N, 2, R) and the bounds (N, 4)
# vlo <= v <= vhi, wlo <= v' <= whi from the rows folded into them (rows with a = c = 0
# everywhere: the last four columns); ``layout`` = (keep_e, keep_r, end): the (end, row) pairs
# kept as constraints (two sides each, upper first) and the end (0: sqrt(v), 1: sqrt(v')) of
# every column.
# --------------------------------------------------------------------------------------------


@njit(cache=True)
def fill_stage(rows, layout, delta, k, al, be, cs, ga):
    """Write the constraints of interval k into al, be, cs, ga (length 2 K + 4); has sqrt?"""
    a, b, c, d, lower, upper, bounds = rows
    keep_e, keep_r = layout[0], layout[1]
    h = 0.5 / delta[k]
    nk = keep_e.size
    has_sqrt = False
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
        # beta is kept however small against alpha or cc: where v ~ 0 it alone bounds v'
        if cc != 0.0:
            has_sqrt = True
        up = upper[k, e, r]
        lo = lower[k, e, r]
        i = 2 * j
        if up < np.inf:
            al[i] = alpha
            be[i] = beta
            cs[i] = cc
            ga[i] = up - d[k, e, r]
        else:
            al[i] = 0.0
            be[i] = 0.0
            cs[i] = 0.0
            ga[i] = np.inf
        if lo > -np.inf:
            al[i + 1] = -alpha
            be[i + 1] = -beta
            cs[i + 1] = -cc
            ga[i + 1] = d[k, e, r] - lo
        else:
            al[i + 1] = 0.0
            be[i + 1] = 0.0
            cs[i + 1] = 0.0
            ga[i + 1] = np.inf
    i = 2 * nk
    al[i], be[i], cs[i], ga[i] = -1.0, 0.0, 0.0, -bounds[k, 0]
    al[i + 1], be[i + 1], cs[i + 1], ga[i + 1] = 1.0, 0.0, 0.0, bounds[k, 1]
    al[i + 2], be[i + 2], cs[i + 2], ga[i + 2] = 0.0, -1.0, 0.0, -bounds[k, 2]
    al[i + 3], be[i + 3], cs[i + 3], ga[i + 3] = 0.0, 1.0, 0.0, bounds[k, 3]
    return has_sqrt


@njit(cache=True)
def forward_range(al, be, cs, ga, end, v, lo, hi):
    """The admissible v' after v on one interval, intersected with [lo, hi] (empty: lo > hi).

    A bound ``(gamma - alpha v - C sqrt(v)) / beta`` is known only to the rounding of its
    numerator divided by |beta|, which is far more than the bound's own ulps where beta is
    tiny next to alpha (a row with a ~ 0 against b): an empty range whose gap is within that
    uncertainty of one end is closed at the other (:func:`_settle`).
    """
    sv = np.sqrt(max(v, 0.0))
    lo_unc = 0.0
    hi_unc = 0.0
    for i in range(al.size):
        b = be[i]
        c = cs[i]
        if c != 0.0 and end[i] == 1:
            lo_q, hi_q = quad_clip(lo, hi, b, c, ga[i] - al[i] * v)
            if lo_q != lo:
                lo_unc = 0.0
            if hi_q != hi:
                hi_unc = 0.0
            lo, hi = lo_q, hi_q
            continue
        if b == 0.0:
            continue
        g = ga[i] - al[i] * v - c * sv
        if b > 0.0:
            if g < hi * b:
                hi = g / b
                hi_unc = _rounding(ga[i], al[i] * v, c * sv, b)
        elif g < lo * b:
            lo = g / b
            lo_unc = _rounding(ga[i], al[i] * v, c * sv, b)
    return _settle(lo, hi, lo_unc, hi_unc)


@njit(cache=True)
def _rounding(g, av, csv, b):
    """Rounding uncertainty of the bound (g - av - csv) / b."""
    return 8.0 * EPS * (abs(g) + abs(av) + abs(csv)) / abs(b)


@njit(cache=True)
def _settle(lo, hi, lo_unc, hi_unc):
    """Close an empty range [lo, hi] whose gap one end's rounding uncertainty covers."""
    if lo > hi:
        gap = lo - hi
        if gap <= lo_unc and lo_unc >= hi_unc:
            return hi, hi
        if gap <= hi_unc:
            return lo, lo
        if gap <= lo_unc:
            return hi, hi
    return lo, hi


@njit(cache=True)
def _linear_ranges(al, be, ga, v1, v2, lo, hi):
    """:func:`forward_range` at v1 and at v2 in one sweep, for an interval without sqrt terms
    (bitwise the same values): (lo1, hi1, lo2, hi2)."""
    lo1 = lo
    hi1 = hi
    lo2 = lo
    hi2 = hi
    u_lo1 = u_hi1 = u_lo2 = u_hi2 = 0.0
    for i in range(al.size):
        b = be[i]
        if b == 0.0:
            continue
        a = al[i]
        g1 = ga[i] - a * v1
        g2 = ga[i] - a * v2
        if b > 0.0:
            if g1 < hi1 * b:
                hi1 = g1 / b
                u_hi1 = _rounding(ga[i], a * v1, 0.0, b)
            if g2 < hi2 * b:
                hi2 = g2 / b
                u_hi2 = _rounding(ga[i], a * v2, 0.0, b)
        else:
            if g1 < lo1 * b:
                lo1 = g1 / b
                u_lo1 = _rounding(ga[i], a * v1, 0.0, b)
            if g2 < lo2 * b:
                lo2 = g2 / b
                u_lo2 = _rounding(ga[i], a * v2, 0.0, b)
    lo1, hi1 = _settle(lo1, hi1, u_lo1, u_hi1)
    lo2, hi2 = _settle(lo2, hi2, u_lo2, u_hi2)
    return lo1, hi1, lo2, hi2


@njit(cache=True)
def reverse_range(al, be, cs, ga, end, vp, lo, hi):
    """The admissible v before v' on one interval, intersected with [lo, hi] (empty: lo > hi)."""
    sv = np.sqrt(max(vp, 0.0))
    for i in range(al.size):
        a = al[i]
        c = cs[i]
        if c != 0.0 and end[i] == 0:
            lo, hi = quad_clip(lo, hi, a, c, ga[i] - be[i] * vp)
            continue
        g = ga[i] - be[i] * vp - c * sv
        if a > 0.0:
            hi = min(hi, g / a)
        elif a < 0.0:
            lo = max(lo, g / a)
        elif g < -_tol(ga[i], be[i] * vp):
            return 1.0, -1.0
    return lo, hi


@njit(cache=True)
def linear_projection(al, be, ga, pu, qu, pl, ql):
    """Exact projection onto v of one interval's polygon (sqrt terms ignored): (lo, hi).

    Fourier-Motzkin elimination of v': every pair of an upper bound ``v' <= q_U - p_U v``
    (beta > 0) and a lower bound ``v' >= p_L v - q_L`` (beta < 0) gives
    ``(p_U + p_L) v <= q_U + q_L``; constraints with beta = 0 bound v directly.  The projection
    of a polygon onto one axis is exactly the intersection of these.  pu, qu, pl, ql: scratch.
    """
    low = 0.0
    high = np.inf
    nu = 0
    nl = 0
    for i in range(al.size):
        bi = be[i]
        g = ga[i]
        if not g < np.inf:
            continue
        a = al[i]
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
    return low, high


@njit(cache=True)
def _pure_bound(al, be, cs, ga, which):
    """Upper bound on v (which = 0) or v' (which = 1) from constraints on that variable alone."""
    ub = np.inf
    for i in range(al.size):
        coef = al[i] if which == 0 else be[i]
        other = be[i] if which == 0 else al[i]
        if other == 0.0 and cs[i] == 0.0 and coef > 0.0:
            ub = min(ub, ga[i] / coef)
    return ub


@njit(cache=True)
def _nonempty(al, be, cs, ga, end, x, which):
    if which == 0:
        lo, hi = forward_range(al, be, cs, ga, end, x, 0.0, np.inf)
        # constraints on v alone are not seen by forward_range: check them here
        sx = np.sqrt(max(x, 0.0))
        for i in range(al.size):
            if be[i] == 0.0 and not (cs[i] != 0.0 and end[i] == 1):
                g = al[i] * x + cs[i] * sx
                if g > ga[i] + _tol(g, ga[i]):
                    return False
    else:
        lo, hi = reverse_range(al, be, cs, ga, end, x, 0.0, np.inf)
    return lo <= hi + _ulps(lo, hi)


@njit(cache=True)
def sqrt_projection(al, be, cs, ga, end, which):
    """Projection onto v (which = 0) or v' (which = 1) of an interval with sqrt terms.

    A geometric scan down from the bound of the constraints on that variable alone finds
    admissible points; bisection on the exact one-step maps then locates the ends of the
    admissible interval to machine precision.
    """
    ub = _pure_bound(al, be, cs, ga, which)
    if not ub < np.inf:
        ub = 1e12
    n_scan = 64
    best_hi = -1
    best_lo = -1
    for j in range(n_scan + 1):
        x = 0.0 if j == n_scan else ub * 0.5**j
        if _nonempty(al, be, cs, ga, end, x, which):
            if best_hi < 0:
                best_hi = j
            best_lo = j
    if best_hi < 0:
        return 1.0, -1.0
    x_hi = 0.0 if best_hi == n_scan else ub * 0.5**best_hi
    if best_hi > 0:
        lo, hi = x_hi, ub * 0.5 ** (best_hi - 1)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            if _nonempty(al, be, cs, ga, end, mid, which):
                lo = mid
            else:
                hi = mid
        x_hi = lo
    if best_lo == n_scan:
        x_lo = 0.0
    else:
        lo = 0.0 if best_lo == n_scan - 1 else ub * 0.5 ** (best_lo + 1)
        hi = ub * 0.5**best_lo
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            if _nonempty(al, be, cs, ga, end, mid, which):
                hi = mid
            else:
                lo = mid
        x_lo = hi
    return x_lo, x_hi


@njit(cache=True)
def stage_projections(al, be, cs, ga, end, has_sqrt, pu, qu, pl, ql):
    """(plo, phi, qlo, qhi): projections of one interval onto v and (sqrt case) onto v'."""
    if has_sqrt:
        plo, phi = sqrt_projection(al, be, cs, ga, end, 0)
        qlo, qhi = sqrt_projection(al, be, cs, ga, end, 1)
        return plo, phi, qlo, qhi
    plo, phi = linear_projection(al, be, ga, pu, qu, pl, ql)
    return plo, phi, 0.0, np.inf


@njit(cache=True)
def stage_backward_at(al, be, cs, ga, end, has_sqrt, qlo, qhi, plo, phi, lo_n, hi_n, capk,
                      pu, qu, pl, ql):
    """K_k = [lo, hi] from K_k+1 = [lo_n, hi_n] on one interval; (lo, hi, ok, at, x_lo, x_hi).

    Linear interval (exact): the pairs of every constraint with the bounds of K_k+1 and the
    constraints on v alone give bounds lo <= v <= hi that every admissible v meets; where the
    one-step map admits a v' in K_k+1 at hi (at lo) that bound is attained, otherwise the
    remaining pairs of the Fourier-Motzkin elimination (:func:`linear_projection`) are added.
    Interval with sqrt terms: P_k is a lattice (see :mod:`contourfeed.topp.solver`), so the
    largest v is the largest v before the largest admissible v' in K_k+1 (and likewise for the
    smallest), with the precomputed projections [plo, phi] onto v and [qlo, qhi] onto v'.
    [x_lo, x_hi] is the one-step map at v = at (the bound hi before the cap) inside K_k+1,
    which the forward pass reuses where it arrives at that v (at = NaN: not computed).
    """
    at = np.nan
    h_lo = 1.0
    h_hi = -1.0
    if has_sqrt:
        top = min(hi_n, qhi)
        bottom = max(lo_n, qlo)
        if bottom > top + _tol(bottom, top):
            return 0.0, 0.0, False, at, h_lo, h_hi
        bottom = min(bottom, top)
        _, hi = reverse_range(al, be, cs, ga, end, top, plo, phi)
        lo, _ = reverse_range(al, be, cs, ga, end, bottom, plo, phi)
    else:
        lo = 0.0
        hi = capk
        for i in range(al.size):
            b = be[i]
            g = ga[i]
            if not g < np.inf:
                continue
            if b > 0.0:
                rhs = g - b * lo_n
            elif b < 0.0:
                rhs = g - b * hi_n
            else:
                rhs = g
            a = al[i]
            if a > 0.0:
                if rhs < hi * a:
                    hi = rhs / a
            elif a < 0.0:
                if rhs < lo * a:
                    lo = rhs / a
            elif rhs < -_tol(g, b * hi_n if b < 0.0 else b * lo_n):
                return 0.0, 0.0, False, at, h_lo, h_hi
        if lo > hi + _tol(lo, hi):
            return 0.0, 0.0, False, at, h_lo, h_hi
        if hi < np.inf:
            x_lo, x_hi, y_lo, y_hi = _linear_ranges(al, be, ga, hi, lo, lo_n, hi_n)
            at, h_lo, h_hi = hi, x_lo, x_hi
            # to rounding only: a gap of REL_TOL |v'| can exceed a row's whole range where it
            # pins v' to v within a tiny band (a u with large a / Δ and a tight bound)
            attained = not (x_lo > x_hi + _ulps(x_lo, x_hi) or y_lo > y_hi + _ulps(y_lo, y_hi))
        else:
            # the one-step map at v = inf is 0 * inf = NaN for rows without v: the pairs
            # above say nothing about the bounds on v' alone, project exactly
            attained = False
        if not attained:
            p_lo, p_hi = linear_projection(al, be, ga, pu, qu, pl, ql)
            lo = max(lo, p_lo)
            hi = min(hi, p_hi)
    hi = min(hi, capk)
    lo = max(lo, 0.0)
    if lo > hi + _tol(lo, hi):
        return 0.0, 0.0, False, at, h_lo, h_hi
    return min(lo, hi), hi, True, at, h_lo, h_hi


@njit(cache=True)
def stage_backward(al, be, cs, ga, end, has_sqrt, qlo, qhi, plo, phi, lo_n, hi_n, capk,
                   pu, qu, pl, ql):
    """K_k = [lo, hi] from K_k+1 = [lo_n, hi_n] on one interval; (lo, hi, ok)
    (:func:`stage_backward_at`)."""
    lo, hi, ok, _, _, _ = stage_backward_at(al, be, cs, ga, end, has_sqrt, qlo, qhi, plo, phi,
                                            lo_n, hi_n, capk, pu, qu, pl, ql)
    return lo, hi, ok


@njit(cache=True)
def _scratch(layout):  # noqa: D401 - eight work arrays of one stage
    m = 2 * layout[0].size + 4
    return (np.empty(m), np.empty(m), np.empty(m), np.empty(m),
            np.empty(m), np.empty(m), np.empty(m), np.empty(m))


@njit(cache=True)
def _relax(al, be, cs, ga):
    """Relax the non-lattice constraints (alpha, beta > 0) of a stage to lattice ones.

    For v, v' >= 0, ``alpha v + beta v' <= gamma`` implies the box ``v <= gamma / alpha``,
    ``v' <= gamma / beta``: the constraint is replaced by the box (folded into the bounds in
    the last columns, see :func:`fill_stage`).
    """
    m = al.size
    for i in range(m - 4):
        if al[i] > 0.0 and be[i] > 0.0 and cs[i] == 0.0 and ga[i] < np.inf:
            ga[m - 3] = min(ga[m - 3], ga[i] / al[i])
            ga[m - 1] = min(ga[m - 1], ga[i] / be[i])
            al[i] = 0.0
            be[i] = 0.0
            ga[i] = np.inf


@njit(cache=True)
def _is_defect(al, be, ga):
    for i in range(al.size):
        if al[i] > 0.0 and be[i] > 0.0 and ga[i] < np.inf:
            return True
    return False


@njit(cache=True)
def backward_pass(rows, layout, delta, cap, v_end, relax=False):
    """Controllable sets K_k = [klo_k, khi_k]: speeds from which the end can be reached.

    Fills the folded bounds of the rows (``rows[6]``, :func:`fold_bounds`) on the way: the
    rows are read once, interval by interval, while they are in cache.

    K_N = {v_end}; K_k is the projection onto v of P_k with v' restricted to K_k+1 and v to
    v <= cap_k (:func:`stage_backward`).  With ``relax`` the non-lattice constraints are
    dropped (a relaxation whose greedy profile bounds the optimum from above in speed).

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
