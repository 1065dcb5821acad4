"""x''' of lines, arcs (circular, helical, spiral), blends and exact NURBS against differences of the exact x''."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.nc import interpret
from contourfeed.path.blend import Blend
from contourfeed.path.build import build_path
from contourfeed.path.corners import smooth_corners
from contourfeed.path.segments import HelicalArc, Line
from contourfeed.path.third_derivative import path_third_derivative, segment_third_derivative

PROGRAM = """G21 G90 G17 G64 P0.5
G1 X0 Y0 Z0 F1000
G1 X20 Y0 A10
G2 X30 Y10 I0 J10
G3 X40 Y20 Z5 I10 J0
G1 X40 Y40
G18 G2 X60 Z5 I10 K0
G17 G3 X70 Y50.02 I0 J10
M2
"""


def _path():
    return smooth_corners(build_path(interpret(PROGRAM), np.zeros(3)))


def _difference(segment, s: np.ndarray, h: float) -> np.ndarray:
    """Fourth-order central difference of x'' (the segments' own analytic second derivative)."""
    f = lambda t: segment.evaluate(t)[2]  # noqa: E731
    return (-f(s + 2 * h) + 8 * f(s + h) - 8 * f(s - h) + f(s - 2 * h)) / (12 * h)


def test_every_kind_matches_differences_of_x2() -> None:
    path = _path()
    kinds = {type(seg) for seg in path.segments}
    assert {Line, HelicalArc, Blend} <= kinds
    spiral = [seg for seg in path.segments if isinstance(seg, HelicalArc) and seg.r0 != seg.r1]
    assert spiral, "the last arc's end radius differs from its start radius (a spiral)"
    checked = 0
    for seg in path.segments:
        h = 1e-4 * seg.length
        s = np.linspace(3 * h, seg.length - 3 * h, 9)
        exact = segment_third_derivative(seg, s)
        numeric = _difference(seg, s, h)
        scale = max(1.0, float(np.abs(numeric).max()))
        assert np.abs(exact - numeric).max() <= 1e-6 * scale, (seg.kind, np.abs(exact - numeric).max(), scale)
        checked += 1
    assert checked == len(path.segments)


def test_path_evaluation_is_per_segment_and_lines_are_zero() -> None:
    path = _path()
    joins = path.offsets[1:-1]
    left = path_third_derivative(path, joins, np.arange(len(path) - 1))
    right = path_third_derivative(path, joins, np.arange(1, len(path)))
    for j, seg in enumerate(path.segments[:-1]):
        # local s = global s - offset: equal up to the rounding of that subtraction
        own = segment_third_derivative(seg, np.array([seg.length]))[0]
        assert np.allclose(left[j], own, rtol=1e-9, atol=1e-9 * np.abs(own).max())
    lines = [j for j, seg in enumerate(path.segments[1:]) if isinstance(seg, Line)]
    assert lines and np.all(right[lines] == 0.0)


def test_a_circle_has_x3_minus_tangent_over_r_squared() -> None:
    path = build_path(interpret("G21 G90 G17\nG1 X10 Y0 F1000\nG3 X10 Y0 I-10 J0\nM2\n"), np.zeros(3))
    arc = path.segments[1]
    s = np.linspace(0, arc.length, 7)
    _, dx, _ = arc.evaluate(s)
    assert np.allclose(segment_third_derivative(arc, s), -dx / 0.01**2 * np.r_[1, 1, 1, 0, 0, 0], rtol=0, atol=1e-9)


def test_an_unsupported_segment_is_a_clear_error() -> None:
    from contourfeed.errors import GeometryError
    from contourfeed.path.segments import Segment

    class Other(Segment):
        # a segment kind without a third derivative
        pass

    other = Other()
    other.info = build_path(interpret("G1 X1 F1\nM2\n"), np.zeros(3)).segments[0].info
    other.length = 1.0
    with pytest.raises(GeometryError, match="x'''"):
        segment_third_derivative(other, np.zeros(1))


def test_batched_evaluation_equals_the_segments_own() -> None:
    """path_third_derivative evaluates lines, circular helices and blends in batches: the same
    values as segment_third_derivative one segment at a time (the paper's path has a batched
    circular arc, the smoothed program batched blends)."""
    from tests.conftest import REPO

    paper = build_path(interpret((REPO / "examples" / "paper_path.ngc").read_text()), np.zeros(3))
    for path in (paper, _path()):
        rng = np.random.default_rng(1)
        seg = rng.integers(0, len(path), 400)
        s = path.offsets[seg] + rng.random(seg.size) * np.diff(path.offsets)[seg]
        batched = path_third_derivative(path, s, seg)
        single = np.array([segment_third_derivative(path.segments[j], [x - path.offsets[j]])[0]
                           for j, x in zip(seg, s)])
        assert np.abs(batched - single).max() <= 1e-13 * max(1.0, float(np.abs(single).max()))
    assert (paper._batch_kind == 2).any() and (_path()._batch_kind == 3).any()


def _nurbs(degree: int, weights: list[float]):  # noqa: ANN202
    from contourfeed.path.nurbs import Nurbs, linuxcnc_knots
    from contourfeed.path.segments import SegmentInfo

    count = len(weights)
    control = np.zeros((count, 6))
    rng = np.random.default_rng(degree)
    control[:, 0] = np.linspace(0.0, 0.12, count)
    control[:, 1] = rng.uniform(-0.03, 0.03, count)
    control[:, 2] = np.linspace(0.0, 0.01, count)
    control[:, 5] = np.linspace(0.0, 0.3, count)  # C turns with the curve: carried along in q
    info = SegmentInfo(block=0, line=1, kind="nurbs", feed=0.1)
    return Nurbs(control, np.array(weights), linuxcnc_knots(count, degree + 1), degree, info)


@pytest.mark.parametrize(("degree", "weights"), [(2, [1, 2, 0.5, 1, 3, 1]), (3, [1, 0.7, 1.5, 1, 2, 1, 1]),
                                                 (4, [1, 1, 1, 1, 1, 1])])
def test_nurbs_match_differences_of_x2(degree: int, weights: list[float]) -> None:
    """The exact NURBS: a rational quadratic has A''' = 0 but C''' != 0 (the quotient rule's
    W terms), a non-rational quartic its own A''' alone; inside every knot span (the curve is
    only C^(degree - 1) at its knots)."""
    curve = _nurbs(degree, weights)
    t = curve._table
    spans = np.unique(curve.knots)
    s_knots = t.s_of_t(spans[(spans > spans[0]) & (spans < spans[-1])]) if spans.size > 2 else np.zeros(0)
    edges = np.concatenate([[0.0], s_knots, [curve.length]])
    h = 1e-4 * float(np.diff(edges).min())
    s = np.concatenate([np.linspace(a + 3 * h, b - 3 * h, 5) for a, b in zip(edges[:-1], edges[1:])])
    exact = segment_third_derivative(curve, s)
    numeric = _difference(curve, s, h)
    scale = float(np.abs(numeric).max())
    assert scale > 1.0
    assert np.abs(exact - numeric).max() <= 1e-6 * scale, np.abs(exact - numeric).max() / scale
    assert np.abs(exact[:, 5]).max() > 1e-3 * scale  # the rotary column is checked too


def test_a_rational_circle_has_x3_minus_tangent_over_r_squared() -> None:
    from contourfeed.path.nurbs import Nurbs
    from contourfeed.path.segments import SegmentInfo

    radius = 0.05
    control = np.zeros((3, 6))
    control[:, :2] = [(radius, 0), (radius, radius), (0, radius)]
    arc = Nurbs(control, np.array([1, np.sqrt(0.5), 1]), np.array([0, 0, 0, 1, 1, 1], dtype=float), 2,
                SegmentInfo(block=0, line=1, kind="nurbs", feed=0.1))
    s = np.linspace(0, arc.length, 9)
    _, dx, _ = arc.evaluate(s)
    assert np.allclose(segment_third_derivative(arc, s), -dx / radius**2, rtol=0, atol=1e-9)
