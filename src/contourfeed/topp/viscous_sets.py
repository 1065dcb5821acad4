"""Exact controllable sets for intervals with viscous (sqrt) terms, as unions of intervals.

With viscous friction a row ``alpha v + beta v' + C sqrt(x) <= gamma`` is a conic in
p = sqrt(v), q = sqrt(v'):

    alpha p^2 + beta q^2 + C p <= gamma   (end 0)   or   alpha p^2 + beta q^2 + C q <= gamma   (end 1),

and a concave one (beta < 0 < C at end 1, alpha < 0 < C at end 0) admits two ranges of the
other variable.  The speeds at a grid point from which an admissible step exists -- and with
them the controllable sets -- can then be a union of disjoint ranges, while the main passes
(:mod:`contourfeed.topp.kernels`) represent one range per grid point.  This module computes
them exactly, for the problems where that matters (:func:`contourfeed.topp.solver.solve` calls
it when the main passes' profile breaks a row on an interval with sqrt terms, or when they
report an infeasible problem that has such intervals).

Method (a cylindrical decomposition in p):  the fibre ``F(p) = {q : (p, q) in P_k, q^2 in
K_k+1}`` is an intersection of sets of q bounded by roots of quadratics whose coefficients are
continuous in p.  Whether it is empty can only change at a *critical* p: where one boundary
has a double root or crosses q = 0, where two boundaries (or a boundary and an end of a range
of K_k+1) meet, or where a constraint on p alone is tight.  Each is a root of a polynomial of
degree <= 4 in p (closed form, or the quartic of two rows with sqrt terms at different ends),
so the critical values are all found; the fibre is tested at each and between each two, and
every change from empty to non-empty is then located by bisection on the exact fibre, to
rounding.  Spurious roots only add tests.  Cost: O(M^2) roots per interval with M
constraints: meant for the intervals that need it, not the bulk of the grid.

The forward pass then takes the largest admissible v' inside K_k+1 (the greedy step of the
main solver), which stays inside the exact sets.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.topp.kernels.certificate import uncertified

FloatArray = NDArray[np.float64]
Ranges = list[tuple[float, float]]

#: Relative slack of a constraint in the fibre tests: a few ulps of its terms (the rounding of
#: v itself; where alpha ~ a / 2Δ is large, more would break the row measurably).
FIBRE_TOL = 2.0 * float(np.finfo(np.float64).eps)
#: Bisection steps locating an end of a range (in p = sqrt(v)).
BISECTIONS = 80


def _below_quadratic(qa: float, qb: float, qc: float) -> Ranges:
    """{w >= 0 : qa w^2 + qb w + qc <= 0} as sorted disjoint ranges of w."""
    if qa == 0.0:
        if qb == 0.0:
            return [(0.0, np.inf)] if qc <= 0.0 else []
        root = -qc / qb
        if qb > 0.0:
            return [(0.0, root)] if root >= 0.0 else []
        return [(max(root, 0.0), np.inf)]
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return [] if qa > 0.0 else [(0.0, np.inf)]
    sq = np.sqrt(disc)
    t = -0.5 * (qb + sq) if qb >= 0.0 else -0.5 * (qb - sq)  # stable roots
    roots = sorted((t / qa, qc / t) if t != 0.0 else (0.0, 0.0))
    r1, r2 = roots
    if qa > 0.0:
        return [(max(r1, 0.0), r2)] if r2 >= 0.0 else []
    out = [(0.0, r1)] if r1 >= 0.0 else []
    out.append((max(r2, 0.0), np.inf))
    return out


def _intersect(a: Ranges, b: Ranges) -> Ranges:
    out = []
    for lo1, hi1 in a:
        for lo2, hi2 in b:
            lo, hi = max(lo1, lo2), min(hi1, hi2)
            if lo <= hi:
                out.append((lo, hi))
    out.sort()
    return out


def fibre(al: FloatArray, be: FloatArray, cs: FloatArray, ga: FloatArray, end: NDArray,
          p: float, tol: float = FIBRE_TOL) -> Ranges:
    """Admissible q = sqrt(v') after p = sqrt(v) on one interval, as ranges of q.

    Parameters
    ----------
    al, be, cs, ga : ndarray, shape (M,)
        The interval's constraints ``alpha v + beta v' + C sqrt(x) <= gamma``.
    end : ndarray of int, shape (M,)
        0: x = v, 1: x = v'.
    p : float
        sqrt(v) (m/s).
    tol : float
        Each constraint is relaxed by ``tol`` times the magnitude of its terms at p.
    """
    out: Ranges = [(0.0, np.inf)]
    pp = p * p
    for i in range(al.size):
        g = ga[i]
        if not g < np.inf:
            continue
        a, b, c = al[i], be[i], cs[i]
        if end[i] == 1:
            const = a * pp - g
            slack = tol * (abs(a * pp) + abs(g))
            piece = _below_quadratic(b, c, const - slack)
        else:
            const = a * pp + c * p - g
            slack = tol * (abs(a * pp) + abs(c * p) + abs(g))
            piece = _below_quadratic(b, 0.0, const - slack)
        out = _intersect(out, piece)
        if not out:
            return out
    return out


def _roots(coef: list[float]) -> list[float]:
    """Real parts of the roots of a polynomial (highest power first), leading zeros dropped.

    Complex roots contribute their real part too: near a double root rounding turns real
    roots complex, and a spurious critical value only costs a test.
    """
    c = np.asarray(coef, float)
    nz = np.flatnonzero(c != 0.0)
    if nz.size == 0:
        return []
    c = c[nz[0]:]
    if c.size == 1:
        return []
    if not np.all(np.isfinite(c)):
        return []
    return [float(r.real) for r in np.roots(c)]


def critical_p(al: FloatArray, be: FloatArray, cs: FloatArray, ga: FloatArray,
               end: NDArray) -> FloatArray:
    """The critical values of p = sqrt(v) of one interval (see the module docstring), sorted."""
    keep = np.flatnonzero(ga < np.inf)
    pts: list[float] = [0.0]
    # each constraint: alpha P + beta Q + C s = gamma, s = p (end 0) or q (end 1)
    for i in keep:
        a, b, c, g = al[i], be[i], cs[i], ga[i]
        if end[i] == 1 or c == 0.0:
            pts += _roots([a, 0.0, -g])  # crosses q = 0 (or a bound on p alone)
            if b != 0.0 and c != 0.0:
                pts += _roots([a, 0.0, -(g + c * c / (4.0 * b))])  # double root in q
        else:
            pts += _roots([a, c, -g])  # crosses q = 0 (or a bound on p alone)
    for ii, i in enumerate(keep):
        for j in keep[ii + 1:]:
            pts += _pair_roots(al[i], be[i], cs[i], ga[i], int(end[i]),
                               al[j], be[j], cs[j], ga[j], int(end[j]))
    arr = np.asarray(pts, float)
    arr = arr[np.isfinite(arr) & (arr >= 0.0)]
    return np.unique(arr)


def _pair_roots(a1, b1, c1, g1, e1, a2, b2, c2, g2, e2) -> list[float]:
    """p where the boundaries of two constraints meet (a superset)."""
    q_side1 = e1 == 1 or c1 == 0.0
    q_side2 = e2 == 1 or c2 == 0.0
    p_side1 = e1 == 0 or c1 == 0.0
    p_side2 = e2 == 0 or c2 == 0.0
    out: list[float] = []
    if p_side1 and p_side2:
        # eliminate Q: (b2 a1 - b1 a2) P + (b2 c1 - b1 c2) p - (b2 g1 - b1 g2) = 0
        out += _roots([b2 * a1 - b1 * a2, b2 * c1 - b1 * c2, -(b2 * g1 - b1 * g2)])
        if b1 == 0.0 and b2 == 0.0:
            return out
    if q_side1 and q_side2:
        # eliminate P: (a2 b1 - a1 b2) Q + (a2 c1 - a1 c2) q - (a2 g1 - a1 g2) = 0, then P
        for q in _roots([a2 * b1 - a1 * b2, a2 * c1 - a1 * c2, -(a2 * g1 - a1 * g2)]):
            if q < 0.0:
                continue
            a, b, c, g = (a1, b1, c1, g1) if abs(a1) >= abs(a2) else (a2, b2, c2, g2)
            if a != 0.0:
                big_p = (g - b * q * q - c * q) / a
                if big_p >= 0.0:
                    out.append(float(np.sqrt(big_p)))
        return out
    # mixed: one constraint with sqrt(v) (p), the other with sqrt(v') (q)
    if not p_side1:
        a1, b1, c1, g1, a2, b2, c2, g2 = a2, b2, c2, g2, a1, b1, c1, g1
    if b1 == 0.0:
        return out  # a bound on p alone: its roots are listed singly
    # Q(p) = (g1 - a1 P - c1 p) / b1; c2 q = g2 - a2 P - b2 Q(p) = R(p); c2^2 Q = R^2
    q2, q1, q0 = -a1 / b1, -c1 / b1, g1 / b1
    r2, r1, r0 = -a2 - b2 * q2, -b2 * q1, g2 - b2 * q0
    cc = c2 * c2
    out += _roots([r2 * r2, 2 * r2 * r1, r1 * r1 + 2 * r2 * r0 - cc * q2,
                   2 * r1 * r0 - cc * q1, r0 * r0 - cc * q0])
    return out


def _with_ranges(al, be, cs, ga, end, ranges: Ranges):
    """The constraints plus q^2 >= lo, q^2 <= hi of every range of K_k+1 (for the critical
    values); the fibre itself is intersected with the union."""
    extra = []
    for lo, hi in ranges:
        if lo > 0.0:
            extra.append((0.0, -1.0, 0.0, -lo))
        if hi < np.inf:
            extra.append((0.0, 1.0, 0.0, hi))
    if not extra:
        return al, be, cs, ga, end
    ex = np.asarray(extra, float)
    return (np.concatenate([al, ex[:, 0]]), np.concatenate([be, ex[:, 1]]),
            np.concatenate([cs, ex[:, 2]]), np.concatenate([ga, ex[:, 3]]),
            np.concatenate([end, np.ones(len(extra), end.dtype)]))


def _in_ranges(q_ranges: Ranges, v_ranges: Ranges, tol: float) -> Ranges:
    """q-ranges intersected with v'-ranges (given in v' = q^2), as ranges of v'."""
    sq = [(lo * lo, hi * hi) for lo, hi in q_ranges]
    out = []
    for lo1, hi1 in sq:
        for lo2, hi2 in v_ranges:
            # each end within its own rounding (a range's far end can be 1e35 (m/s)^2)
            lo, hi = max(lo1, lo2 - tol * lo2), min(hi1, hi2 + tol * hi2)
            if lo <= hi:
                out.append((max(min(lo, hi2), lo2), min(max(hi, lo2), hi2)))
    out.sort()
    return out


