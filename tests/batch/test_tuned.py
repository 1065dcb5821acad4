"""The bisection of conventional_tool_tuned on a closed-form peak, and its result on the paper's example."""

from __future__ import annotations

import math

import pytest

from contourfeed.comparison.tuned import CLOSE, MAX_FACTOR, TARGET, tune_factor


@pytest.mark.parametrize("slope, offset", [(0.1, 0.2), (0.35, 0.0), (1.3, 0.0), (0.001, 0.5)])
def test_affine_peak(slope: float, offset: float) -> None:
    calls = []

    def peak(f: float) -> float:
        calls.append(f)
        return offset + slope * f

    t = tune_factor(peak)
    exact = min((TARGET - offset) / slope, MAX_FACTOR)
    assert t.factor <= exact * (1 + 1e-12)
    assert t.peak <= TARGET
    if exact < MAX_FACTOR:
        assert t.peak >= TARGET - CLOSE
        assert t.factor == pytest.approx(exact, rel=CLOSE / (slope * exact))
        assert t.rejected > t.factor
    assert t.candidates == len(calls) <= 48


def test_jump_and_infeasible_candidates() -> None:
    # a peak that jumps (another limit becomes active) and fails to solve beyond 7
    def peak(f: float) -> float:
        if f > 7.0:
            return math.inf
        return 0.1 * f if f < 5.0 else 0.9 + 0.01 * f

    t = tune_factor(peak)
    assert 4.99 < t.factor <= 7.0 and t.peak <= TARGET
    # nothing feasible except tiny boxes
    t = tune_factor(lambda f: 2.0 * f / 1e-3)
    assert t.factor <= 1e-3 / 2.0 * (1 + 1e-9) and t.peak <= TARGET


@pytest.mark.slow
def test_paper_example_tuned_box() -> None:
    from contourfeed.comparison import compare_program
    from tests.conftest import REPO

    comparison = compare_program(REPO / "examples" / "paper_path.ngc", "hexaglide",
                                 methods=("model_based", "conventional_tool", "conventional_tool_tuned"))
    tuned = comparison.methods["conventional_tool_tuned"]
    certified = comparison.methods["conventional_tool"]
    assert tuned.tuning is not None and tuned.tuning.factor > 1.0
    peak = max(tuned.max_utilization.values())
    assert 1.0 - 1e-3 <= peak <= 1.0, tuned.max_utilization  # one limit at 1.000, none above
    assert tuned.within_limits
    assert max(certified.max_utilization.values()) < peak
    # faster than the certified box, slower than the model-based feed: the gain is a lower bound
    assert comparison.methods["model_based"].duration < tuned.duration < certified.duration
    assert 1.0 < comparison.speedup("conventional_tool_tuned") < comparison.speedup("conventional_tool")
    # a larger factor was tried and broke a limit
    assert tuned.tuning.factor < tuned.tuning.rejected < 1e3
    table = comparison.table()
    assert "conventional_tool_tuned" in table and f"x{tuned.tuning.factor:.4f}" in table
    report = comparison.report()["methods"]["conventional_tool_tuned"]
    assert report["tuning"]["factor"] == tuned.tuning.factor
    assert report["model_based_speedup"] == pytest.approx(tuned.duration / comparison.methods["model_based"].duration)
