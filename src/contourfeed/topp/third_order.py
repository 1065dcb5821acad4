"""The time-optimal feed under third-order limits (jerk, force rate): a sequential LP.

Problem
-------
Variables ``v_k = sd(s_k)^2`` (k = 0..N), ``a_k = (v_k+1 - v_k) / (2 h_k)`` the mean sdd
of interval k.  Minimise the exact time of the profile

    T(v) = sum_k 2 h_k / (sqrt(v_k) + sqrt(v_k+1))

subject to the second-order rows (:class:`~contourfeed.topp.constraints.ConstraintRows`,
``lower <= a a_k + b v + c sqrt(v) + d <= upper`` at both ends of every interval), the
boundary conditions (:class:`~contourfeed.topp.solver.BoundaryConditions`) and the product
rows of :mod:`contourfeed.topp.third_order_rows`, ``|sqrt(v_p) L(v) + M(v)| <= J`` with L, M
affine.  T is convex in v (``1 / (sqrt + sqrt)`` of a concave positive function); the
product rows are not.

The time model is constant sdd on every interval (the sum above) except on the intervals of
the jerk-limited start from a rest point (``jerk_start``): there the motion is at constant
jerk from rest, ``s = j t^3 / 6``, ``v ~ d^(4/3)`` (d the distance from the rest point),
modelled as ``v^(3/4)`` linear in s, exact for it, with the time ``3 h_k / (a^2 + a b + b^2)``
(``a, b = v^(1/4)`` at the ends, also convex; ``3 h / sqrt(v_e)`` on the interval next to the
rest point, where constant sdd gives ``2 h / sqrt(v_e)``, the jerk-unlimited start: a third
too fast there, an error of order ``(h_0 / J)^(1/3)`` in the duration).  Which intervals:
first every interval next to a rest point under a rest row
(:attr:`~contourfeed.topp.third_order_rows.ProductRows.rest_intervals`); once the iteration
has converged, those from a rest point whose rest row is used to within ``ACTIVE_RTOL`` to
the end of the run of such nodes after (or before) it, and the iteration goes on from the
same v with that model (:func:`_jerk_runs`).  The reported duration is that of the returned
profile under this model (:func:`profile_time`), never extrapolated.

Method (conservative sequential LP)
-----------------------------------
Each iteration solves one sparse LP (HiGHS) around the current feasible iterate v0, on the
trust box ``|v - v0| <= rho v0`` (and ``0 <= v <= cap``), with every nonlinear term replaced
by a linear bound that is *conservative on the box*, so that every LP solution is feasible
for the nonlinear discretised problem:

- ``sqrt(v)`` is concave: below its tangent at v0 (``sqrt(v0) + (v - v0) / (2 sqrt(v0))``)
  and above its secant over the box.  A second-order row with ``c != 0`` takes, for each of
  its two sides, whichever of both keeps it on the safe side (upper bound with c > 0: the
  tangent; with c < 0: the secant; the lower bound the other way round).
- A product row without M (the tool jerk; the force rate on a machine without viscous
  friction): ``|sqrt(v_p) L| <= J`` is ``|L(v)| <= J / sqrt(v_p)``, and ``J / sqrt(v)`` is
  convex, so its tangent at v0 is a lower bound of it: the row
  ``|L(v)| <= J (1.5 - 0.5 v_p / v0_p) / sqrt(v0_p)`` implies the nonlinear one for every
  v_p > 0 (at v_p = 0 the product is 0) and is tight at v0.
- A product row with M (force rate with viscous friction, ``U = c``, ``W = c'``): with
  ``D = sqrt(v_p) - sqrt(v0_p)`` and ``L = L(v0) + dL``,
  ``sqrt(v_p) L + M = sqrt(v0_p) L(v) + L(v0) D + D dL + M(v)``;
  ``L(v0) D`` is bounded by ``L(v0)`` times the tangent or the secant (by the sign of L(v0)),
  and ``|D dL| <= max|D| * sum_j |L_j| r_j =: eps`` over the box (r the box's half widths),
  so ``sqrt(v0_p) L(v) + L(v0) (tangent or secant - sqrt(v0_p)) + M(v) +- eps`` within
  ``[-J, J]`` is conservative.  eps is quadratic in the box size: the LP is feasible again
  once the box is small enough, and the row tends to the exact one.

The objective is linearised at v0 (gradient of T).  A step is accepted only if the exact T
decreases and the independent check (:func:`check_feasible`: the rows evaluated with
``sqrt``, not linearised) passes, so the iterates are feasible and T decreases
monotonically.  The box grows after good steps and shrinks after poor or rejected ones
(also when the LP is infeasible, which the eps terms can make it for a large box); the
iteration stops when steps gain less than ``tolerance`` three times running or when the box
has shrunk to ``rho_min`` (a box without descent shrinks: the conservative secants and eps
terms loosen with it).

The LPs (HiGHS' dual simplex through ``highspy``) are scaled (variables v / v0, every row by
its magnitude at v0: for a product row its bound's, not the sum of its stencil's terms,
which cancel to it and are ~ v / h^2, so that the margin of LP_MARGIN costs the row 1e-9 of
its limit on any grid, not 1e-9 v / (h^2 J / sqrt(v)): 1e-3 of J on a 12 um grid, which
stalled the iteration there) and share their work: each starts from the last LP's basis with only the
rows near their bound at v0 and those binding in that basis; rows its solution breaks are
added and the LP solved again from its basis until none is broken, so the result is the
optimum of the LP with every row.  Rows that cannot become active on the box (interval
bounds) are never passed.

Start and shortcuts
-------------------
The start is the second-order optimum.  If it meets the product rows and there is no rest
row (no rest point), it is returned unchanged (it is then the optimum: the second-order
problem is a relaxation).  Otherwise it
is scaled down, ``lambda^2 v``, with the largest lambda (bisection) that meets every row: a
time scaling multiplies the jerk by ``lambda^3``, the inertial forces by ``lambda^2``.  When
no lambda down to ``MIN_SCALE`` is feasible, the problem is reported infeasible at the worst
row of the smallest scaled profile (grid point, row).  The second-order optimum's duration is
a lower bound: ``optimality_gap = (T - T_2 (1 - g_2)) / T`` is a proven bound on the time lost
(g_2 the second-order profile's own gap, 0 when it is certified optimal).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import highspy
from numpy.typing import NDArray

from contourfeed.topp.constraints import ConstraintRows
from contourfeed.topp.result import FeedProfile, Location
from contourfeed.topp.solver import FEASIBILITY_RTOL, BoundaryConditions
from contourfeed.topp.third_order_rows import ProductRows

FloatArray = NDArray[np.float64]

__all__ = ["ThirdOrderOptions", "ThirdOrderInfo", "solve_third_order", "check_feasible", "profile_time"]

#: Smallest time scaling tried for the start profile.
MIN_SCALE = 1e-4
#: Margin of every LP row relative to its magnitude (HiGHS runs with a 1e-10 feasibility tolerance).
LP_MARGIN = 1e-9
#: A product row holds when |y| <= limit (1 + PRODUCT_RTOL) (rounding of the evaluation only).
PRODUCT_RTOL = 1e-12


@dataclass(frozen=True)
class ThirdOrderOptions:
    """Iteration control of :func:`solve_third_order`.

    Attributes
    ----------
    max_iterations : int
        LPs solved at most.
    tolerance : float
        Stop when accepted steps improve T by less than this (relative) three times running.
    rho_start, rho_min, rho_max : float
        Trust box half width relative to v0: first, smallest (stop below), largest.
    """

    max_iterations: int = 300
    tolerance: float = 1e-7
    rho_start: float = 0.5
    rho_min: float = 1e-7
    rho_max: float = 4.0


@dataclass(frozen=True)
class ThirdOrderInfo:
    """What the sequential LP did: iterations, LPs, accepted steps, scale of the start, times,
    and ``jerk_start`` (int (Q,)): the intervals timed as the jerk-limited start
    (:func:`profile_time`; ``profile_time(s, sd**2, jerk_start)`` is the profile's t)."""

    iterations: int
    accepted: int
    start_scale: float
    second_order_duration: float
    lp_seconds: float
    total_seconds: float
    unchanged: bool
    jerk_start: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))