def step_ranges(al, be, cs, ga, end, v: float, nxt: Ranges, tol: float = FIBRE_TOL) -> Ranges:
    """Admissible v' after v on one interval inside the ranges ``nxt`` of K_k+1, as ranges of v'."""
    return _in_ranges(fibre(al, be, cs, ga, end, float(np.sqrt(max(v, 0.0))), tol), nxt, tol)


def controllable_ranges(al, be, cs, ga, end, nxt: Ranges, cap: float) -> Ranges:
    """K_k = {v <= cap : some admissible v' after v lies in K_k+1 = nxt}, as ranges of v."""
    a2, b2, c2, g2, e2 = _with_ranges(al, be, cs, ga, end, nxt)
    pcap = float(np.sqrt(cap)) if cap < np.inf else np.inf
    crit = critical_p(a2, b2, c2, g2, e2)
    crit = crit[crit <= pcap]
    if pcap < np.inf:
        crit = np.unique(np.append(crit, pcap))
    top = crit[-1] if crit.size else 0.0
    # samples: every critical value and a point between each two (and one beyond the last)
    mids = 0.5 * (crit[:-1] + crit[1:])
    samples = np.empty(2 * crit.size - 1 + (pcap == np.inf))
    samples[0 : 2 * crit.size - 1 : 2] = crit
    samples[1 : 2 * crit.size - 2 : 2] = mids
    if pcap == np.inf:
        samples[-1] = 2.0 * top + 1.0
    ok = np.array([bool(step_ranges(al, be, cs, ga, end, x * x, nxt)) for x in samples])
    test = lambda x: bool(step_ranges(al, be, cs, ga, end, x * x, nxt))  # noqa: E731
    ranges: Ranges = []
    i = 0
    n = samples.size
    while i < n:
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and ok[j + 1]:
            j += 1
        lo = samples[i] if i == 0 else _bisect(test, samples[i - 1], samples[i])
        if j == n - 1:
            hi = np.inf if pcap == np.inf else samples[j]
        else:
            hi = _bisect(test, samples[j + 1], samples[j])
        ranges.append((lo * lo, hi * hi if hi < np.inf else np.inf))
        i = j + 1
    return ranges


