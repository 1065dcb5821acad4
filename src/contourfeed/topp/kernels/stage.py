"""One interval ("stage") of the solver: its constraints and exact one-step maps.

The constraints alpha v + beta v' + csq sqrt(x) <= gamma of interval k are built on the fly
from the rows (:func:`fill_stage`); :func:`forward_range` and :func:`reverse_range` are the exact
sets of v' after v and of v before v', and the projections bound a stage's feasible set."""

from __future__ import annotations

import numpy as np
from numba import njit

from contourfeed.topp.kernels.common import EPS, _tol, _ulps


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
    # best_hi and best_lo: the first and the last admissible scan point (j = n_scan is x = 0).
    # The points are pure evaluations, so each end is searched from its own side: the first
    # admissible point from the top, the last one from x = 0 up (mostly x = 0 itself), which
    # gives the same pair as a full scan after a few evaluations instead of n_scan + 1.
    best_hi = -1
    for j in range(n_scan + 1):
        x = 0.0 if j == n_scan else ub * 0.5**j
        if _nonempty(al, be, cs, ga, end, x, which):
            best_hi = j
            break
    if best_hi < 0:
        return 1.0, -1.0
    best_lo = best_hi
    for j in range(n_scan, best_hi, -1):
        x = 0.0 if j == n_scan else ub * 0.5**j
        if _nonempty(al, be, cs, ga, end, x, which):
            best_lo = j
            break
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
