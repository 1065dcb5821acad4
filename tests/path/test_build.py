"""Program -> Path: units, placement, feeds, zero-length blocks, joins and one-sided evaluation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfeed.errors import GeometryError
from contourfeed.nc.program import Event, Motion, PathControl, Program
from contourfeed.path.build import build_path

ORIGIN = (0.25, -0.1, 0.6)


def _program(*motions: Motion) -> Program:
    return Program("test.ngc", tuple(motions))


def square_with_arc(units: str = "mm", scale: float = 1.0) -> Program:
    k = scale
    return _program(
        Motion(1, "rapid", (0, 0, 5 * k, 0, 0, 0), (0, 0, 0, 0, 0, 0), None, units),
        Motion(2, "line", (0, 0, 0, 0, 0, 0), (10 * k, 0, 0, 0, 0, 0), 600.0, units),
        Motion(3, "arc", (10 * k, 0, 0, 0, 0, 0), (10 * k, 10 * k, 0, 0, 0, 90), 600.0, units,
               center=(10 * k, 5 * k, 0), normal=(0, 0, 1)),
        Motion(4, "line", (10 * k, 10 * k, 0, 0, 0, 90), (10 * k, 10 * k, 0, 0, 0, 90), 600.0, units),
        Event(5, "dwell", 1.0),
        Motion(6, "line", (10 * k, 10 * k, 0, 0, 0, 90), (10 * k, 10 * k, 0, 30, 0, 90), 360.0, units),
    )


def test_units_placement_and_feeds_mm() -> None:
    path = build_path(square_with_arc(), ORIGIN)
    assert [seg.kind for seg in path.segments] == ["rapid", "line", "arc", "line"]
    assert [(s.block, s.line, s.reason) for s in path.skipped] == [(3, 4, "zero length")]
    assert np.allclose(path.start_pose[0], [0.25, -0.1, 0.605, 0, 0, 0], atol=1e-15)
    assert np.allclose(path.end_pose[1, :3], [0.26, -0.1, 0.6], atol=1e-15)
    assert path.segments[0].feed is None
    assert path.segments[1].feed == pytest.approx(0.01)  # 600 mm/min
    arc = path.segments[2]
    assert arc.length == pytest.approx(math.pi * 0.005, rel=1e-14)
    assert np.allclose(path.end_pose[2], [0.26, -0.09, 0.6, 0, 0, math.pi / 2], atol=1e-15)
    # counter-clockwise about +z from the bottom of the circle: a half circle bulging to +x
    x, _, _ = path.evaluate(np.array([path.offsets[2] + arc.length / 2]))
    assert np.allclose(x[0, :3], [0.265, -0.095, 0.6], atol=1e-15)
    rotary = path.segments[3]
    assert rotary.rotary_only and rotary.length == pytest.approx(math.radians(30))
    assert rotary.feed == pytest.approx(math.radians(360.0) / 60.0)  # degrees per minute -> rad/s
    assert path.offsets.shape == (5,)


def test_inch_program_matches_mm_program() -> None:
    inch = build_path(square_with_arc("inch", 1.0 / 25.4), ORIGIN)
    mm = build_path(square_with_arc("mm", 1.0), ORIGIN)
    assert np.allclose(inch.offsets, mm.offsets, rtol=1e-14, atol=1e-16)
    s = np.linspace(0, mm.length, 50)
    for a, b in zip(inch.evaluate(s), mm.evaluate(s)):
        assert np.abs(a - b).max() < 1e-12
    assert inch.segments[1].feed == pytest.approx(600.0 * 0.0254 / 60.0)  # 600 inch/min


def test_units_switch_mid_program_is_continuous() -> None:
    program = _program(
        Motion(1, "line", (0, 0, 0, 0, 0, 0), (25.4, 0, 0, 0, 0, 0), 100.0, "mm"),
        Motion(2, "line", (1, 0, 0, 0, 0, 0), (1, 1, 0, 0, 0, 0), 10.0, "inch"),
    )
    path = build_path(program)
    assert np.allclose(path.end_pose[0], path.start_pose[1], atol=1e-16)
    assert path.segments[1].length == pytest.approx(0.0254)


def test_segments_meet_exactly_and_evaluate_is_one_sided() -> None:
    path = build_path(square_with_arc(), ORIGIN)
    gaps = np.abs(path.end_pose[:-1] - path.start_pose[1:]).max()
    assert gaps < 1e-15
    join = path.offsets[2]  # line -> tangent arc: same tangent, curvature jumps from 0 to 200 1/m
    x_before, dx_before, ddx_before = path.evaluate(np.array([join]), np.array([1]))
    x_after, dx_after, ddx_after = path.evaluate(np.array([join]), np.array([2]))
    assert np.abs(x_before - x_after).max() < 1e-15
    assert np.allclose(dx_before[0, :3], [1, 0, 0]) and np.allclose(dx_after[0, :3], [1, 0, 0], atol=1e-15)
    assert np.allclose(dx_after[0, 3:], [0, 0, (math.pi / 2) / (math.pi * 0.005)], rtol=1e-14)
    assert np.allclose(ddx_before, 0.0) and np.allclose(ddx_after[0, :3], [0, 200.0, 0], rtol=1e-12, atol=1e-12)
    assert path.locate(np.array([0.0, join, path.length]))[1] == 2
    assert np.array_equal(path.locate(np.array([0.0, path.length])), [0, 3])
    # the per-end arrays equal one-sided evaluations
    assert np.abs(path.end_tangent[1] - dx_before[0]).max() == 0.0
    assert np.abs(path.start_curvature[2] - ddx_after[0]).max() == 0.0


@pytest.mark.parametrize("smoothed", [False, True])
def test_vectorised_evaluate_matches_each_segment_in_any_order(smoothed: bool) -> None:
    program = square_with_arc()
    motions = list(program.motions) + [
        Motion(7, "line", (10, 10, 0, 30, 0, 90), (15, 12, 1, 30, 0, 90), 600.0, "mm"),
        Motion(8, "arc", (15, 12, 1, 30, 0, 90), (15, 12.2, 4, 30, 10, 90), 600.0, "mm", center=(15, 14, 0),
               normal=(0, 0, -1), turns=1),  # helix with a radius mismatch: a spiral, own evaluation
        Motion(9, "arc", (15, 12.2, 4, 30, 10, 90), (17, 14.2, 2, 30, 10, 90), 600.0, "mm", center=(15, 14.2, 0),
               normal=(0, 1, 0)),
        Motion(10, "line", (17, 14.2, 2, 30, 10, 90), (12, 14, 3, 0, 0, 0), 600.0, "mm"),
    ]
    path = build_path(Program("v.ngc", tuple(motions)), ORIGIN)
    if smoothed:
        from contourfeed.path.corners import smooth_corners

        path = smooth_corners(path, 0.01e-3)
        assert any(seg.kind == "blend" for seg in path.segments)
    rng = np.random.default_rng(1)
    s = rng.uniform(0, path.length, 3000)
    index = rng.integers(0, len(path), 3000)
    s = path.offsets[index] + rng.uniform(0, 1, 3000) * path.lengths[index]
    x, dx, ddx = path.evaluate(s, index)
    for k in range(3000):
        seg = path.segments[index[k]]
        ref = seg.evaluate(np.array([s[k] - path.offsets[index[k]]]))
        for got, want in zip((x[k], dx[k], ddx[k]), ref):
            assert np.abs(got - want[0]).max() <= 1e-11 * max(1.0, np.abs(want).max())


def test_path_control_is_converted_to_metres() -> None:
    control = PathControl("G64", 0.004, 0.001)
    program = _program(Motion(1, "line", (0, 0, 0, 0, 0, 0), (1, 0, 0, 0, 0, 0), 10.0, "inch", path_control=control))
    seg = build_path(program).segments[0]
    assert seg.info.control.tolerance == pytest.approx(0.004 * 0.0254)
    assert seg.info.control.naive_cam_tolerance == pytest.approx(0.001 * 0.0254)


def test_discontinuous_program_is_a_geometry_error() -> None:
    program = _program(
        Motion(1, "line", (0, 0, 0, 0, 0, 0), (1, 0, 0, 0, 0, 0), 10.0, "mm"),
        Motion(7, "line", (2, 0, 0, 0, 0, 0), (3, 0, 0, 0, 0, 0), 10.0, "mm"),
    )
    with pytest.raises(GeometryError, match="do not meet") as info:
        build_path(program)
    assert info.value.format().startswith("test.ngc:7: error:")


def test_bad_feed_names_the_line() -> None:
    program = _program(Motion(9, "line", (0, 0, 0, 0, 0, 0), (1, 0, 0, 0, 0, 0), 0.0, "mm"))
    with pytest.raises(GeometryError) as info:
        build_path(program)
    assert info.value.format().startswith("test.ngc:9: error:")


def test_zero_radius_arc_is_a_plunge_along_its_axis() -> None:
    # rs274 prints such an arc (centre on the start point) for a small circle rounded to 4 decimals
    program = _program(Motion(39, "arc", (0, 0, 0.01, 0, 0, 0), (0, 0, -0.0212, 0, 0, 0), 10.0, "inch",
                              center=(0, 0, 0), normal=(0, 0, 1)))
    path = build_path(program)
    (seg,) = path.segments
    assert seg.kind == "line" and seg.length == pytest.approx(0.0312 * 0.0254)
    assert np.allclose(path.end_pose[0, :3], [0, 0, -0.0212 * 0.0254], atol=1e-16)


def _same_segment(a, b) -> bool:  # noqa: ANN001
    if type(a) is not type(b) or a.info != b.info or a.length != b.length:
        return False
    return all(np.array_equal(getattr(a, name), getattr(b, name)) for name in ("start", "end", "_rate"))


def _line_motions(seed: int, count: int = 60) -> list[Motion]:
    """Lines and rapids: mm and inch, rotary-only moves, repeated points (zero length)."""
    rng = np.random.default_rng(seed)
    pose = np.zeros(6)
    motions = []
    for line in range(1, count + 1):
        new = pose.copy()
        pick = rng.integers(5)
        if pick == 0:
            new[3:] += rng.normal(size=3) * 20  # rotary only
        elif pick > 1:  # pick 1: the same point again
            new[:3] += rng.normal(size=3) * 10.0 ** rng.uniform(-7, 1)
            new[3] += rng.normal() * (pick == 4)
        kind = "rapid" if rng.random() < 0.2 else "line"
        units = "inch" if rng.random() < 0.3 else "mm"
        feed = None if kind == "rapid" else float(rng.uniform(1, 5000))
        k = 25.4 if units == "inch" else 1.0  # the same place in either unit (A B C in degrees)
        motions.append(Motion(line, kind, tuple(np.r_[pose[:3] / k, pose[3:]]), tuple(np.r_[new[:3] / k, new[3:]]),
                              feed, units))
        pose = new
    return motions


@pytest.mark.parametrize("seed", range(8))
def test_lines_built_in_one_batch_are_the_segments_one_by_one(seed: int) -> None:
    """A run of plain lines is built with array operations: the same segments to the last bit
    (poses, lengths, rates, infos) and the same skipped blocks as segment_from_motion."""
    from contourfeed.path.build import MIN_BATCH, segment_from_motion

    motions = _line_motions(seed)
    assert len(motions) >= MIN_BATCH
    path = build_path(_program(*motions), ORIGIN)
    one_by_one = [segment_from_motion(m, b, np.asarray(ORIGIN), "test.ngc") for b, m in enumerate(motions)]
    assert [s.block for s in path.skipped] == [b for b, s in enumerate(one_by_one) if s is None]
    kept = [s for s in one_by_one if s is not None]
    assert len(kept) == len(path.segments)
    assert all(_same_segment(a, b) for a, b in zip(kept, path.segments))


def test_a_batch_raises_at_its_first_bad_block() -> None:
    motions = _line_motions(3, 40)
    bad_feed = Motion(motions[30].line, "line", motions[30].start, motions[30].end, -5.0, "mm")
    bad_point = Motion(motions[20].line, "line", motions[20].start, (math.inf,) + motions[20].end[1:], 100.0, "mm")
    motions[30], motions[20] = bad_feed, bad_point
    with pytest.raises(GeometryError, match="non-finite coordinate") as info:
        build_path(_program(*motions), ORIGIN)
    assert info.value.location.line == motions[20].line
    motions[20] = _line_motions(3, 40)[20]
    with pytest.raises(GeometryError, match="feed -5.0 is not positive") as info:
        build_path(_program(*motions), ORIGIN)
    assert info.value.location.line == motions[30].line