def _model(n: int, jerk_start: NDArray[np.int64] | None) -> NDArray[np.bool_]:
    """Mask (N,) of the intervals timed as the constant-jerk motion (``v^(3/4)`` linear in s)."""
    power = np.zeros(n, bool)
    if jerk_start is not None:
        power[jerk_start] = True
    return power


def _interval_times(s: FloatArray, v: FloatArray, power: NDArray[np.bool_]) -> FloatArray:
    """Time of every interval (N,): ``2 h / (a^2 + b^2)`` (constant sdd, v linear in s) or,
    where ``power``, ``3 h / (a^2 + a b + b^2)`` (``v^(3/4)`` linear in s), a, b = v^(1/4) at its ends."""
    a = np.sqrt(np.sqrt(np.maximum(v, 0.0)))
    lo, hi = a[:-1], a[1:]
    h = np.diff(s)
    with np.errstate(divide="ignore"):
        return np.where(power, 3.0 * h / (lo * lo + lo * hi + hi * hi), 2.0 * h / (lo * lo + hi * hi))


def profile_time(s: FloatArray, v: FloatArray, jerk_start: NDArray[np.int64] | None = None) -> FloatArray:
    """Time at every grid point (N+1,) of the profile v = sd^2 (s (N+1,) in m, v in m^2/s^2).

    Constant sdd per interval (v linear in s), except on the intervals ``jerk_start``
    (indices): there ``v^(3/4)`` is linear in s, the shape of the motion at constant jerk from
    rest (``s = j t^3 / 6``: ``v ~ s^(4/3)``), whose time is ``3 h / (a^2 + a b + b^2)``
    (``a, b = v^(1/4)`` at the interval's ends; ``3 h / sqrt(v_e)`` next to a rest point, where
    constant sdd takes ``2 h / sqrt(v_e)``).  The solver times the intervals next to a rest
    point under a rest row and the runs of jerk-limited points that follow them so
    (:attr:`ThirdOrderInfo.jerk_start`).
    """
    power = _model(s.size - 1, jerk_start)
    return np.concatenate(([0.0], np.cumsum(_interval_times(s, v, power))))


