"""Issue 13, acceptance 1: ``optimize PROG --jerk 500 --force-rate 300000 -o OUT`` on the paper's
example (G64) and on the same path under G61.1; ``verify OUT`` (limits from OUT's header) keeps
every utilisation within 1.001, steps included."""

from __future__ import annotations

import pytest

from contourfeed.execution.verify import TOLERANCE, verify_program
from contourfeed.output.emit import optimize_and_emit
from tests.conftest import REPO

PAPER = REPO / "examples" / "paper_path.ngc"


@pytest.mark.parametrize("mode, optimum, executed", [
    # recorded 2026-12-20 (optimum of the discretised problem, executed fitted output)
    ("G64", 0.7958, 0.8054),
    ("G61.1", 0.9505, 0.9627),
])
def test_the_output_keeps_jerk_force_rate_force_speed_and_feed(tmp_path, mode, optimum, executed) -> None:
    program = tmp_path / f"paper_{mode}.ngc"
    program.write_text(PAPER.read_text().replace("G64", mode))
    out = tmp_path / "out.ngc"
    emitted = optimize_and_emit(program, out, "hexaglide", jerk=500.0, force_rate=3e5)
    assert emitted.verification.ok
    text = out.read_text()
    assert "(CFJERK 500.0 500.0 500.0 inf inf inf)" in text and "(CFFORCERATE" in text
    check = verify_program(out, "hexaglide")  # the limits from the header
    peaks = check.max_utilization
    assert set(peaks) >= {"tool_feed", "actuator_speed", "actuator_force", "tool_jerk", "actuator_force_rate"}
    assert max(peaks.values()) <= TOLERANCE
    assert peaks["tool_jerk"] >= 0.99  # the jerk limit is what binds
    assert emitted.result.duration == pytest.approx(optimum, abs=2e-4)
    assert check.duration_s == pytest.approx(executed, abs=2e-3)
    assert check.duration_s >= emitted.result.duration  # never faster than the optimum


def test_a_cam_raster_under_a_jerk_limit_is_verified(tmp_path) -> None:
    """A CAM raster (benchmarks/cam_end_to_end.py, 300 passes' worth: 1 076 lines of 0.1-0.5 mm
    G1 blocks under G64 P0.01) whose blends meet where they use up a line. Before the junction
    tangent was written (tests/output/test_blend_junctions.py) the rebuilt blends broke the jerk
    limit by 34 % (tool jerk 1.3360); now every utilisation is within 1.001, jerk binding."""
    from benchmarks.cam_end_to_end import raster_program

    program = tmp_path / "raster.ngc"
    program.write_text(raster_program(300))
    out = tmp_path / "out.ngc"
    emitted = optimize_and_emit(program, out, "hexaglide", jerk=500.0)
    kinds = [seg.kind for seg in emitted.result.path.segments]
    assert sum(a == b == "blend" for a, b in zip(kinds, kinds[1:])) >= 10
    peaks = verify_program(out, "hexaglide").max_utilization
    assert max(peaks.values()) <= TOLERANCE
    assert peaks["tool_jerk"] >= 0.99
