"""The optimised feed of a whole program as safe 5th-order polynomials (the NC interface).

:func:`fit_program_feed` takes an :class:`~contourfeed.planning.optimize.OptimizationResult` and fits
its squared feed by :func:`contourfeed.output.fit.fit_feed` with the limit check of the machine model
(:class:`contourfeed.output.limits_check.LimitChecker`), part boundaries at every segment join (so a
part never straddles a block or a smoothing block) and at the switching points the fit finds
itself. It also returns the step-1 boundary feed (the largest constant feed the machine can
hold, at both ends of every interval) from which the writers take the F words.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import FeedProfileError
from contourfeed.execution.feedpoly import PiecewiseFeed, part_duration
from contourfeed.output.c1_fit import C1Problem, fit_c1
from contourfeed.output.fit import FeedFit, FeedPart, FitOptions, _pin_end, fit_feed
from contourfeed.output.fit_grid import prepare_fit_grid
from contourfeed.dynamics.intervals import interval_terms
from contourfeed.output.limits_check import LimitChecker
from contourfeed.output.third_order_check import ThirdOrderChecker
from contourfeed.planning.optimize import OptimizationResult
from contourfeed.planning.rows import program_rows
from contourfeed.topp.constraints import coulomb_terms
from contourfeed.topp.curves import step_one

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ProgramFeed:
    """The fitted feed of a program.

    Attributes
    ----------
    result : OptimizationResult
        The optimisation it was fitted to.
    fit : FeedFit
        Parts (each inside one path segment), polynomials of the squared feed in (m/s)^2.
    part_segment : ndarray of int (K,)
        Path segment of every part.
    boundary_feed : ndarray (N, 2)
        Step-1 boundary feed (m/s) at both ends of every grid interval.
    checker : LimitChecker
        The limit check the fit used.
    """

    result: OptimizationResult
    fit: FeedFit
    part_segment: NDArray[np.int64]
    boundary_feed: FloatArray
    checker: LimitChecker

    def segment_parts(self, segment: int) -> NDArray[np.int64]:
        """Indices of the parts inside path segment ``segment`` (in path order)."""
        # parts are in path order, so their segments do not decrease: a range, found by bisection
        # (a scan per segment would make writing a long program quadratic)
        lo, hi = np.searchsorted(self.part_segment, [segment, segment + 1])
        return np.arange(lo, hi, dtype=np.int64)

    def min_boundary_feed(self, s0: float, s1: float) -> float:
        """Smallest step-1 boundary feed (m/s) over the grid intervals that meet [s0, s1]."""
        s = self.result.grid.s
        k0 = min(max(int(s.searchsorted(s0, side="right")) - 1, 0), s.size - 2)
        k1 = min(max(int(s.searchsorted(s1, side="left")) - 1, k0), s.size - 2)
        return float(self.boundary_feed[k0 : k1 + 1].min())

    @cached_property
    def _interval_min_feed(self) -> FloatArray:
        """The smaller boundary feed of both ends of every interval (N,)."""
        return self.boundary_feed.min(axis=1)

    def min_boundary_feeds(self, s0: FloatArray, s1: FloatArray) -> FloatArray:
        """:meth:`min_boundary_feed` of many ranges [s0_i, s1_i] (M,) at once."""
        s = self.result.grid.s
        s0, s1 = np.asarray(s0, dtype=float), np.asarray(s1, dtype=float)
        k0 = np.clip(s.searchsorted(s0, side="right") - 1, 0, s.size - 2)
        k1 = np.minimum(np.maximum(s.searchsorted(s1, side="left") - 1, k0), s.size - 2)
        if s0.size == 0:
            return np.empty(0)
        # min over row[k0 : k1 + 1] of every range by one reduceat (ranges of any width, no
        # (M, width) index array); the padding keeps k1 + 1 a valid index
        padded = np.append(self._interval_min_feed, np.inf)
        index = np.empty(2 * s0.size, dtype=np.int64)
        index[0::2], index[1::2] = k0, k1 + 1
        return np.minimum.reduceat(padded, index)[0::2]


def fit_program_feed(result: OptimizationResult, options: FitOptions | None = None, *,
                     progress: Callable[[float], None] | None = None) -> ProgramFeed:
    """Fit the optimal feed of ``result`` by polynomials that keep every limit of the model.

    Parameters
    ----------
    result : OptimizationResult
        A result with a feed that meets every limit (``result.success``: "optimal" or
        "feasible").
    options : FitOptions, optional
    progress : callable, optional
        ``progress(fraction)`` of the path fitted (see :func:`contourfeed.output.fit.fit_feed`).

    Returns
    -------
    ProgramFeed

    Raises
    ------
    InfeasibleError
        When ``result`` is infeasible.
    FeedProfileError
        When the optimum cannot be fitted.
    """
    result.raise_for_status()
    opts = options or FitOptions()
    machine, path, grid = result.machine, result.path, result.grid
    source = result.program.source
    terms = interval_terms(machine, path, grid, source=source)
    rows = program_rows(machine, terms, path.segment_feeds[grid.segment])
    boundary_feed, _ = step_one(rows)
    signs = np.sign(coulomb_terms(terms.dq, np.ones(len(machine.actuator_names)))[:, 0, :])
    del rows, terms
    # under third-order limits the C1 fit asks for samples anywhere: all of them at once; the
    # chunked fit loads its chunk's samples itself
    checker = LimitChecker(machine, path, grid, samples_per_interval=opts.samples_per_interval,
                           source=source, signs=signs, preload=result.third_order_limits is not None)
    v = result.profile.sd ** 2
    bnd = np.empty(grid.s.size)
    bnd[:-1] = boundary_feed[:, 0]
    bnd[-1] = boundary_feed[-1, 1]
    bnd[1:-1] = np.minimum(bnd[1:-1], boundary_feed[:-1, 1])
    if result.third_order_limits is not None:
        fit = _fit_continuous_acceleration(result, checker, v, opts)
    else:
        fit = fit_feed(grid.s, v, checker, boundary=np.minimum(bnd, 1e150) ** 2,
                       blocks=np.asarray(grid.segment_start, dtype=np.int64), options=opts, progress=progress)
    part_segment = np.array([-1 if p.block is None else p.block for p in fit.parts], dtype=np.int64)
    if np.any(part_segment < 0) or np.any(part_segment >= len(path)) or np.any(np.diff(part_segment) < 0):
        raise FeedProfileError("a fitted part does not lie inside one path segment")
    return ProgramFeed(result=result, fit=fit, part_segment=part_segment, boundary_feed=boundary_feed,
                       checker=checker)


def _fit_continuous_acceleration(result: OptimizationResult, checker: LimitChecker, v: FloatArray,
                                 options: FitOptions) -> FeedFit:
    """Under jerk or force-rate limits: parts joined with continuous acceleration, by the LP of
    :mod:`contourfeed.output.c1_fit` (parts join at every segment join and stop)."""
    machine, path, grid = result.machine, result.path, result.grid
    prepared, block_s = prepare_fit_grid(grid.s, v, None, np.asarray(grid.segment_start, dtype=np.int64),
                                         options.kink_tol, options.touch_tol, 0.0)
    s, vv = prepared.s, prepared.v
    rows = ThirdOrderChecker(machine, path, result.third_order_limits, result.program.source)
    h = np.diff(s)
    forced = np.zeros(s.size, bool)
    if block_s is not None:
        forced[np.searchsorted(s, block_s[(block_s >= s[0]) & (block_s <= s[-1])])] = True

    def original(interval: NDArray[np.int64]) -> NDArray[np.int64]:
        # the solver grid's interval of each fit grid interval (the fit merged repeated points)
        mid = s[interval] + 0.5 * h[interval]
        return np.clip(np.searchsorted(grid.s, mid, side="right") - 1, 0, grid.n_intervals - 1)

    def limit_terms(x: FloatArray, interval: NDArray[np.int64]):  # noqa: ANN202
        return checker.terms(x, original(interval))

    def third_terms(x: FloatArray, interval: NDArray[np.int64]):  # noqa: ANN202
        return rows.terms(x, grid.segment[original(interval)])

    nodes, coef, worst = fit_c1(s, vv, forced, C1Problem(machine, limit_terms, third_terms), options.util_tol,
                                jobs=options.jobs)
    S, V = s[nodes], vv[nodes]
    for i in range(coef.shape[0] - 1):
        coef[i] = _pin_end(coef[i], float(coef[i + 1, 0]))
    coef[-1] = _pin_end(coef[-1], float(V[-1]))
    interior = None if block_s is None else block_s[(block_s > s[0]) & (block_s < s[-1])]
    root = np.sqrt(vv)
    optimal = np.concatenate([[0.0], np.cumsum(2.0 * h / (root[:-1] + root[1:]))])
    parts = []
    for i in range(coef.shape[0]):
        c = coef[i].copy()
        c.flags.writeable = False
        length = float(S[i + 1] - S[i])
        block = None if interior is None else int(np.searchsorted(interior, S[i] + 0.5 * length, side="right"))
        parts.append(FeedPart(float(S[i]), float(S[i + 1]), c, block, part_duration(c, length),
                              float(optimal[nodes[i + 1]] - optimal[nodes[i]]), worst))
    feed = PiecewiseFeed(S.copy(), np.array([p.coefficients for p in parts]))
    return FeedFit(parts=tuple(parts), feed=feed, duration=float(sum(p.time for p in parts)),
                   duration_optimal=float(optimal[-1]), max_utilization=worst)