def check_feasible(s: FloatArray, v: FloatArray, rows: ConstraintRows, product: ProductRows,
                   cap: FloatArray) -> tuple[bool, float, float]:
    """Independent check of v (N+1,) against the nonlinear discretised problem.

    Returns
    -------
    ok : bool
        Every second-order row within FEASIBILITY_RTOL (the second-order solver's own
        standard), every product row within PRODUCT_RTOL, ``0 <= v <= cap``.
    worst_second, worst_product : float
        Largest relative violation of the second-order rows (<= 0: holds) and largest
        product-row utilisation |y| / limit.
    """
    if np.any(v < 0.0) or np.any(v > cap):
        return False, np.inf, np.inf
    u = np.diff(v) / (2.0 * np.diff(s))
    second = float(np.max(rows.violation(u, v))) if rows.n_rows else -np.inf
    util = float(np.max(product.utilisation(v))) if product.size else 0.0
    return bool(second <= FEASIBILITY_RTOL and util <= 1.0 + PRODUCT_RTOL), second, util


def _sqrt_bounds(v0: FloatArray, lo: FloatArray, hi: FloatArray) -> tuple[FloatArray, ...]:
    """Tangent (slope, intercept) and secant (slope, intercept) of sqrt on [lo, hi] per point."""
    vt = np.where(v0 > 0.0, v0, 0.5 * (lo + hi))
    with np.errstate(divide="ignore", invalid="ignore"):
        rt = np.sqrt(vt)
        t_slope = np.where(vt > 0.0, 0.5 / rt, 0.0)
        t_icpt = 0.5 * rt
        width = hi - lo
        s_slope = np.where(width > 0.0, (np.sqrt(hi) - np.sqrt(lo)) / width, 0.0)
    s_icpt = np.sqrt(lo) - s_slope * lo
    return t_slope, t_icpt, s_slope, s_icpt


#: Key space of one family of LP rows (a family: a kind of row and a side).
_FAMILY = np.int64(1) << np.int64(40)


class _LP:
    """Rows ``A v <= b`` of one iteration, each with a key that names it across iterations.

    Rows are scaled (each divided by its magnitude at v0 and tightened by LP_MARGIN of it:
    HiGHS holds rows to its tolerance only) and so are the variables (v = sc x, sc = v0), so
    that the LP is well conditioned whatever the range of v.  A row enters the LP where it
    can become active on the box (``live``) or where it entered an earlier LP (see
    :class:`_WarmStart`), so that consecutive LPs share their rows and HiGHS restarts from
    the last basis.
    """

    def __init__(self, n: int, v0: FloatArray) -> None:
        self.n, self.v0 = n, v0
        self.parts: list[tuple[NDArray[np.int64], NDArray[np.int64], FloatArray, FloatArray, NDArray[np.bool_]]] = []

    def add(self, family: int, index: NDArray[np.int64], cols: NDArray[np.int64], vals: FloatArray,
            rhs: FloatArray, live: NDArray[np.bool_], magnitude: FloatArray | None = None) -> None:
        """Rows (K,): keys from ``family`` and ``index`` (K,), coefficients (K, m <= 4) on
        columns (K, m), right-hand sides (K,), ``live`` (K,); ``magnitude`` (K,): the rows'
        size at v0 where the sum of their terms' sizes overstates it (default that sum)."""
        if rhs.size == 0:
            return
        if magnitude is None:
            scale = np.abs(rhs) + np.einsum("kj,kj->k", np.abs(vals), self.v0[cols])
        else:
            scale = np.asarray(magnitude, dtype=float)
        scale = np.where(scale > 0.0, scale, 1.0)
        pad = 4 - cols.shape[1]
        cols = np.pad(cols, ((0, 0), (0, pad)), mode="edge")
        vals = np.pad(vals / scale[:, None], ((0, 0), (0, pad)))
        self.parts.append((family * _FAMILY + index, cols, vals, rhs / scale - LP_MARGIN, live))


