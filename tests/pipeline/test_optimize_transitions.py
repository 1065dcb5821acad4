"""Block transitions of whole programs: feed changes, corners, stops."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.nc import interpret
from contourfeed.planning.optimize import optimize_program

from .helpers import frictionless_cartesian, x_acceleration_limit


@pytest.fixture(scope="module")
def machine():  # noqa: ANN201
    return frictionless_cartesian()


def _sd_at(result, s: float) -> np.ndarray:  # noqa: ANN001
    """sd at every grid point with global s == s (joins appear once)."""
    return result.profile.sd[np.isclose(result.grid.s, s, rtol=0, atol=1e-12)]


@pytest.mark.parametrize("first, second", [(600.0, 1200.0), (1200.0, 600.0)])
def test_feed_change_holds_the_lower_feed_without_a_step(machine, first: float, second: float) -> None:  # noqa: ANN001
    text = f"G21 G90 G64\nG1 X0 F{first}\nG1 X20\nG1 X40 F{second}\nM2\n"
    result = optimize_program(interpret(text, filename="feeds.ngc"), machine).raise_for_status()
    s, sd = result.grid.s, result.profile.sd
    join = 0.020
    low, high = min(first, second) / 60e3, max(first, second) / 60e3
    assert _sd_at(result, join) == pytest.approx(low, rel=1e-12)
    before, after = s <= join, s >= join
    feed_of = np.where(before, first / 60e3, second / 60e3)
    assert np.all(sd <= np.where(np.isclose(s, join), low, feed_of) * (1 + 1e-12))
    assert np.max(sd) == pytest.approx(high, rel=1e-12)
    # No step: sd^2 changes at most by 2 a ds between neighbours (constant acceleration bound).
    a = x_acceleration_limit(machine)
    dv = np.abs(np.diff(sd**2)) / (2 * np.diff(s))
    assert np.max(dv) <= a * (1 + 1e-9)
    assert np.all(sd[after & (s < 0.035)] >= low * (1 - 1e-12))


def test_exact_stop_gives_zero_feed_at_the_corner(machine) -> None:  # noqa: ANN001
    text = "G21 G90 G61.1\nG1 X0 Y0 F6000\nG1 X20\nG1 Y20\nM2\n"
    result = optimize_program(interpret(text, filename="g611.ngc"), machine).raise_for_status()
    assert _sd_at(result, 0.020) == pytest.approx([0.0], abs=0.0)
    assert [c.reason for c in result.corners] == ["G61.1"]
    assert result.corners[0].line_before == 3 and result.corners[0].line_after == 4
    assert np.max(result.profile.sd) == pytest.approx(0.1, rel=1e-12)


def test_corner_feed_bounds_the_corner(machine) -> None:  # noqa: ANN001
    text = "G21 G90 G61\nG1 X0 Y0 F6000\nG1 X20\nG1 Y20\nM2\n"
    result = optimize_program(interpret(text, filename="g61.ngc"), machine, corner_feed=0.02).raise_for_status()
    assert _sd_at(result, 0.020) == pytest.approx([0.02], rel=1e-12)


def test_blending_removes_the_stop_and_exact_stop_restores_it(machine) -> None:  # noqa: ANN001
    # A generous tolerance at a high feed: the smoothing block is faster than the stop.
    text = "G21 G90 G64 P1\nG1 X0 Y0 F24000\nG1 X100\nG1 Y100\nM2\n"
    program = interpret(text, filename="g64.ngc")
    blended = optimize_program(program, machine).raise_for_status()
    stopped = optimize_program(program, machine, exact_stop=True).raise_for_status()
    assert [seg.kind for seg in blended.path.segments] == ["line", "blend", "line"]
    assert np.all(blended.profile.sd[1:-1] > 0)
    assert _sd_at(stopped, 0.100) == pytest.approx([0.0], abs=0.0)
    assert blended.duration < stopped.duration


@pytest.mark.parametrize("event", ["G4 P0.25", "M0", "M5", "M3 S1000", "M6 T2", "M1"])
def test_events_that_stop_motion_give_zero_feed(machine, event: str) -> None:  # noqa: ANN001
    text = f"G21 G90 G64 P0.1\nG1 X0 F6000\nG1 X20\n{event}\nG1 X40\nM2\n"
    result = optimize_program(interpret(text, filename="event.ngc"), machine).raise_for_status()
    assert _sd_at(result, 0.020) == pytest.approx([0.0], abs=0.0)
    assert result.corners[0].line_before == 3


def test_no_event_no_stop(machine) -> None:  # noqa: ANN001
    text = "G21 G90 G64 P0.1\nG1 X0 F6000\nG1 X20\nG1 X40\nM2\n"
    result = optimize_program(interpret(text, filename="plain.ngc"), machine).raise_for_status()
    assert _sd_at(result, 0.020) == pytest.approx([0.1], rel=1e-12)
    assert result.corners == ()


def test_rapids_stop_at_their_ends_and_run_faster_than_feed(machine) -> None:  # noqa: ANN001
    text = "G21 G90\nG1 X0 Y0 F600\nG1 X20\nG0 X200\nG1 X220\nM2\n"
    result = optimize_program(interpret(text, filename="rapid.ngc"), machine).raise_for_status()
    for s in (0.020, 0.200):
        assert _sd_at(result, s) == pytest.approx([0.0], abs=0.0)
    inside = (result.grid.s > 0.02) & (result.grid.s < 0.2)
    # As fast as the machine allows: the X drive's speed limit (0.5 m/s) binds on the rapid.
    assert np.max(result.profile.sd[inside]) == pytest.approx(machine.limits.speed[0], rel=1e-12)


def test_rotary_only_block_reads_its_feed_in_degrees_per_minute() -> None:
    # F300 on a move of A alone: 300 deg/min = 5 deg/s (LinuxCNC's rule), s in rad.
    text = "G21 G90\nG1 X0 F300\nG1 A10\nG1 X10\nM2\n"
    result = optimize_program(interpret(text, filename="rot.ngc"), "hexaglide").raise_for_status()
    rotary = result.grid.s <= result.path.offsets[1]
    assert np.max(result.profile.sd[rotary]) == pytest.approx(np.radians(5.0), rel=1e-12)
    assert [c.reason for c in result.corners] == ["rotary"]
    assert _sd_at(result, result.path.offsets[1]) == pytest.approx([0.0], abs=0.0)
