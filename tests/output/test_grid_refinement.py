"""Local grid refinement: points added where the optimum breaks a limit between its grid points.

The reference is an independent dense check of the optimum (40 samples per interval of the
exact model) against the verification's tolerance; the grid insertion is checked exactly.
"""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from contourfeed.execution.verify import TOLERANCE
from contourfeed.output.emit import MAX_LOCAL_REFINEMENTS, optimize_and_emit
from contourfeed.output.grid_refinement import THRESHOLD, between_grid_excess
from contourfeed.output.limits_check import LimitChecker
from contourfeed.path.grid import Grid, insert_points
from contourfeed.planning.optimize import optimize_prepared, prepare_path

PAPER = str(resources.files("contourfeed") / "data" / "paper_path.ngc")

#: A coarse grid on which the paper example's optimum exceeds a force limit between points.
COARSE = 0.01


def dense_utilisation(result, samples: int = 40) -> float:  # noqa: ANN001
    """Largest utilisation of the optimum at ``samples`` points inside every interval."""
    checker = LimitChecker(result.machine, result.path, result.grid, samples_per_interval=samples)
    s, v = result.grid.s, result.profile.sd ** 2
    h, dv = np.diff(s), np.diff(v)
    n = h.size
    k, f = np.repeat(np.arange(n), samples), np.tile((np.arange(samples) + 0.5) / samples, n)
    return float(checker(s[k] + h[k] * f, v[k] + dv[k] * f, (dv / (2 * h))[k]).max())


def test_insert_points() -> None:
    grid = Grid(s=np.array([0.0, 1.0, 2.0, 3.0]), segment=np.array([0, 0, 1]), segment_start=np.array([0, 2, 3]))
    refined = insert_points(grid, np.array([2.5, 0.5, 1.0, 5.0, 0.25, -1.0, 0.5]))
    np.testing.assert_array_equal(refined.s, [0.0, 0.25, 0.5, 1.0, 2.0, 2.5, 3.0])
    np.testing.assert_array_equal(refined.segment, [0, 0, 0, 0, 1, 1])
    np.testing.assert_array_equal(refined.segment_start, [0, 4, 6])
    assert insert_points(grid, np.array([1.0, 7.0])) is grid


@pytest.fixture(scope="module")
def paper_path():  # noqa: ANN201
    return prepare_path(PAPER, "hexaglide")


def test_refinement_removes_the_excess_between_points(paper_path) -> None:  # noqa: ANN001
    coarse = optimize_prepared(paper_path, grid_spacing=COARSE)
    assert dense_utilisation(coarse) > TOLERANCE  # the case this is about
    extra = np.zeros(0)
    for _ in range(MAX_LOCAL_REFINEMENTS):
        result = optimize_prepared(paper_path, grid_spacing=COARSE, extra_grid_points=extra)
        more = between_grid_excess(result)
        if more.size == 0:
            break
        extra = np.concatenate([extra, more])
    assert more.size == 0
    assert 0 < extra.size < 30  # a handful of points, not a finer grid
    assert result.grid.s.size == coarse.grid.s.size + extra.size
    assert dense_utilisation(result) <= 0.5 * (THRESHOLD + TOLERANCE)
    # the points change the optimum only next to them
    assert abs(result.duration - coarse.duration) <= 1e-4 * coarse.duration


def test_emit_on_a_coarse_grid_needs_no_halving(tmp_path) -> None:  # noqa: ANN001
    emitted = optimize_and_emit(PAPER, tmp_path / "out.ngc", "hexaglide", grid_spacing=COARSE)
    assert emitted.verification.ok
    assert emitted.refinements == 0
    assert emitted.report()["grid_points_added_between"] == emitted.local_points > 0
    assert emitted.result.grid.s.size > optimize_prepared(prepare_path(PAPER, "hexaglide"),
                                                          grid_spacing=COARSE).grid.s.size


def test_inside_utilisation_in_blocks_is_the_checkers(paper_path, monkeypatch) -> None:  # noqa: ANN001
    """The between-grid check evaluates the dynamics block by block, without grid-point terms:
    the same utilisations as the limit checker at the same points, to the last bit."""
    from contourfeed.output import limits_check

    result = optimize_prepared(paper_path, grid_spacing=COARSE)
    monkeypatch.setattr(limits_check, "INSIDE_BLOCK", 7)
    s, v = result.grid.s, result.profile.sd ** 2
    h, dv = np.diff(s), np.diff(v)
    frac = np.array([0.1, 0.5, 0.8])
    got = limits_check.inside_utilisation(result.machine, result.path, result.grid, frac, v, dv / (2 * h))
    n = h.size
    k, f = np.repeat(np.arange(n), frac.size), np.tile(frac, n)
    checker = LimitChecker(result.machine, result.path, result.grid)
    want = checker(s[k] + h[k] * f, v[k] + dv[k] * f, (dv / (2 * h))[k]).reshape(n, frac.size)
    assert np.array_equal(got, want)
    assert got.max() > TOLERANCE  # a case with an excess between points


def test_inside_utilisation_on_a_subset_is_its_rows(paper_path, monkeypatch) -> None:  # noqa: ANN001
    """``intervals=``: the rows of the whole grid's result, to the last bit (blocks of 5)."""
    from contourfeed.output import limits_check

    result = optimize_prepared(paper_path, grid_spacing=COARSE)
    monkeypatch.setattr(limits_check, "INSIDE_BLOCK", 5)
    s, v = result.grid.s, result.profile.sd ** 2
    u = np.diff(v) / (2 * np.diff(s))
    frac = np.array([0.2, 0.7])
    whole = limits_check.inside_utilisation(result.machine, result.path, result.grid, frac, v, u)
    some = np.random.default_rng(4).choice(s.size - 1, size=17, replace=False)
    got = limits_check.inside_utilisation(result.machine, result.path, result.grid, frac, v, u, intervals=some)
    assert np.array_equal(got, whole[some])


def test_refinement_rounds_reuse_only_unchanged_intervals(paper_path) -> None:  # noqa: ANN001
    """Round after round, the points of RefinementRounds (which evaluates only the intervals that
    changed) are those of the full check, and it evaluates fewer intervals than there are."""
    from contourfeed.output.grid_refinement import RefinementRounds

    rounds = RefinementRounds()
    extra = np.zeros(0)
    evaluated = []
    for _ in range(MAX_LOCAL_REFINEMENTS):
        result = optimize_prepared(paper_path, grid_spacing=COARSE, extra_grid_points=extra)
        more = rounds.excess(result)
        assert np.array_equal(more, between_grid_excess(result))
        evaluated.append((rounds.evaluated, result.grid.s.size - 1))
        if more.size == 0:
            break
        extra = np.concatenate([extra, more])
    assert len(evaluated) >= 2
    assert evaluated[0][0] == evaluated[0][1]  # the first round evaluates every interval
    assert all(done < total for done, total in evaluated[1:])