def _bisect(test, bad: float, good: float) -> float:
    """The point next to ``good`` (test True) on the segment to ``bad`` (test False) where the
    test changes, to rounding; returns a point where the test holds."""
    for _ in range(BISECTIONS):
        mid = 0.5 * (bad + good)
        if mid == bad or mid == good:
            break
        if test(mid):
            good = mid
        else:
            bad = mid
    return good


def exact_passes(stages: list[tuple], cap: FloatArray, v_start: float, v_end: float):
    """Backward pass with exact sets, then the greedy forward pass inside them.

    Parameters
    ----------
    stages : list of (al, be, cs, ga, end), length N
        Every interval's constraints.
    cap : ndarray, shape (N + 1,)
        Upper bounds on v at the grid points.

    Returns
    -------
    v : ndarray, shape (N + 1,) or None
        The profile (None: infeasible; +inf from the first grid point where no row bounds the
        speed).
    sets : list of ranges, length N + 1
        The exact controllable sets K_k.
    where : int
        Grid index of the failure (-1: none; N + 1: the start speed is outside K_0).
    """
    n = len(stages)
    sets: list[Ranges] = [[] for _ in range(n + 1)]
    tol_end = 1e-10 * max(v_end, cap[n] if cap[n] < np.inf else 0.0) + 1e-16
    if v_end > cap[n] + tol_end:
        return None, sets, n
    sets[n] = [(v_end, v_end)]
    for k in range(n - 1, -1, -1):
        sets[k] = controllable_ranges(*stages[k], sets[k + 1], float(cap[k]))
        if not sets[k]:
            return None, sets, k
    slack = lambda x: 1e-10 * abs(x) + 1e-16  # noqa: E731
    if not any(lo - slack(lo) <= v_start <= hi + slack(hi) for lo, hi in sets[0]):
        return None, sets, n + 1
    v = np.zeros(n + 1)
    v[0] = v_start
    for k in range(n):
        nxt = step_ranges(*stages[k], v[k], sets[k + 1])
        if not nxt:  # only by rounding at an end of K_k: take the range with more slack
            nxt = step_ranges(*stages[k], v[k], sets[k + 1], 2.0 * FIBRE_TOL)
        if not nxt:
            return None, sets, k
        v[k + 1] = nxt[-1][1]
        if not v[k + 1] < np.inf:  # no row bounds the speed: the caller reports it
            v[k + 1:] = np.inf
            break
    return v, sets, -1


