"""Inputs the whole-pipeline fuzz found, each once a wrong result or a foreign error."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.errors import ResourceLimitError
from contourfeed.nc import interpret
from contourfeed.planning.optimize import MAX_GRID_POINTS, optimize_program


def test_reversal_inside_a_refined_micrometre_interval() -> None:
    # A 1 um block between stops: the refinement makes intervals of 5e-11 m, in which the
    # reversal point, clipped 1e-9 widths from the ends, rounded onto an end; the solver then
    # got a grid that does not increase ("error: grid s not increasing at index 43").
    text = ("G21 G90 G17 G64 F10.0000\nG1 X0.100000 Y0.000000\nG1 X0.000000 Y1.000000 Z0.000000\n"
            "G1 X0.000001\nG1 X0.000000 Y0.000000 Z0.000000\nG1 X0.000000 Y0.000000 Z0.000000\nM2\n")
    result = optimize_program(interpret(text), "cartesian")
    assert result.success
    assert np.all(np.diff(result.grid.s) > 0)
    assert np.isfinite(result.duration) and result.duration > 0


def test_grid_cap_counts_the_refinement_next_to_stops() -> None:
    # max_grid_points capped the base grid only: refinement next to the stops came on top
    # (51 points for a cap of 50).
    text = "G21 G90 G17 G61 F10\nG1 X0 Y0 Z0\nG1 X0 Y1 Z0\nG1 X14 Y0 Z0\nM2\n"
    result = optimize_program(interpret(text), "hexaglide", max_grid_points=50)
    assert result.success
    assert result.grid.s.size - result.grid.reversals <= 50


def test_grid_bound_is_a_clear_error() -> None:
    text = "G21 G90 G61 F1000\n" + "".join(f"G1 X{k % 2 * 10} Y{k}\n" for k in range(30)) + "M2\n"
    with pytest.raises(ResourceLimitError, match=r"grid: .* below|exceed the bound of 20"):
        optimize_program(interpret(text), "cartesian", max_grid_points=20)
    assert MAX_GRID_POINTS == 4_000_000
