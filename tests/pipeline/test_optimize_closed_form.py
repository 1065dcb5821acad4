"""Whole-program optimisation against closed-form results on a constant-capacity machine."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.nc import interpret
from contourfeed.planning.optimize import optimize_program

from .helpers import frictionless_cartesian, trapezoid_time, x_acceleration_limit


@pytest.fixture(scope="module")
def machine():  # noqa: ANN201
    return frictionless_cartesian()


@pytest.mark.parametrize("feed_mm_min", [6000.0, 18000.0])
def test_single_line_is_the_trapezoid(machine, feed_mm_min: float) -> None:  # noqa: ANN001
    a = x_acceleration_limit(machine)
    feed = feed_mm_min / 60e3
    ramp = feed**2 / (2 * a)  # m, acceleration distance
    length = 10 * ramp
    spacing = ramp / 5 * (1 + 1e-7)  # grid points on both switching points
    program = interpret(f"G21 G90 G1 X0 Y0 Z0 F{feed_mm_min}\nG1 X{length * 1e3:.12f}\nM2\n", filename="line.ngc")
    result = optimize_program(program, machine, grid_spacing=spacing).raise_for_status()
    expected = trapezoid_time(length, feed, a)
    assert result.duration == pytest.approx(expected, rel=1e-9)
    assert np.max(result.profile.sd) == pytest.approx(feed, rel=1e-12)


def test_short_line_is_the_triangle(machine) -> None:  # noqa: ANN001
    a = x_acceleration_limit(machine)
    length = 2e-3
    program = interpret(f"G21 G90 G1 X0 F30000\nG1 X{length * 1e3}\nM2\n", filename="short.ngc")
    result = optimize_program(program, machine).raise_for_status()
    # Two intervals at least; the peak is on the middle grid point.
    assert result.grid.n_intervals % 2 == 0
    assert result.duration == pytest.approx(2 * np.sqrt(length / a), rel=1e-9)


def test_block_durations_sum_to_the_total(machine) -> None:  # noqa: ANN001
    text = "G21 G90 G64 P0.05\nG1 X0 Y0 F3000\nG1 X20\nG1 Y15 F1200\nG4 P0.5\nG2 X30 Y25 R10\nG0 X0\nM2\n"
    result = optimize_program(interpret(text, filename="sum.ngc"), machine).raise_for_status()
    motion_time = sum(b.duration_s for b in result.block_durations if b.kind != "dwell")
    assert motion_time == pytest.approx(result.profile.duration, rel=1e-12)
    assert result.duration == pytest.approx(result.profile.duration + 0.5, rel=1e-12)
    assert [b.kind for b in result.block_durations] == ["line", "line", "line", "arc", "rapid", "dwell"]
    report = result.report()
    assert sum(b["duration_s"] for b in report["block_durations"]) == pytest.approx(report["duration_s"], rel=1e-12)
    assert report["feed_duration_s"] == pytest.approx(
        sum(b.duration_s for b in result.block_durations if b.kind in ("line", "arc")), rel=1e-12)


def test_actuator_acceleration_limit_binds_when_below_the_force_limit(machine) -> None:  # noqa: ANN001
    from dataclasses import replace

    a = 2.0  # m/s^2, below the X drive's force / moving mass
    assert x_acceleration_limit(machine) > 4 * a
    limited = replace(machine, limits=replace(machine.limits, acceleration=np.full(3, a)))
    feed = 0.2
    ramp = feed**2 / (2 * a)
    spacing = ramp / 4 * (1 + 1e-7)
    program = interpret(f"G21 G90 G1 X0 F{feed * 60e3}\nG1 X{8 * ramp * 1e3:.12f}\nM2\n", filename="acc.ngc")
    result = optimize_program(program, limited, grid_spacing=spacing).raise_for_status()
    assert result.duration == pytest.approx(trapezoid_time(8 * ramp, feed, a), rel=1e-9)


def test_low_feed_stops_are_resolved_by_the_refinement(machine) -> None:  # noqa: ANN001
    # F300 (5 mm/s): the acceleration distance is about 1 um, far below the 2 mm spacing; the
    # halving points next to both ends keep the error below finest / feed per end.
    a = x_acceleration_limit(machine)
    feed, length, finest = 5e-3, 0.02, 1e-6
    program = interpret("G21 G90 G1 X0 F300\nG1 X20\nM2\n", filename="slow.ngc")
    result = optimize_program(program, machine, finest_spacing=finest).raise_for_status()
    exact = trapezoid_time(length, feed, a)
    assert exact <= result.duration <= exact + 2 * finest / feed
    coarse = optimize_program(program, machine, finest_spacing=1e-3).raise_for_status()
    assert coarse.duration > exact + 0.1  # without the refinement: about 2 x 1 mm / feed too long