def reachable_ranges(stages: list[tuple], sets: list[Ranges], cap: FloatArray,
                     v_start: float) -> list[Ranges]:
    """S_k = R_k ∩ K_k: the speeds at s_k that lie on some feasible profile.

    R_k+1 = {v' <= cap : some v in S_k admits v'} is :func:`controllable_ranges` of the interval
    read backwards (v and v' swapped); empty lists past an empty S_k.
    """
    n = len(stages)
    out: list[Ranges] = [[] for _ in range(n + 1)]
    out[0] = _intersect(sets[0], [(v_start, v_start)]) or [(v_start, v_start)]
    for k in range(n):
        al, be, cs, ga, end = stages[k]
        reach = controllable_ranges(be, al, cs, ga, 1 - end, out[k], float(cap[k + 1]))
        out[k + 1] = _widen_intersect(reach, sets[k + 1])
        if not out[k + 1]:
            break
    return out


def _widen_intersect(a: Ranges, b: Ranges) -> Ranges:
    """Intersection of two unions of ranges that were found to rounding: a point where they
    touch within a few ulps counts."""
    out = []
    for lo1, hi1 in a:
        for lo2, hi2 in b:
            lo, hi = max(lo1, lo2), min(hi1, hi2)
            slack = 1e-12 * max(abs(lo), abs(hi) if hi < np.inf else 0.0) + 1e-300
            if lo <= hi + slack:
                out.append((min(lo, hi), hi))
    out.sort()
    return out


