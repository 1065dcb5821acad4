"""The feed fit under jerk and force-rate limits: one LP for a piecewise quintic with continuous
acceleration.

Under third-order limits (:mod:`contourfeed.planning.third_order`) the fitted squared feed P(s)
must join from part to part with continuous value *and* slope (sddot = P'/2 without steps) and
keep the tool jerk and actuator force rate (:mod:`contourfeed.output.third_order_check`) as well
as every second-order limit. The per-part fit of :mod:`contourfeed.output.fit` cannot: with
the joins fixed in advance, a part of a jerk-saturated optimum has no freedom left. Here every
grid interval i is a part,

    P_i(sigma) = V_i h00 + G+_i L_i h10 + V_i+1 h01 + G-_i+1 L_i h11
                 + sigma^2 (1 - sigma)^2 (y_i0 + y_i1 (2 sigma - 1)),

(cubic Hermite basis h, L_i the interval's length) with the node values V_k, node slopes
G-_k = G+_k (in and out; different only at a stop) and the y's unknowns of one sparse LP
(HiGHS): maximise the time-weighted sum of P over a dense sample (d time / dP = -ds P^(-3/2) / 2,
weights from the optimum) subject to, at every sample, rows that are *sufficient* for the
nonlinear limits and tight where P reaches the optimum v:

- P <= v (never faster than the optimum), P >= ``MIN_FRACTION`` v;
- tool feed and actuator speed: P <= (limit / |q'|)^2;
- actuator force ``m u + b P + c sqrt(P) + g + coulomb``: sqrt(P) on [0, v] lies between the
  secant P / sqrt(v) and the tangent sqrt(v) + (P - v) / (2 sqrt(v)), both linear in P; each
  side of the limit takes the one that makes it safe;
- actuator acceleration (where limited): ``|q' u + q'' P| <= limit``, linear;
- every third-order row ``sqrt(P) L + M`` (L, M linear in the unknowns): linear in
  theta = sqrt(P / v) in [0, 1], so ``|sqrt(v) L + M| <= limit`` and ``|M| <= limit``;
- at a stop, the acceleration steps from 0 to G+ / 2 (a polynomial with P = P' = 0 never
  leaves a stop): every row's coefficient of sddot times that step at most
  ``REST_STEP_TIME`` times its limit, a step that a jerk measured over 10 us sees as 0.8 of
  the limit (:data:`contourfeed.execution.verify` measures it so).

The sample rows hold exactly at the samples; between them a finer check (``CHECK_SAMPLES`` per
interval, the exact limits) adds its worst points as new samples and the LP is solved again,
until none breaks a limit by more than ``util_tol``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import highspy
import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import FeedProfileError
from contourfeed.execution.feedpoly import polyder_sigma, polyval_sigma
from contourfeed.machines.base import Machine
from contourfeed.output.limits_check import LimitTerms
from contourfeed.output.third_order_check import ThirdOrderTerms
from contourfeed.parallel.forking import available_cores, fork_map

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Shortest part (m) between segment joins and stops: the grid next to a stop is graded down
#: to 1e-9 m (planning.third_order.REST_SPACING); parts much shorter than that carry nothing
#: an NC block could (the written coordinates have 1e-10 mm).
MIN_PART_LENGTH = 1e-8
#: Rows per interval at the start (the finer check adds more where needed).
ROW_SAMPLES = 12
#: Samples per interval of the exact check between LP rounds.
CHECK_SAMPLES = 48
#: Rounds of (LP, check, new samples).
MAX_ROUNDS = 30
#: P >= MIN_FRACTION * v inside every interval (no stall).
MIN_FRACTION = 0.01
#: The acceleration step allowed at a stop, as a time: |step of the row| <= limit * this.
REST_STEP_TIME = 8e-6
#: The rows keep P below the optimum by this (relative) at their samples, so that it stays
#: below between them too.
SLOWER = 1e-7
#: P may exceed the optimum by this (relative) at a check point: the LP holds its rows to 1e-9.
FASTER_RTOL = 1e-9
#: Rows within this of their bound (relative to the limit) join the LP with the broken ones.
NEAR = 0.02
_BASIC = highspy.HighsBasisStatus.kBasic
#: Margin of the jerk and force-rate rows: they vary fastest between samples (P'' changes
#: within a part), so their samples keep 0.05 % in hand for the points between.
THIRD_MARGIN = 5e-4
#: Margin of every row relative to its limit (HiGHS holds the scaled rows to 1e-9).
ROW_MARGIN = 1e-8

_HERMITE = np.array([[1.0, 0.0, -3.0, 2.0, 0.0, 0.0], [0.0, 1.0, -2.0, 1.0, 0.0, 0.0],
                     [0.0, 0.0, 3.0, -2.0, 0.0, 0.0], [0.0, 0.0, -1.0, 1.0, 0.0, 0.0]])
# sigma^2 (1 - sigma)^2 and sigma^2 (1 - sigma)^2 (2 sigma - 1), ascending
_BUBBLES = np.array([[0.0, 0.0, 1.0, -2.0, 1.0, 0.0], [0.0, 0.0, -1.0, 4.0, -5.0, 2.0]])
#: Monomial coefficients (6, 6) of the six local unknowns' shape functions (rows).
_SHAPES = np.vstack([_HERMITE, _BUBBLES])


@dataclass(frozen=True)
class C1Problem:
    """The model terms the LP needs at any samples (s (K,) in m, each with its grid interval
    (K,)): ``limits`` gives :class:`~contourfeed.output.limits_check.LimitTerms` (second
    order), ``third`` :class:`~contourfeed.output.third_order_check.ThirdOrderTerms`; the
    machine gives the second-order limits themselves."""

    machine: Machine
    limits: Callable[[FloatArray, IntArray], LimitTerms]
    third: Callable[[FloatArray, IntArray], ThirdOrderTerms]


@dataclass(frozen=True)
class _Samples:
    """Samples of the fit: s, the optimum v there, their part and sigma in it, the solver
    grid's interval (for the model terms) and the length each stands for (objective)."""

    s: FloatArray
    v: FloatArray
    part: IntArray
    sigma: FloatArray
    grid_interval: IntArray
    ds: FloatArray

    def take(self, index: IntArray) -> _Samples:
        return _Samples(*(getattr(self, f)[index] for f in ("s", "v", "part", "sigma", "grid_interval", "ds")))


