"""Where the optimum breaks a limit between its grid points, and the points that refine it there.

The solver keeps every limit at the grid points. Inside an interval the squared feed is linear
and the path acceleration constant, but the path dynamics are not: where they change fast
(tight smoothing blocks, near singular poses) the optimum can exceed a limit between two
points, and the fit, which never runs faster than the optimum, then fails verification there.
:func:`between_grid_excess` evaluates the optimum with the exact model at a few samples inside
every interval (:class:`~contourfeed.output.limits_check.LimitChecker`) and returns the
points that split each interval above the threshold into four equal ones (so that a deep
refinement needs half the rounds of halving): adding them to the grid
(:func:`contourfeed.planning.optimize.optimize_prepared`, ``extra_grid_points``) refines only
there, instead of halving the spacing of the whole grid.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.output.limits_check import inside_utilisation
from contourfeed.planning.optimize import OptimizationResult

FloatArray = NDArray[np.float64]

#: Samples per interval of the check (at the fractions (i + 1/2) / SAMPLES of its width).
SAMPLES = 3

#: Where an interval above the threshold is split (fractions of its width).
_SPLIT = np.array([0.25, 0.5, 0.75])

#: Largest between-grid utilisation the optimum keeps without refinement: half of the
#: verification's margin of 1e-3, the other half left to the fit.
THRESHOLD = 1.0005


def between_grid_excess(result: OptimizationResult, *, threshold: float = THRESHOLD,
                        samples: int = SAMPLES) -> FloatArray:
    """Points (global s, m) at 1/4, 1/2 and 3/4 of the grid intervals where the optimum exceeds
    ``threshold``.

    Parameters
    ----------
    result : OptimizationResult
        A successful optimisation.
    threshold : float
        Largest allowed utilisation inside an interval.
    samples : int
        Samples per interval.

    Returns
    -------
    ndarray (P,)
        Sorted; empty when the optimum keeps every limit between its points.
    """
    return RefinementRounds(threshold=threshold, samples=samples).excess(result)


class RefinementRounds:
    """:func:`between_grid_excess` over the rounds of a local refinement.

    Each round solves the refined grid again, but the optimum changes only near the points
    added (and where that change propagates): an interval with the same end points, segment
    and squared feed at both ends as in the round before has the same utilisation inside (it
    depends on nothing else), so only the other intervals are evaluated.
    """

    def __init__(self, *, threshold: float = THRESHOLD, samples: int = SAMPLES) -> None:
        self.threshold = threshold
        self.frac = (np.arange(samples) + 0.5) / samples
        self._last: tuple[FloatArray, NDArray[np.int64], FloatArray, FloatArray] | None = None
        #: Intervals evaluated in the last round (for the benchmarks' accounts).
        self.evaluated = 0

    def excess(self, result: OptimizationResult) -> FloatArray:
        """The points of :func:`between_grid_excess` for this round's optimum."""
        grid = result.grid
        s = grid.s
        v = np.asarray(result.profile.sd, dtype=float) ** 2
        h = np.diff(s)
        u = np.diff(v) / (2.0 * h)
        n = h.size
        worst = np.empty(n)
        todo = np.arange(n)
        if self._last is not None:
            same, earlier = self._unchanged(s, grid.segment, v)
            worst[same] = self._last[3][earlier]
            fresh = np.ones(n, dtype=bool)
            fresh[same] = False
            todo = np.flatnonzero(fresh)
        if todo.size:
            worst[todo] = inside_utilisation(result.machine, result.path, grid, self.frac, v, u,
                                             source=result.program.source, intervals=todo).max(axis=1)
        self.evaluated = int(todo.size)
        self._last = (s, np.asarray(grid.segment, dtype=np.int64), v, worst)
        bad = np.flatnonzero(worst > self.threshold)
        return np.sort((s[bad, None] + h[bad, None] * _SPLIT[None, :]).ravel())

    def _unchanged(self, s: FloatArray, segment: NDArray[np.int64],
                   v: FloatArray) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Intervals (and their index in the last round) equal to one of the last round's."""
        assert self._last is not None
        s0, seg0, v0, _ = self._last
        n0 = s0.size - 1
        k = np.arange(s.size - 1)
        found = np.zeros(k.size, dtype=bool)
        earlier = np.zeros(k.size, dtype=np.int64)
        start = np.searchsorted(s0, s[:-1], side="left")
        for offset in (0, 1):  # a repeated grid point (a join) starts two intervals
            j = start + offset
            ok = ~found & (j < n0)
            jj = np.minimum(j, max(n0 - 1, 0))
            ok &= (s0[jj] == s[:-1]) & (s0[jj + 1] == s[1:]) & (seg0[jj] == segment)
            ok &= (v0[jj] == v[:-1]) & (v0[jj + 1] == v[1:])
            earlier[ok] = jj[ok]
            found |= ok
        return k[found], earlier[found]