def duration_bound(delta: FloatArray, feasible_sets: list[Ranges]) -> float:
    """A lower bound on the optimal duration: every feasible v_k is at most max S_k (s)."""
    top = np.array([r[-1][1] if r else 0.0 for r in feasible_sets])
    sd = np.sqrt(np.maximum(top, 0.0))
    total = sd[:-1] + sd[1:]
    with np.errstate(divide="ignore"):
        return float(np.sum(np.where(total > 0, 2.0 * delta / np.where(total > 0, total, 1.0), np.inf)))


def greedy_certified(al: FloatArray, be: FloatArray, cs: FloatArray, ga: FloatArray,
                     end: NDArray, v: FloatArray, klo: FloatArray, khi: FloatArray,
                     intervals: NDArray | None = None) -> bool:
    """True where :func:`uncertified_intervals` finds none (see there)."""
    return not np.any(uncertified_intervals(al, be, cs, ga, end, v, klo, khi, intervals))


def uncertified_intervals(al: FloatArray, be: FloatArray, cs: FloatArray, ga: FloatArray,
                          end: NDArray, v: FloatArray, klo: FloatArray, khi: FloatArray,
                          intervals: NDArray | None = None) -> NDArray[np.bool_]:
    """Certificate that a greedy profile v is the optimum, given the controllable sets' hulls.

    Greedy: v_k+1 is the largest admissible v' after v_k in K_k+1.  Let w be any feasible
    profile with w_k <= v_k (w_k in [klo_k, v_k]) and w_k+1 > v_k+1 (in (v_k+1, khi_k+1]).
    Each constraint ``F(v) + H(v') <= gamma`` is separable (F = alpha v [+ C sqrt v],
    H = beta v' [+ C sqrt v']); (v_k, w_k+1) meets it if F(v_k) <= F(w_k), or
    H(w_k+1) <= H(v_k+1), or F(v_k) + H(w_k+1) <= gamma, so it suffices that one of

        F(v_k) <= min F over [klo_k, v_k],   max H over [v_k+1, khi_k+1] <= H(v_k+1),
        F(v_k) + max H over [v_k+1, khi_k+1] <= gamma

    holds for every constraint of every interval: then (v_k, w_k+1) is admissible, a
    contradiction with the greedy step, so by induction v >= w componentwise and T(v) <= T(w).
    Valid when the greedy step and K are exact (as in :func:`exact_passes`); F, H are
    parabolas in sqrt, so the extremes are in closed form.

    Parameters
    ----------
    al, be, cs, ga : ndarray, shape (N, M)
        Every interval's constraints; ``end`` (M,).
    v, klo, khi : ndarray, shape (N + 1,)
        The profile and the bottom and top of every controllable set.
    intervals : ndarray of int, optional
        The intervals to check (default all).

    Returns
    -------
    ndarray of bool, shape (len(intervals),)
        True on the intervals where some constraint meets none of the three conditions.
    """
    k = np.arange(al.shape[0], dtype=np.int64) if intervals is None else np.asarray(intervals, dtype=np.int64)
    out = np.empty(k.size, dtype=np.bool_)
    if k.size:
        # compiled, elementwise the numpy formulation (tests/topp/reference_certificate.py)
        contiguous = lambda x: np.ascontiguousarray(x, dtype=float)  # noqa: E731
        uncertified(contiguous(al), contiguous(be), contiguous(cs), contiguous(ga),
                    np.ascontiguousarray(end, dtype=np.int64), contiguous(v), contiguous(klo), contiguous(khi), k, out)
    return out
