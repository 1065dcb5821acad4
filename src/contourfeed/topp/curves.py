"""Step 1 of the paper: the boundary feed and the maximum-velocity curve.

Both are evaluated at both ends of every interval with that interval's own rows, shape (N, 2),
so that jumps at block joins and friction reversals (C0 discontinuities) are kept.

- boundary feed: the largest sd with sdd = 0 that meets every row (the paper's step 1);
- maximum-velocity curve: the largest sd at which *some* sdd meets every row at that point.

The pairwise elimination of sdd is compiled (:func:`contourfeed.topp.kernels.step_one_curves`):
in numpy it would need N x R x R temporaries.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.topp.constraints import ConstraintRows

FloatArray = NDArray[np.float64]


def step_one(rows: ConstraintRows) -> tuple[FloatArray, FloatArray]:
    """(boundary feed, maximum-velocity curve), each (N, 2) in m/s (finite: capped at
    sqrt of the largest float where no row bounds sd, so that sd^2 and unit conversions of
    the curves stay finite)."""
    from contourfeed.topp.kernels import step_one_curves

    bf, mvc = step_one_curves(rows.a, rows.b, rows.c, rows.d, rows.lower, rows.upper)
    big = np.sqrt(np.finfo(float).max)
    return np.minimum(bf, big), np.minimum(mvc, big)


def boundary_feed(rows: ConstraintRows) -> FloatArray:
    """The largest sd with sdd = 0 meeting every row, shape (N, 2) (0 where none does)."""
    return step_one(rows)[0]


def max_velocity_curve(rows: ConstraintRows) -> FloatArray:
    """The largest sd at which some sdd meets every row, shape (N, 2) (0 where none)."""
    return step_one(rows)[1]