_BASIC = highspy.HighsBasisStatus.kBasic


#: A row enters the first LP of an iteration when its linearisation at v0 is within this
#: share of its magnitude from its bound; the others enter only when the LP's solution breaks them.
NEAR = 1e-3


class _WarmStart:
    """HiGHS (dual simplex) across the iterations, with rows generated as they are needed.

    An LP starts with the rows near their bound at v0 and the rows binding in the last LP's
    basis; every row (of the box-reachable ones) that its solution breaks is added and the LP
    solved again from the current basis, until none is broken: the result is the optimum of
    the LP with all rows.  Only rows whose slack is basic leave, so the last basis, extended
    by basic slacks for new rows, stays a basis.
    """

    def __init__(self) -> None:
        self.status: dict[int, highspy.HighsBasisStatus] = {}  # rows nonbasic in the last basis
        self.binding = np.zeros(0, np.int64)  # their keys, sorted
        self.col_status: list[highspy.HighsBasisStatus] | None = None
        self.rounds = 0

    def solve(self, lp: _LP, grad: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray | None:
        """Minimise grad . v on the rows and the box [lo, hi]; None if HiGHS finds no optimum."""
        import scipy.sparse as sparse  # here: only jerk-limited problems need it (0.25 s to import)

        n = lp.n
        sc = np.where(lp.v0 > 0.0, lp.v0, np.maximum(hi, 1.0))
        if lp.parts:
            key, cols, vals, rhs, live = (np.concatenate([q[i] for q in lp.parts]) for i in range(5))
        else:
            key, cols, vals, rhs, live = (np.zeros(0, np.int64), np.zeros((0, 4), np.int64), np.zeros((0, 4)),
                                          np.zeros(0), np.zeros(0, bool))
        sel = np.flatnonzero(live)
        key, cols, vals, rhs = key[sel], cols[sel], vals[sel] * sc[cols[sel]], rhs[sel]
        x0 = lp.v0 / sc
        near = np.einsum("kj,kj->k", vals, x0[cols]) - rhs > -NEAR
        binding = np.isin(key, self.binding, assume_unique=True)
        chosen = near | binding
        status = self.status
        x = None
        for _ in range(30):
            idx = np.flatnonzero(chosen)
            m = idx.size
            a = sparse.coo_matrix((vals[idx].reshape(-1), (np.repeat(np.arange(m), 4), cols[idx].reshape(-1))),
                                  shape=(m, n)).tocsc()
            h = highspy.Highs()
            h.setOptionValue("output_flag", False)
            h.setOptionValue("primal_feasibility_tolerance", 1e-10)
            h.passModel(n, m, a.nnz, 1, 1, 0.0, grad * sc, lo / sc, hi / sc, np.full(m, -highspy.kHighsInf),
                        rhs[idx], a.indptr[:-1].astype(np.int32), a.indices.astype(np.int32), a.data,
                        np.zeros(n, np.int32))
            if self.col_status is not None:
                basis = highspy.HighsBasis()
                basis.col_status = self.col_status
                basis.row_status = [status.get(k, _BASIC) for k in key[idx].tolist()]
                h.setBasis(basis)
            h.run()
            self.rounds += 1
            if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
                self.col_status, self.status, self.binding = None, {}, np.zeros(0, np.int64)
                return None
            got = h.getBasis()
            self.col_status = got.col_status
            rows = got.row_status
            status = {k: s for k, s in zip(key[idx].tolist(), rows) if s != _BASIC}
            x = np.asarray(h.getSolution().col_value)
            broken = (np.einsum("kj,kj->k", vals, x[cols]) - rhs > 1e-12) & ~chosen
            if not broken.any():
                break
            chosen |= broken
        else:
            self.col_status, self.status, self.binding = None, {}, np.zeros(0, np.int64)
            return None
        self.status = status
        self.binding = np.sort(np.fromiter(status.keys(), np.int64, len(status)))
        return np.clip(x * sc, lo, hi)


def _second_order(lp: _LP, s: FloatArray, rows: ConstraintRows, v0: FloatArray, lo: FloatArray,
                  hi: FloatArray, sq: tuple[FloatArray, ...]) -> None:
    """The second-order rows, linearised conservatively on the box (live: can become active)."""
    n = rows.n_intervals
    h = np.diff(s)
    t_slope, t_icpt, s_slope, s_icpt = sq
    k = np.arange(n)
    for end in (0, 1):
        j = k + end
        a = rows.a[:, end, :] / (2.0 * h[:, None])
        for side, (sign, bound) in enumerate(((1.0, rows.upper[:, end, :]), (-1.0, -rows.lower[:, end, :]))):
            c = sign * rows.c[:, end, :]
            use_t = c > 0.0  # an upper bound of c sqrt(v): tangent where c > 0, secant where c < 0
            slope = np.where(use_t, t_slope[j, None], s_slope[j, None])
            icpt = np.where(use_t, t_icpt[j, None], s_icpt[j, None])
            c0 = -sign * a + (end == 0) * (sign * rows.b[:, end, :] + c * slope)
            c1 = sign * a + (end == 1) * (sign * rows.b[:, end, :] + c * slope)
            const = sign * rows.d[:, end, :] + c * icpt
            top = (np.maximum(c0 * lo[k, None], c0 * hi[k, None]) + np.maximum(c1 * lo[k + 1, None], c1 * hi[k + 1, None])
                   + const)
            ii, rr = np.nonzero(np.isfinite(bound))
            live = top[ii, rr] > bound[ii, rr]
            lp.add(2 * end + side, ii * rows.n_rows + rr, np.stack([ii, ii + 1], axis=1),
                   np.stack([c0[ii, rr], c1[ii, rr]], axis=1), bound[ii, rr] - const[ii, rr], live)


def _product(lp: _LP, product: ProductRows, v0: FloatArray, lo: FloatArray, hi: FloatArray,
             sq: tuple[FloatArray, ...]) -> None:
    """The product rows, linearised conservatively on the box (live: can become active)."""
    if not product.size:
        return
    p, cols, L, M, lim = product.p, product.cols, product.L, product.M, product.limit
    vc0 = v0[cols]
    half = np.maximum(v0 - lo, hi - v0)
    l_at = np.einsum("kj,kj->k", L, vc0) + product.l0
    m_at = np.einsum("kj,kj->k", M, vc0)
    lam = np.einsum("kj,kj->k", np.abs(L), half[cols])
    mu = np.einsum("kj,kj->k", np.abs(M), half[cols])
    reach = np.sqrt(hi[p]) * (np.abs(l_at) + lam) + np.abs(m_at) + mu
    live = reach > lim
    no_m = ~np.any(M != 0.0, axis=1)
    r0 = np.sqrt(v0[p])
    t_slope, t_icpt, s_slope, s_icpt = sq
    # rows without M and v0_p > 0: the tangent of J / sqrt(v) (exact lower bound of it)
    tangent = no_m & (v0[p] > 0.0)
    i = np.flatnonzero(tangent)
    if i.size:
        coef = 0.5 * lim[i] / (r0[i] * v0[p[i]])
        rhs = 1.5 * lim[i] / r0[i]
        all_cols = np.concatenate([cols[i], p[i, None]], axis=1)
        for family, sign in ((4, 1.0), (5, -1.0)):
            vals = np.concatenate([sign * L[i], coef[:, None]], axis=1)
            # the size of a row is its bound's: the stencil's terms (~ v / h^2) cancel to it, and
            # a margin relative to their sum would cost the limit ~1e-9 v / (h^2 J / sqrt(v))
            lp.add(family, i, all_cols, vals, rhs - sign * product.l0[i], live[i],
                   magnitude=rhs + np.abs(product.l0[i]))
    i = np.flatnonzero(~tangent)
    if i.size:
        pi = p[i]
        d_max = np.maximum(np.sqrt(hi[pi]) - r0[i], r0[i] - np.sqrt(lo[pi]))
        eps = d_max * lam[i]
        all_cols = np.concatenate([cols[i], pi[:, None]], axis=1)
        for family, sign in ((6, 1.0), (7, -1.0)):
            # an upper bound of sign * L(v0) * D: the tangent where sign * L(v0) >= 0, else the secant
            g = sign * l_at[i]
            up = g >= 0.0
            slope = np.where(up, t_slope[pi], s_slope[pi])
            icpt = np.where(up, t_icpt[pi], s_icpt[pi])
            vals = np.concatenate([sign * (r0[i, None] * L[i] + M[i]), (g * slope)[:, None]], axis=1)
            const = sign * r0[i] * product.l0[i] + g * (icpt - r0[i]) + eps
            lp.add(family, i, all_cols, vals, lim[i] - const, live[i], magnitude=lim[i] + np.abs(const))


def _gradient(s: FloatArray, v: FloatArray, free: NDArray[np.bool_], power: NDArray[np.bool_]) -> FloatArray:
    """dT/dv (N+1,) at v (0 at fixed points) of the times of :func:`_interval_times`."""
    a = np.sqrt(np.sqrt(np.maximum(v, 0.0)))
    lo, hi = a[:-1], a[1:]
    h = np.diff(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        # constant sdd: T = 2 h / (a^2 + b^2), dT/dv = dT/d(a^2) / (2 a^2)
        lin = -2.0 * h / (lo * lo + hi * hi) ** 2
        g_lo = np.where(power, -3.0 * h * (2.0 * lo + hi) / (lo * lo + lo * hi + hi * hi) ** 2 / (4.0 * lo**3),
                        lin * 0.5 / (lo * lo))
        g_hi = np.where(power, -3.0 * h * (lo + 2.0 * hi) / (lo * lo + lo * hi + hi * hi) ** 2 / (4.0 * hi**3),
                        lin * 0.5 / (hi * hi))
    g = np.zeros(v.size)
    g[:-1] += np.where(lo > 0.0, g_lo, 0.0)
    g[1:] += np.where(hi > 0.0, g_hi, 0.0)
    return np.where(free, g, 0.0)


def _start(s: FloatArray, v2: FloatArray, rows: ConstraintRows, product: ProductRows,
           cap: FloatArray) -> tuple[float, FloatArray | None]:
    """Largest lambda in [MIN_SCALE, 1] with lambda^2 v2 feasible (bisection), or (lambda, None)."""
    ok = lambda lam: check_feasible(s, lam * lam * v2, rows, product, cap)[0]  # noqa: E731
    if ok(1.0):
        return 1.0, v2
    lo, hi = MIN_SCALE, 1.0
    if not ok(lo):
        return lo, None
    for _ in range(50):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        if hi / lo < 1.0 + 1e-3:
            break
    return lo, lo * lo * v2


def _profile(base: FeedProfile, v: FloatArray, status: str, message: str, gap: float,
             location: Location | None = None, jerk_start: NDArray[np.int64] | None = None) -> FeedProfile:
    s = base.s
    v = np.maximum(v, 0.0)
    t = profile_time(s, v, jerk_start)
    return FeedProfile(s=s, sd=np.sqrt(v), sdd=np.diff(v) / (2.0 * np.diff(s)), t=t, duration=float(t[-1]),
                       boundary_feed=base.boundary_feed, max_velocity=base.max_velocity,
                       controllable=base.controllable, active_index=np.full(s.size, -1, np.int64),
                       names=base.names, status=status, message=message, location=location, optimality_gap=gap)


def _infeasible(base: FeedProfile, s: FloatArray, v: FloatArray, rows: ConstraintRows,
                product: ProductRows, scale: float) -> FeedProfile:
    util = product.utilisation(v) if product.size else np.zeros(0)
    u = np.diff(v) / (2.0 * np.diff(s))
    second = rows.violation(u, v)
    if second.size and float(second.max()) > FEASIBILITY_RTOL:
        k, _, r = np.unravel_index(int(np.argmax(second)), second.shape)
        where, row = int(k), rows.names[int(r)]
        why = "a second-order row fails even at a very low feed (the machine cannot hold the path at rest)"
    else:
        i = int(np.argmax(util))
        where, row = int(product.node[i]), product.names[int(product.kind[i])]
        why = (f"even the second-order optimum slowed down to {scale:g} of its speed breaks it "
               f"({util[i]:.3g} x the limit): the limit is not met at any speed reachable there")
    location = Location(where, float(s[where]), row)
    z = np.zeros_like(v)
    prof = _profile(base, z, "infeasible", f"third-order limits infeasible at {location}: {why}", np.inf, location)
    return FeedProfile(**{**prof.__dict__, "duration": np.inf})


#: A node is jerk-limited when one of its product rows is used to within this share of its limit.
ACTIVE_RTOL = 1e-3


def _jerk_runs(product: ProductRows, v: FloatArray, rest: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Intervals (N,) of the jerk-limited starts at v: from a rest point whose rest row is used
    (to within ACTIVE_RTOL) to the end of the run of such nodes after it (or before it, into
    the stop): there the motion is the constant-jerk start, ``v ~ d^(4/3)``."""
    n1 = v.size
    used = np.zeros((3, n1))  # inner rows at the node, rest rows forward, backward
    if product.size:
        side = np.where(product.p == product.node, 0, np.where(product.p > product.node, 1, 2))
        np.maximum.at(used, (side, product.node), product.utilisation(v))
    active = used >= 1.0 - ACTIVE_RTOL
    stops = np.flatnonzero(rest)
    breaks = np.flatnonzero(~active[0] | rest)
    # forward: intervals r .. e - 2 (at least r), e the first break after r; backward:
    # b + 1 .. r - 1 (at least r - 1), b the last break before r
    e = breaks[np.minimum(np.searchsorted(breaks, stops, side="right"), breaks.size - 1)]
    e = np.where(e > stops, e, n1)
    b = breaks[np.maximum(np.searchsorted(breaks, stops, side="left") - 1, 0)]
    b = np.where(b < stops, b, -1)
    fwd = active[1, stops] & (stops < n1 - 1)
    bwd = active[2, stops] & (stops > 0)
    mark = np.zeros(n1, np.int64)  # +1 at a run's first interval, -1 past its last
    np.add.at(mark, stops[fwd], 1)
    np.add.at(mark, np.maximum(e[fwd] - 1, stops[fwd] + 1), -1)
    np.add.at(mark, np.minimum(b[bwd] + 1, stops[bwd] - 1), 1)
    np.add.at(mark, stops[bwd], -1)
    return np.cumsum(mark)[:-1] > 0


class _Loop:
    """The sequential LP on one time model (see the module docstring): every accepted step
    is feasible (:func:`check_feasible`) and shortens the time; counts kept across runs."""

    def __init__(self, s: FloatArray, rows: ConstraintRows, product: ProductRows, cap: FloatArray,
                 free: NDArray[np.bool_], options: ThirdOrderOptions) -> None:
        self.s, self.rows, self.product, self.cap, self.free, self.options = s, rows, product, cap, free, options
        self.iterations = self.accepted = 0
        self.lp_seconds = 0.0
        # shared by the runs: the rows are the same, only the objective changes
        self.warm = _WarmStart()

    def run(self, v: FloatArray, power: NDArray[np.bool_]) -> tuple[FloatArray, float]:
        """From the feasible v (N+1,) to the last accepted iterate and its time (s)."""
        s, rows, product, cap, free, options = self.s, self.rows, self.product, self.cap, self.free, self.options
        n1 = s.size
        t0 = float(np.sum(_interval_times(s, v, power)))
        rho, small, iterations = options.rho_start, 0, 0
        warm = self.warm
        while self.iterations + iterations < options.max_iterations and rho >= options.rho_min and small < 3:
            iterations += 1
            r = rho * v
            lo = np.where(free, np.maximum(v - r, 0.0), v)
            hi = np.where(free, np.minimum(v + r, cap), v)
            sq = _sqrt_bounds(v, lo, hi)
            lp = _LP(n1, v)
            _second_order(lp, s, rows, v, lo, hi, sq)
            _product(lp, product, v, lo, hi, sq)
            grad = _gradient(s, v, free, power)
            clock = time.perf_counter()
            cand = warm.solve(lp, grad, lo, hi)
            self.lp_seconds += time.perf_counter() - clock
            if cand is None:
                rho *= 0.25
                continue
            predicted = float(grad @ (v - cand))
            if predicted <= 0.1 * options.tolerance * t0:
                # no descent in the linearised problem on this box: a stationary point unless the
                # conservative bounds (secants, eps) hold it back, which a smaller box loosens
                rho *= 0.25
                continue
            t1 = float(np.sum(_interval_times(s, cand, power)))
            ok = check_feasible(s, cand, rows, product, cap)[0]
            if not ok or not t1 < t0:
                rho *= 0.25
                continue
            ratio = (t0 - t1) / predicted if predicted > 0.0 else 0.0
            small = small + 1 if (t0 - t1) < options.tolerance * t1 else 0
            v, t0, self.accepted = cand, t1, self.accepted + 1
            if ratio > 0.75:
                rho = min(2.0 * rho, options.rho_max)
            elif ratio < 0.25:
                rho *= 0.5
        self.iterations += iterations
        return v, t0


def solve_third_order(
    s: FloatArray,
    rows: ConstraintRows,
    product: ProductRows,
    boundary: BoundaryConditions,
    second_order: FeedProfile,
    options: ThirdOrderOptions = ThirdOrderOptions(),
) -> tuple[FeedProfile, ThirdOrderInfo]:
    """Time-optimal feed under the second-order rows and the product rows.

    Parameters
    ----------
    s : ndarray (N+1,)
        Grid (m).
    rows : ConstraintRows
        Second-order rows (N, 2, R) on the same grid.
    product : ProductRows
        Third-order rows (:func:`contourfeed.topp.third_order_rows.third_order_rows`).
    boundary : BoundaryConditions
        As for :func:`contourfeed.topp.solve`.
    second_order : FeedProfile
        The optimum of the second-order problem on this grid (its start and lower bound).
    options : ThirdOrderOptions

    Returns
    -------
    profile : FeedProfile
        Status ``"optimal"`` when the second-order optimum already meets the product rows
        (returned unchanged), ``"feasible"`` for the sequential LP's result (a local optimum;
        ``optimality_gap`` the proven bound against the second-order optimum), or
        ``"infeasible"`` (the location names grid point and row).
    info : ThirdOrderInfo
    """
    started = time.perf_counter()
    s = np.asarray(s, dtype=float)
    n1 = s.size
    cap = boundary.caps(n1)
    cap[0] = min(cap[0], boundary.sd_start**2)
    cap[-1] = min(cap[-1], boundary.sd_end**2)
    fixed_value = np.full(n1, np.nan)
    fixed_value[0], fixed_value[-1] = boundary.sd_start**2, boundary.sd_end**2
    free = np.isnan(fixed_value) & (cap > 0.0)
    t2 = second_order.duration
    def info(it: int, acc: int, lam: float, lp_s: float, same: bool,
             jerk_start: NDArray[np.int64] | None = None) -> ThirdOrderInfo:
        return ThirdOrderInfo(it, acc, lam, t2, lp_s, time.perf_counter() - started, same,
                              np.zeros(0, np.int64) if jerk_start is None else jerk_start)
    if not second_order.success:
        return second_order, info(0, 0, 0.0, 0.0, True)
    v2 = second_order.sd**2
    v2[~free] = np.minimum(v2[~free], cap[~free])
    scale, v = _start(s, v2, rows, product, cap)
    if v is None:
        return _infeasible(second_order, s, MIN_SCALE**2 * v2, rows, product, MIN_SCALE), info(0, 0, scale, 0.0, False)
    at_rest = cap == 0.0
    if scale == 1.0 and not np.any(_jerk_runs(product, v, at_rest)):
        return second_order, info(0, 0, 1.0, 0.0, True)
    # first every interval next to a rest point as the jerk-limited start (the rest rows'
    # model); once converged, the jerk-limited starts of the iterate: the runs of nodes at
    # their jerk limit from the rest points, timed as constant jerk (exact there); where the
    # limit is not reached next to a rest point, constant sdd.  The iteration goes on from the
    # same (feasible) v
    power = _model(n1 - 1, product.rest_intervals)
    loop = _Loop(s, rows, product, cap, free, options)
    v, t0 = loop.run(v, power)
    runs = _jerk_runs(product, v, at_rest)
    if np.any(runs != power):
        power = runs
        v, t0 = loop.run(v, power)
    iterations, accepted, lp_seconds = loop.iterations, loop.accepted, loop.lp_seconds
    # the second-order optimum bounds the third-order one from below; when that optimum is
    # itself only "feasible", its own gap weakens the bound
    lower = t2 * (1.0 - second_order.optimality_gap)
    gap = max(0.0, (t0 - lower) / t0) if np.isfinite(lower) else np.inf
    message = (f"third-order limits: sequential LP, {accepted} steps in {iterations} LPs from the second-order "
               f"optimum scaled by {scale:.3g}; at most {100 * gap:.3g} % slower than the optimum "
               f"(bound: the second-order optimum)")
    jerk_start = np.flatnonzero(power)
    return (_profile(second_order, v, "feasible", message, gap, jerk_start=jerk_start),
            info(iterations, accepted, scale, lp_seconds, False, jerk_start))
