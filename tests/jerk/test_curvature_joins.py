"""Curvature jumps under third-order limits: transitions under G64, stops under G61 and G61.1."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.nc import interpret
from contourfeed.path import DEFAULT_BLEND_TOLERANCE, build_path, classify_joins, smooth_corners
from contourfeed.path.corners import blend_deviation
from contourfeed.planning.optimize import optimize_program
from tests.conftest import REPO

PAPER = REPO / "examples" / "paper_path.ngc"
ORIGIN = np.array([0.0, 0.0, -1.0])


def _paper(mode: str) -> str:
    return PAPER.read_text().replace("G64", mode)


def test_transitions_make_the_path_curvature_continuous_within_the_tolerance() -> None:
    path = build_path(interpret(_paper("G64")), ORIGIN)
    kinds = [j.kind for j in classify_joins(path)]
    assert kinds.count("c2") == 2  # line -> arc -> line, tangent, the curvature jumps by 10 1/m
    smooth = smooth_corners(path, DEFAULT_BLEND_TOLERANCE, smooth_curvature_jumps=True)
    assert [j.kind for j in classify_joins(smooth)] == ["corner"] + ["smooth"] * 4  # the rapid's end stays
    transitions = [i for i, seg in enumerate(smooth.segments) if seg.info.transition]
    assert len(transitions) == 2
    for i in transitions:
        blend, before, after = smooth.segments[i], smooth.segments[i - 1], smooth.segments[i + 1]
        d = blend.trim[0]
        # the exact deviation from the programmed line and arc it replaces (both trimmed by d)
        original = build_path(interpret(_paper("G64")), ORIGIN).segments
        k = [j for j in range(len(original)) if original[j].line == before.line][0]
        assert blend_deviation(blend, original[k], original[k].length - d, original[k + 1], d) \
            <= DEFAULT_BLEND_TOLERANCE
        # G2 at both ends: the curvature vectors meet (1e-9 of the arc's 10 1/m)
        assert np.allclose(before.evaluate(np.array([before.length]))[2][0],
                           blend.evaluate(np.array([0.0]))[2][0], atol=1e-8)
        assert np.allclose(blend.evaluate(np.array([blend.length]))[2][0],
                           after.evaluate(np.array([0.0]))[2][0], atol=1e-8)
    # without the flag nothing changes
    assert smooth_corners(path, DEFAULT_BLEND_TOLERANCE).segments == path.segments


@pytest.fixture(scope="module")
def results():
    out = {}
    for mode in ("G64", "G61", "G61.1"):
        out[mode] = optimize_program(interpret(_paper(mode)), "hexaglide", jerk=500.0, force_rate=3e5)
    return out


def test_g64_replaces_each_curvature_jump_by_a_reported_transition(results) -> None:
    result = results["G64"]
    joins = result.report()["third_order"]["curvature_joins"]
    assert [(t["line_before"], t["line_after"]) for t in joins["transitions"]] == [(4, 5), (5, 6)]
    assert joins["stops"] == []
    # sized by the tolerance at this low limit: about sqrt(24 r tol) = 6.9 mm long
    for t in joins["transitions"]:
        assert 5e-3 < t["s_end_m"] - t["s_start_m"] < 1.2e-2
    assert result.third_order["max_utilization"] <= 1.0 + 1e-9


@pytest.mark.parametrize("mode", ["G61", "G61.1"])
def test_exact_path_modes_stop_at_the_curvature_jumps(results, mode) -> None:
    result = results[mode]
    s = result.grid.s
    joins = [j for j in classify_joins(result.path) if j.kind == "c2"]
    assert len(joins) == 2 and not any(seg.info.transition for seg in result.path.segments)
    for join in joins:
        k = np.flatnonzero(s == join.s)
        assert k.size and np.all(result.profile.sd[k] == 0.0)
    stops = result.report()["third_order"]["curvature_joins"]["stops"]
    assert len(stops) == (2 if mode == "G61" else 0)  # G61.1 stops there as a block end anyway
    assert {c.reason for c in result.corners} >= ({"curvature jump"} if mode == "G61" else {"G61.1"})
    # the stops cost time against the transitions
    assert result.duration > results["G64"].duration


def test_without_limits_the_joins_are_kept() -> None:
    result = optimize_program(interpret(_paper("G61")), "hexaglide")
    assert result.third_order is None
    assert not any(c.reason == "curvature jump" for c in result.corners)
    assert sum(1 for j in classify_joins(result.path) if j.kind == "c2") == 2


def _arcspiral_tail(ncfiles) -> str:  # noqa: ANN001
    """The inner end of LinuxCNC's arcspiral.ngc (G20, F24, G64 without P): 56 arcs whose radius
    shrinks by 0.002 in per block; where a join is tangent within 0.02 mm the curvature jumps."""
    import re

    lines = (ncfiles / "arcspiral.ngc").read_text().splitlines()
    x, y = re.search(r"x(\S+)\s*y(\S+)", lines[878]).groups()
    return "\n".join(["g20 g64", "g0 z1", f"g0 x{x} y{y}", "g1 z-.1 f24", "g2 " + lines[879], *lines[880:935],
                      "m2", ""])


@pytest.mark.rs274
def test_a_transition_is_long_enough_for_the_written_digits(tmp_path, linuxcnc_ncfiles) -> None:  # noqa: ANN001
    """Sized for the jerk alone, these transitions were 58-82 nm long: rebuilt from the written
    arcs (their ends to 1e-10 in), their x''' moved by 60 e / L^3 and the output broke the jerk
    limit 46 times (18 times on the whole program). Now each trims at least transition_floor
    (5.4 um at F24) and the output is verified."""
    from contourfeed.execution.verify import TOLERANCE
    from contourfeed.output.emit import optimize_and_emit
    from contourfeed.path.corners import transition_floor

    program = tmp_path / "arcspiral_tail.ngc"
    program.write_text(_arcspiral_tail(linuxcnc_ncfiles))
    emitted = optimize_and_emit(program, tmp_path / "out.ngc", "hexaglide", jerk=500.0, force=True)
    transitions = emitted.result.curvature_joins()["transitions"]
    assert len(transitions) >= 3
    floor = transition_floor(24 * 0.0254 / 60, 500.0)
    assert floor == pytest.approx(5.4e-6, rel=0.02)
    assert all(t["s_end_m"] - t["s_start_m"] >= 2 * floor * (1 - 1e-9) for t in transitions)
    assert emitted.verification.ok and max(emitted.verification.max_utilization.values()) <= TOLERANCE


def test_a_transition_the_neighbours_cannot_hold_is_a_stop() -> None:
    """Where the shares of the neighbours allow less than transition_floor, the join is left
    as it is (the caller stops there): two arcs of 10 and 9.99 mm at 1 m/s."""
    from contourfeed.path.corners import transition_floor

    text = "G21 G90 G17 G64 P0.05\nG1 X0 Y10 F60000\nG2 X10 Y0 I0 J-10\nG2 X0.01 Y-9.99 I-9.99 J0\nM2\n"
    path = build_path(interpret(text), ORIGIN)
    assert [j.kind for j in classify_joins(path)][-1] == "c2"
    feed = 1.0  # m/s, the program's F60000 mm/min
    for jerk, expect in ((5e4, True), (1.0, False)):  # floors 0.12 mm and 4.2 mm, a quarter arc 3.9 mm
        floor = transition_floor(feed, jerk)
        smooth = smooth_corners(path, None, smooth_curvature_jumps=True, transition_jerk=jerk)
        made = [seg for seg in smooth.segments if seg.info.transition]
        assert bool(made) is expect, (jerk, floor)
