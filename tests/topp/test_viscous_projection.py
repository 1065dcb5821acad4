"""A recorded problem (physically proportioned rows with viscous terms, found by fuzzing)
whose projections onto v' were accepted to REL_TOL |v'|: at v ~ 2e6 (m/s)^2 on an interval
of 0.38 mm that gap broke a row a u + c sqrt(v') + d <= 859 by 8.7e-5 relative."""

from pathlib import Path

import numpy as np
from contourfeed.topp import BoundaryConditions, ConstraintRows, solve
from tests.robust.test_fuzz_stages import assert_rows_hold


def test_viscous_rows_hold_next_to_projection_bounds() -> None:
    data = np.load(Path(__file__).with_name("data") / "viscous_projection.npz")
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"],
                          names=("row0", "row1"))
    boundary = BoundaryConditions(sd_start=float(data["sd_start"]), sd_end=float(data["sd_end"]))
    result = solve(data["s"], rows, boundary)
    assert result.success
    assert_rows_hold(data["s"], rows, result.sdd, result.sd**2)


def test_viscous_unstructured_rows() -> None:
    """Found by a longer unstructured fuzz run: 20 intervals, one row with independent
    coefficients at every end and a viscous term.  The speeds at grid point 4 from which a
    step exists are two ranges, [0, 0.004] and [1832, 1897] (m/s)^2; the main passes took
    their hull, and the profile ran through the gap at v_4 = 0.818, breaking the row at the
    start of interval 4 by 0.40 of its magnitude.  Nothing bounds v_13 (every row there
    holds as v_13 grows): the problem is unbounded at grid point 13."""
    data = np.load(Path(__file__).with_name("data") / "viscous_unstructured.npz")
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"], names=("row0",))
    result = solve(data["s"], rows, BoundaryConditions())
    assert result.status == "infeasible" and "unbounded" in result.message
    assert result.location.index == 13


def test_viscous_unstructured_rows_bounded() -> None:
    """The same rows with sd <= 1e6 m/s at grid point 13: a profile that keeps every row,
    in the lower range at grid point 4."""
    data = np.load(Path(__file__).with_name("data") / "viscous_unstructured.npz")
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"], names=("row0",))
    result = solve(data["s"], rows, BoundaryConditions(sd_max={13: 1e6}))
    assert result.success
    assert_rows_hold(data["s"], rows, result.sdd, result.sd**2)
    assert result.sd[4] ** 2 <= 0.004
