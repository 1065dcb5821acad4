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
    grid = result.grid
    s = grid.s
    v = np.asarray(result.profile.sd, dtype=float) ** 2
    h = np.diff(s)
    u = np.diff(v) / (2.0 * h)
    frac = (np.arange(samples) + 0.5) / samples
    worst = inside_utilisation(result.machine, result.path, grid, frac, v, u,
                               source=result.program.source).max(axis=1)
    bad = np.flatnonzero(worst > threshold)
    return np.sort((s[bad, None] + h[bad, None] * _SPLIT[None, :]).ravel())
