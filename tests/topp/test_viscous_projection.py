"""A recorded problem (physically proportioned rows with viscous terms, found by fuzzing)
whose projections onto v' were accepted to REL_TOL |v'|: at v ~ 2e6 (m/s)^2 on an interval
of 0.38 mm that gap broke a row a u + c sqrt(v') + d <= 859 by 8.7e-5 relative."""

from pathlib import Path

import numpy as np
import pytest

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


@pytest.mark.xfail(strict=True, reason="solver: viscous row broken by 40 % on interval 4 (unstructured rows)")
def test_viscous_unstructured_rows() -> None:
    """Found by a longer unstructured fuzz run: 20 intervals, one row with independent
    coefficients at every end and a viscous term; the "optimal" profile breaks the row at the
    start of interval 4 by 0.40 of its magnitude (the greedy pass alike; no lattice defect)."""
    data = np.load(Path(__file__).with_name("data") / "viscous_unstructured.npz")
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"], names=("row0",))
    result = solve(data["s"], rows, BoundaryConditions())
    if result.success:
        assert_rows_hold(data["s"], rows, result.sdd, result.sd**2)
