"""Classical per-block profiles against closed-form durations and the projected limits."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.comparison.classical import block_limits, classical_profile
from contourfeed.conventional import ToolLimits
from contourfeed.planning.corner_policy import CornerPolicy, corner_bounds
from contourfeed.nc import interpret
from contourfeed.planning.program_path import build_program_path

NAN6 = np.full(6, np.nan)


def _limits(velocity: float, acceleration: float) -> ToolLimits:
    v = np.array([velocity] * 3 + [0.0] * 3)
    a = np.array([acceleration] * 3 + [0.0] * 3)
    return ToolLimits(v, a, "test", "XYZ", NAN6, NAN6, NAN6)


def _path(text: str):  # noqa: ANN202 - (Path, Program)
    program = interpret(text, filename="t.ngc")
    path = build_program_path(program, np.zeros(3), CornerPolicy(), workers=1)
    return path, program


LINE = "G21 G90 G64\nG1 X{x} Y{y} F{f}\nM2\n"


@pytest.mark.parametrize("shape", ["trapezoid", "sin2"])
@pytest.mark.parametrize("length_mm, feed_mm_min", [(200.0, 6000.0), (5.0, 60000.0)])
def test_single_line_rest_to_rest_closed_form(shape: str, length_mm: float, feed_mm_min: float) -> None:
    # A line along (3, 4)/5: per-axis limits V, A project to V/0.8 and A/0.8 along the path.
    path, program = _path(LINE.format(x=0.6 * length_mm, y=0.8 * length_mm, f=feed_mm_min))
    velocity, acceleration = 0.2, 1.5
    profile = classical_profile(path, _limits(velocity, acceleration), corner_bounds(path, program, CornerPolicy()), shape)
    feed = min(feed_mm_min / 60e3, velocity / 0.8)
    a = acceleration / 0.8
    length = length_mm * 1e-3
    assert profile.plan.feed_limit[0] == pytest.approx(feed, rel=1e-12)
    assert profile.plan.acceleration[0] == pytest.approx(a, rel=1e-12)
    if shape == "trapezoid":
        expected = length / feed + feed / a if length >= feed**2 / a else 2.0 * np.sqrt(length / a)
    else:
        # sin^2 ramp 0 -> v: time pi v / (2 a), distance v * time / 2
        ramp = lambda v: np.pi * v / (2.0 * a)  # noqa: E731
        if length >= feed * ramp(feed):
            expected = 2.0 * ramp(feed) + (length - feed * ramp(feed)) / feed
        else:
            peak = np.sqrt(2.0 * a * length / np.pi)
            expected = 2.0 * ramp(peak)
    # trapezoid: exact (degree-1 parts); sin^2: Hermite pieces of sd^2, 1e-4 (module docstring)
    assert profile.feed.duration() == pytest.approx(expected, rel=1e-12 if shape == "trapezoid" else 1e-4)


def test_sin2_peak_acceleration_is_the_tangential_limit() -> None:
    path, program = _path(LINE.format(x=300.0, y=0.0, f=6000.0))
    a = 2.0
    profile = classical_profile(path, _limits(0.5, a), corner_bounds(path, program, CornerPolicy()), "sin2")
    s = np.linspace(path.offsets[0], path.offsets[-1], 20001)
    _, slope = profile.feed.evaluate(s)
    assert np.max(np.abs(0.5 * slope)) == pytest.approx(a, rel=2e-3)
    assert np.max(np.abs(0.5 * slope)) <= a * (1.0 + 2e-3)


def test_arc_keeps_axis_acceleration_and_velocity() -> None:
    # Quarter circle of radius 50 mm: |x'_i sdd + x''_i sd^2| <= A_i for any |sdd| <= a, sd <= F.
    path, program = _path("G21 G90 G64\nG1 X50 Y0 F60000\nG3 X0 Y50 I-50 J0\nM2\n")
    limits = _limits(0.5, 2.0)
    feed, a = block_limits(path, limits)
    arc = 1
    s = np.linspace(path.offsets[arc], path.offsets[arc + 1], 4001)
    _, dx, ddx = path.evaluate(s, np.full(s.size, arc))
    worst = np.abs(dx[:, :3]) * a[arc] + np.abs(ddx[:, :3]) * feed[arc] ** 2
    assert worst.max() <= 2.0 * (1.0 + 1e-4)
    assert worst.max() >= 2.0 * (1.0 - 1e-3)  # the normal share is used up somewhere
    assert a[arc] == pytest.approx(0.5 * 2.0, rel=1e-9)  # half of the straight-line figure (|x'_i| <= 1)
    assert np.max(np.abs(dx[:, :3]) * feed[arc]) <= 0.5 * (1.0 + 1e-9)


def test_stops_where_the_policy_stops() -> None:
    # G61.1 stops at the corner; the classical profile is at rest there.
    path, program = _path("G21 G90 G61.1\nG1 X100 Y0 F6000\nG1 X100 Y100\nM2\n")
    profile = classical_profile(path, _limits(0.5, 2.0), corner_bounds(path, program, CornerPolicy()), "trapezoid")
    value, _ = profile.feed.evaluate(np.array([path.offsets[1]]))
    assert profile.plan.join_feed[1] == 0.0
    assert value[0] == pytest.approx(0.0, abs=1e-15)


def test_unprotected_axis_is_an_error() -> None:
    from contourfeed.errors import InfeasibleError

    path, program = _path("G21 G90 G64\nG1 X0 Y0 Z10 F600\nM2\n")
    limits = ToolLimits(np.array([0.5, 0.5, 0.0, 0, 0, 0]), np.array([1.0, 1.0, 0.0, 0, 0, 0]), "test", "XY",
                        NAN6, NAN6, NAN6)
    with pytest.raises(InfeasibleError, match="axis Z"):
        classical_profile(path, limits, corner_bounds(path, program, CornerPolicy()), "trapezoid", "t.ngc")
