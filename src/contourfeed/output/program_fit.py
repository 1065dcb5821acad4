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

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import FeedProfileError
from contourfeed.output.fit import FeedFit, FitOptions, fit_feed
from contourfeed.dynamics.intervals import interval_terms
from contourfeed.output.limits_check import LimitChecker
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
        return np.flatnonzero(self.part_segment == segment)

    def min_boundary_feed(self, s0: float, s1: float) -> float:
        """Smallest step-1 boundary feed (m/s) over the grid intervals that meet [s0, s1]."""
        s = self.result.grid.s
        k0 = min(max(int(s.searchsorted(s0, side="right")) - 1, 0), s.size - 2)
        k1 = min(max(int(s.searchsorted(s1, side="left")) - 1, k0), s.size - 2)
        return float(self.boundary_feed[k0 : k1 + 1].min())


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
    checker = LimitChecker(machine, path, grid, samples_per_interval=opts.samples_per_interval,
                           source=source, signs=signs)
    v = result.profile.sd ** 2
    bnd = np.empty(grid.s.size)
    bnd[:-1] = boundary_feed[:, 0]
    bnd[-1] = boundary_feed[-1, 1]
    bnd[1:-1] = np.minimum(bnd[1:-1], boundary_feed[:-1, 1])
    fit = fit_feed(grid.s, v, checker, boundary=np.minimum(bnd, 1e150) ** 2,
                   blocks=np.asarray(grid.segment_start, dtype=np.int64), options=opts, progress=progress)
    part_segment = np.array([-1 if p.block is None else p.block for p in fit.parts], dtype=np.int64)
    if np.any(part_segment < 0) or np.any(part_segment >= len(path)):
        raise FeedProfileError("a fitted part does not lie inside one path segment")
    return ProgramFeed(result=result, fit=fit, part_segment=part_segment, boundary_feed=boundary_feed,
                       checker=checker)