def part_nodes(s: FloatArray, v: FloatArray, forced: NDArray[np.bool_], min_length: float) -> IntArray:
    """Grid nodes (P+1,) where parts join: every ``forced`` node (segment joins, stops, the
    ends) and, between them, nodes at least ``min_length`` (m) apart (so the graded grid next
    to a stop, down to 1e-13 m, does not become parts no NC block could carry)."""
    forced = forced.copy()
    forced[[0, -1]] = True
    forced |= v == 0.0
    keep = forced.copy()
    fixed = np.flatnonzero(forced)
    for a, b in zip(fixed[:-1], fixed[1:]):
        last = s[a]
        for k in range(a + 1, b):  # noqa: B007  (third-order programs are small)
            if s[k] - last >= min_length and s[b] - s[k] >= min_length:
                keep[k] = True
                last = s[k]
    return np.flatnonzero(keep)


def _samples(s: FloatArray, v: FloatArray, nodes: IntArray, per_part: int, fractions: str) -> _Samples:
    """About ``per_part`` samples in every part, at least 2 per grid interval inside it, and
    both ends of every part (``fractions`` "mid": at the intervals' inner points, "nodes":
    also at the grid nodes inside parts, where the optimum has its kinks)."""
    m = s.size - 1
    part_of = np.searchsorted(nodes, np.arange(m), side="right") - 1  # grid interval -> part
    count = np.diff(nodes)[part_of]
    per = np.maximum(2, -(-per_part // count))
    k = np.repeat(np.arange(m), per)
    j = np.arange(k.size) - np.repeat(np.cumsum(per) - per, per)
    frac = (j + 0.5) / per[k]
    if fractions == "nodes":
        inner = np.flatnonzero(~np.isin(np.arange(m), nodes))  # intervals not starting a part
        k = np.concatenate([k, inner])
        frac = np.concatenate([frac, np.zeros(inner.size)])
    # both ends of every part (each with its own interval: the jerk may step there)
    k = np.concatenate([k, nodes[:-1], nodes[1:] - 1])
    frac = np.concatenate([frac, np.zeros(nodes.size - 1), np.ones(nodes.size - 1)])
    h = np.diff(s)
    x = s[k] + frac * h[k]
    part = part_of[k]
    length = s[nodes[1:]] - s[nodes[:-1]]
    sigma = np.clip((x - s[nodes[part]]) / length[part], 0.0, 1.0)
    vv = v[k] + frac * (v[k + 1] - v[k])
    ds = np.where((frac > 0) & (frac < 1), h[k] / per[k], 0.0)
    return _Samples(x, vv, part, sigma, k, ds)


def _powers(sigma: FloatArray, order: int) -> FloatArray:
    """Rows (K, 6): the order-th sigma-derivative of sigma^j, j = 0..5."""
    out = np.zeros((sigma.size, 6))
    for j in range(order, 6):
        factor = np.prod(np.arange(j - order + 1, j + 1)) if order else 1.0
        out[:, j] = factor * sigma ** (j - order)
    return out


class _Layout:
    """Columns of the unknowns: V_k, slopes (one per node, two at stops), y_i0, y_i1."""

    def __init__(self, s: FloatArray, v: FloatArray) -> None:
        n = s.size - 1
        self.n = n
        self.h = np.diff(s)
        stop = v == 0.0
        self.stop = stop
        self.V = np.arange(n + 1)
        count = 1 + stop.astype(np.int64)  # a stop has an in- and an out-slope
        slope_in = n + 1 + np.cumsum(count) - count
        slope_out = slope_in + stop
        col = int(n + 1 + count.sum())
        self.G_in, self.G_out = slope_in, slope_out
        self.Y = col + 2 * np.arange(n)
        self.size = col + 2 * n
        # scales: values by the node's v (or its neighbours' at a stop), slopes by v / h
        vn = np.maximum(v, 1e-300)
        around = np.maximum(np.concatenate([[vn[1]], vn[:-1]]), np.concatenate([vn[1:], [vn[-2]]]))
        vn = np.where(stop, around, vn)
        hn = np.minimum(np.concatenate([[self.h[0]], self.h]), np.concatenate([self.h, [self.h[-1]]]))
        self.scale = np.empty(self.size)
        self.scale[self.V] = vn
        self.scale[slope_in] = vn / hn
        self.scale[slope_out] = vn / hn
        vi = np.maximum(np.maximum(v[:-1], v[1:]), 1e-300)
        self.scale[self.Y] = vi
        self.scale[self.Y + 1] = vi

    def columns(self, interval: IntArray) -> IntArray:
        """The six columns (K, 6) of each sample's interval."""
        i = interval
        return np.stack([self.V[i], self.G_out[i], self.V[i + 1], self.G_in[i + 1], self.Y[i], self.Y[i] + 1], axis=1)

    def multipliers(self, interval: IntArray) -> FloatArray:
        """(K, 6): the length factors of the slopes, times the columns' scales."""
        L = self.h[interval]
        mult = np.stack([np.ones_like(L), L, np.ones_like(L), L, np.ones_like(L), np.ones_like(L)], axis=1)
        return mult * self.scale[self.columns(interval)]


def _derivative_rows(layout: _Layout, interval: IntArray, sigma: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Coefficients (K, 6) of P, u = P'/2 and w = P''/2 (' = d/ds) on the scaled unknowns."""
    mult = layout.multipliers(interval)
    L = layout.h[interval][:, None]
    p = (_powers(sigma, 0) @ _SHAPES.T) * mult
    u = (_powers(sigma, 1) @ _SHAPES.T) * mult / (2.0 * L)
    w = (_powers(sigma, 2) @ _SHAPES.T) * mult / (2.0 * L * L)
    return p, u, w


def _sample_rows(problem: C1Problem, layout: _Layout, samples: _Samples) -> tuple[list[FloatArray], list[IntArray], list[FloatArray]]:
    """Rows ``coef . x[cols] <= rhs`` of the samples (see the module notes), as lists of
    (R, 6) coefficients, (R, 6) columns and (R,) right-hand sides."""
    machine = problem.machine
    s, v, interval, sigma = samples.s, samples.v, samples.part, samples.sigma
    vpos = np.maximum(v, 0.0)
    root = np.sqrt(vpos)
    cols = layout.columns(interval)
    p, u, w = _derivative_rows(layout, interval, sigma)
    out_c: list[FloatArray] = []
    out_j: list[IntArray] = []
    out_r: list[FloatArray] = []

    def add(coef: FloatArray, rhs: FloatArray, scale: FloatArray, keep: NDArray[np.bool_] | None = None) -> None:
        scale = np.where(scale > 0, scale, 1.0)
        if keep is not None:
            coef, rhs, scale, c = coef[keep], rhs[keep], scale[keep], cols[keep]
        else:
            c = cols
        out_c.append(coef / scale[:, None])
        out_j.append(c)
        out_r.append(rhs / scale)

    scale_v = np.maximum(vpos, 1e-300)
    moving = vpos > 0.0  # at a stop P is V = 0 by its bounds
    add(p, (1.0 - SLOWER) * v, scale_v, moving)  # P <= v
    add(-p, -MIN_FRACTION * v, scale_v, moving)  # P >= MIN_FRACTION v
    terms = problem.limits(s, samples.grid_interval)
    limits, friction = machine.limits, machine.friction
    # tool feed, actuator speed: P <= bound
    bound = np.where(np.isfinite(terms.feed), terms.feed, np.inf) ** 2
    with np.errstate(divide="ignore"):
        speed = np.min((np.asarray(limits.speed)[None, :] / np.abs(terms.dq)) ** 2, axis=1)
    bound = np.minimum(bound, speed)
    finite = np.isfinite(bound)
    add(p, (1.0 - ROW_MARGIN) * bound, bound, finite)
    # actuator forces with sqrt(P) between its secant and tangent on [0, v]
    viscous = np.broadcast_to(np.asarray(friction.viscous, dtype=float), terms.m.shape) * terms.dq
    rest = terms.g + np.asarray(friction.coulomb, dtype=float) * terms.sign
    force = np.asarray(limits.force, dtype=float)
    safe_root = np.where(root > 0, root, 1.0)
    for j in range(terms.m.shape[1]):
        c = viscous[:, j]
        base = terms.m[:, j, None] * u + terms.b[:, j, None] * p
        # upper: c sqrt(P) <= c * tangent (c > 0) or c * secant (c < 0)
        t_slope, t_const = 0.5 / safe_root, 0.5 * root
        s_slope = np.where(root > 0, 1.0 / safe_root, 0.0)
        for sign in (1.0, -1.0):
            use_tangent = sign * c > 0
            slope = np.where(use_tangent, t_slope, s_slope)
            const = np.where(use_tangent, t_const, 0.0)
            coef = sign * (base + (c * slope)[:, None] * p)
            rhs = (1.0 - ROW_MARGIN) * force[j] - sign * (c * const + rest[:, j])
            add(coef, rhs, np.full(s.size, force[j]))
    if limits.acceleration is not None:
        acc = np.asarray(limits.acceleration, dtype=float)
        for j in range(terms.dq.shape[1]):
            row = terms.dq[:, j, None] * u + terms.ddq[:, j, None] * p
            for sign in (1.0, -1.0):
                add(sign * row, np.full(s.size, (1.0 - ROW_MARGIN) * acc[j]), np.full(s.size, acc[j]))
    # third order: |sqrt(v) L + M| <= limit and |M| <= limit
    third = problem.third(s, samples.grid_interval)
    for r in range(third.limit.size):
        L = third.A[:, r, None] * w + third.B[:, r, None] * u + third.C[:, r, None] * p
        M = third.E[:, r, None] * u + third.F[:, r, None] * p
        limit = np.full(s.size, third.limit[r])
        for sign in (1.0, -1.0):
            add(sign * (root[:, None] * L + M), (1.0 - THIRD_MARGIN) * limit - sign * root * third.D[:, r], limit)
            if np.any(third.E[:, r] != 0.0) or np.any(third.F[:, r] != 0.0):
                add(sign * M, (1.0 - THIRD_MARGIN) * limit, limit)
    return out_c, out_j, out_r


def _rest_rows(problem: C1Problem, layout: _Layout, s_grid: FloatArray, first_interval: IntArray,
               last_interval: IntArray, path_ends: tuple[bool, bool] = (True, True)
               ) -> tuple[list[FloatArray], list[IntArray], list[FloatArray]]:
    """At every stop the acceleration step into and out of it: |A_r| |G / 2| <= REST_STEP_TIME
    limit_r (half that each at a stop inside the path) for every third-order row (A: its coefficient of sddd; the step of sddot is an
    sddd of step / dt), and at least half that (G > 0 out of a stop, < 0 into it).
    ``path_ends``: whether the first and the last node are the path's own start and end (a
    stretch between stops of :func:`fit_c1` ends at stops inside the path)."""
    out_c: list[FloatArray] = []
    out_j: list[IntArray] = []
    out_r: list[FloatArray] = []
    nodes = np.flatnonzero(layout.stop)
    n = layout.n
    for k in nodes.tolist():
        for side, col, part in ((+1, layout.G_out[k], k), (-1, layout.G_in[k], k - 1)):
            if part < 0 or part >= n:
                continue
            interval = first_interval[part] if side > 0 else last_interval[part]
            terms = problem.third(np.array([s_grid[k]]), np.array([interval]))
            a = np.abs(terms.A[0])  # the row's coefficient of sddd: tool x', force m
            # at a stop inside the path the acceleration steps from the arriving value to the
            # leaving one at once: half the allowance each
            share = 1.0 if (k == 0 and path_ends[0]) or (k == n and path_ends[1]) else 0.5
            with np.errstate(divide="ignore"):
                bound = share * REST_STEP_TIME * terms.limit / a
            step = float(2.0 * np.min(bound)) if bound.size else np.inf
            sc = layout.scale[col]
            coef = np.zeros((2, 6))
            # side +1: step / 2 <= G <= step; -1: -step <= G <= -step / 2 (a polynomial with
            # P = P' = 0 never leaves the stop: the step must not vanish)
            coef[0, 0], coef[1, 0] = side, -side
            out_c.append(coef)
            out_j.append(np.full((2, 6), col, np.int64))
            out_r.append(np.array([step / sc, -0.5 * step / sc]) if np.isfinite(step) else np.array([1e300, 0.0]))
    return out_c, out_j, out_r


class _Rows:
    """All sample rows ``coef . x[cols] <= rhs``, of which the LP holds those ``chosen``."""

    def __init__(self) -> None:
        self.coef = np.zeros((0, 6))
        self.cols = np.zeros((0, 6), np.int64)
        self.rhs = np.zeros(0)
        self.chosen = np.zeros(0, bool)
        self.basis: tuple[list, dict[int, object]] | None = None  # the last LP's, resumed by the next

    def extend(self, parts: tuple[list[FloatArray], list[IntArray], list[FloatArray]], chosen: bool = False) -> None:
        coef, cols, rhs = (np.concatenate(p) for p in parts)
        self.coef = np.concatenate([self.coef, coef])
        self.cols = np.concatenate([self.cols, cols])
        self.rhs = np.concatenate([self.rhs, rhs])
        self.chosen = np.concatenate([self.chosen, np.full(rhs.size, chosen)])

    def residual(self, x: FloatArray) -> FloatArray:
        return np.einsum("kj,kj->k", self.coef, x[self.cols]) - self.rhs


def _solve_lp(layout: _Layout, rows: _Rows, objective: FloatArray, v: FloatArray) -> FloatArray | None:
    """The LP's scaled solution (size,) with every row, or None when HiGHS finds no optimum.

    Rows are added lazily: the LP of the chosen rows is solved, every row is evaluated at its
    solution and the broken ones join, until none is broken (most rows never bind)."""
    import scipy.sparse as sparse  # here: only the jerk-limited fit needs it (0.25 s to import)

    n = layout.size
    lo = np.full(n, -highspy.kHighsInf)
    hi = np.full(n, highspy.kHighsInf)
    lo[layout.V] = 0.0
    hi[layout.V] = v / layout.scale[layout.V]
    basis = rows.basis
    for _ in range(100):
        idx = np.flatnonzero(rows.chosen)
        m = idx.size
        a = sparse.coo_matrix((rows.coef[idx].reshape(-1), (np.repeat(np.arange(m), 6), rows.cols[idx].reshape(-1))),
                              shape=(m, n)).tocsc()
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("primal_feasibility_tolerance", 1e-9)
        h.passModel(n, m, a.nnz, 1, 1, 0.0, objective, lo, hi, np.full(m, -highspy.kHighsInf), rows.rhs[idx],
                    a.indptr[:-1].astype(np.int32), a.indices.astype(np.int32), a.data, np.zeros(n, np.int32))
        if basis is not None:  # resume: the last basis, the new rows basic
            start = highspy.HighsBasis()
            start.col_status = basis[0]
            start.row_status = [basis[1].get(k, _BASIC) for k in idx.tolist()]
            h.setBasis(start)
        h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            # the dual simplex can stall on these badly scaled rows; the interior point method not
            h.clearSolver()
            h.setOptionValue("solver", "ipm")
            h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        got = h.getBasis()
        basis = rows.basis = (got.col_status, {k: st for k, st in zip(idx.tolist(), got.row_status) if st != _BASIC})
        x = np.asarray(h.getSolution().col_value)
        residual = rows.residual(x)
        broken = (residual > 1e-9) & ~rows.chosen
        if not broken.any():
            return x
        # with the broken rows, those nearly binding (they would break next)
        rows.chosen |= broken | (residual > -NEAR)
    return None


def _objective(layout: _Layout, samples: _Samples) -> FloatArray:
    """Minus the time's gradient over the row samples (maximise the weighted P), scaled."""
    p, _, _ = _derivative_rows(layout, samples.part, samples.sigma)
    weight = samples.ds * np.maximum(samples.v, 1e-300 + 1e-12 * samples.v.max()) ** -1.5
    grad = np.zeros(layout.size)
    np.add.at(grad, layout.columns(samples.part).reshape(-1), (-weight[:, None] * p).reshape(-1))
    return grad / np.max(np.abs(grad))


def part_coefficients(layout: _Layout, x: FloatArray) -> FloatArray:
    """Monomial coefficients (N, 6) of every interval's P(sigma) from the scaled solution."""
    interval = np.arange(layout.n)
    local = x[layout.columns(interval)] * layout.multipliers(interval)
    return local @ _SHAPES


def _utilisation(machine: Machine, second: LimitTerms, third: ThirdOrderTerms, P: FloatArray, u: FloatArray,
                 w: FloatArray) -> FloatArray:
    """Largest utilisation (K,) of every limit, second and third order, at the samples."""
    parts = second.utilisation(machine, P, u)
    out = parts.pop("tool_feed").copy()
    for value in parts.values():
        np.maximum(out, value.max(axis=1), out=out)
    if third.limit.size:
        np.maximum(out, third.utilisation(P, u, w).max(axis=1), out=out)
    return out


def fit_c1(s: FloatArray, v: FloatArray, forced: NDArray[np.bool_], problem: C1Problem, util_tol: float = 1e-6,
           min_length: float = MIN_PART_LENGTH, jobs: int = 1) -> tuple[IntArray, FloatArray, float]:
    """The LP fit of the module notes on the grid ``s`` (N+1,) of the optimum ``v`` (N+1,).

    Parts join at the nodes of :func:`part_nodes` (``forced`` (N+1,): nodes that must be
    joins). Returns those nodes (P+1,), the coefficients (P, 6) of every part's P(sigma) and
    the largest utilisation on the final check.

    The stretches between stops are separate LPs, fitted on ``jobs`` worker processes (0: every
    core) when the path has more than ``PARALLEL_NODES`` nodes: at a stop P = 0 and its in- and
    out-slopes are unknowns of their own, so no row and no term of the objective couples the
    two sides (the LP is the sum of theirs). Each one is smaller, so its simplex is faster.
    """
    nodes = part_nodes(s, v, forced, min_length)
    stops = np.flatnonzero(v[nodes[1:-1]] == 0.0) + 1  # positions in ``nodes``
    bounds = np.concatenate([[0], stops, [nodes.size - 1]])

    def stretch(k: int) -> tuple[FloatArray, float]:
        local = nodes[bounds[k]: bounds[k + 1] + 1]
        a, b = int(local[0]), int(local[-1])
        shifted = C1Problem(problem.machine, lambda x, interval: problem.limits(x, interval + a),
                            lambda x, interval: problem.third(x, interval + a))
        return _fit_stretch(s[a:b + 1], v[a:b + 1], local - a, shifted, util_tol, (a == 0, b == s.size - 1))

    count = bounds.size - 1
    workers = (jobs or available_cores()) if nodes.size > PARALLEL_NODES else 1
    results = dict(fork_map(stretch, count, workers))
    coef = np.concatenate([results[k][0] for k in range(count)])
    return nodes, coef, max(results[k][1] for k in range(count))


#: Nodes above which the stretches between stops are fitted on several cores.
PARALLEL_NODES = 2000


def _fit_stretch(s: FloatArray, v: FloatArray, nodes: IntArray, problem: C1Problem, util_tol: float,
                 path_ends: tuple[bool, bool]) -> tuple[FloatArray, float]:
    """:func:`fit_c1` on one stretch (``nodes`` (P+1,) its part nodes, stops at most at its
    ends; ``path_ends``: which of its ends are the path's): the coefficients (P, 6) and the
    largest utilisation of the final check."""
    S, V = s[nodes], v[nodes]
    layout = _Layout(S, V)
    first_interval, last_interval = nodes[:-1], nodes[1:] - 1
    samples = _samples(s, v, nodes, ROW_SAMPLES, "nodes")
    rows = _Rows()
    sampled = _sample_rows(problem, layout, samples)
    rows.extend((sampled[0][:2], sampled[1][:2], sampled[2][:2]), chosen=True)  # P <= v, P >= MIN_FRACTION v
    rows.extend((sampled[0][2:], sampled[1][2:], sampled[2][2:]))
    rows.extend(_rest_rows(problem, layout, S, first_interval, last_interval, path_ends), chosen=True)
    objective = _objective(layout, samples)
    checks = _samples(s, v, nodes, CHECK_SAMPLES, "mid")
    second, third = problem.limits(checks.s, checks.grid_interval), problem.third(checks.s, checks.grid_interval)
    worst = np.inf
    for _ in range(MAX_ROUNDS):
        x = _solve_lp(layout, rows, objective, V)
        if x is None:
            raise FeedProfileError("no piecewise quintic with continuous acceleration keeps every limit "
                                   "(the fit's LP is infeasible)")
        coef = part_coefficients(layout, x)
        L = layout.h[checks.part]
        d1 = polyder_sigma(coef)
        P = polyval_sigma(coef[checks.part], checks.sigma)
        u = polyval_sigma(d1[checks.part], checks.sigma) / (2.0 * L)
        w = polyval_sigma(polyder_sigma(d1)[checks.part], checks.sigma) / (2.0 * L * L)
        util = _utilisation(problem.machine, second, third, P, u, w)
        # Horner's rounding near a part's end, where P is a small difference of its coefficients
        rounding = 64.0 * np.finfo(float).eps * np.abs(coef).sum(axis=1)[checks.part]
        faster = P > checks.v * (1.0 + FASTER_RTOL) + rounding
        bad = (util > 1.0 + util_tol) | faster
        worst = float(np.max(util))
        if not np.any(bad):
            return coef, worst
        # every check point with a breach becomes a row sample
        rows.extend(_sample_rows(problem, layout, checks.take(np.flatnonzero(bad))), chosen=True)
    raise FeedProfileError(f"the fit with continuous acceleration still breaks a limit by {worst - 1.0:.3g} "
                           f"after {MAX_ROUNDS} rounds")


__all__ = ["C1Problem", "fit_c1", "part_coefficients", "REST_STEP_TIME"]
