"""Lines and helical arcs: analytic derivatives, arc length, end points."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from contourfeed.errors import GeometryError
from contourfeed.path.segments import HelicalArc, Line, SegmentInfo

from .checks import derivative_errors, speed_error

INFO = SegmentInfo(block=0, line=1, kind="arc", feed=0.01)
LINE_INFO = SegmentInfo(block=0, line=1, kind="line", feed=0.01)


def _frame(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = normal / np.linalg.norm(normal)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def make_helix(normal, radius=0.02, angle=2.0, pitch=0.005, turns=0, end_radius=None, abc=(0.1, -0.2, 0.3)):
    normal = np.asarray(normal, dtype=float)
    n = normal / np.linalg.norm(normal)
    u, v = _frame(n)
    centre = np.array([0.3, -0.1, 0.2])
    r1 = radius if end_radius is None else end_radius
    start = np.r_[centre + radius * u, 0.0, 0.0, 0.0]
    end = np.r_[centre + r1 * (np.cos(angle) * u + np.sin(angle) * v) + pitch * n, abc]
    return HelicalArc(start, end, centre - 0.7 * n, normal, turns, INFO), start, end


PLANES = {
    "G17": (0.0, 0.0, 1.0),
    "G17-cw": (0.0, 0.0, -1.0),
    "G18": (0.0, 1.0, 0.0),
    "G19": (1.0, 0.0, 0.0),
    "tilted": (1.0, -2.0, 0.5),
}


@pytest.mark.parametrize("plane", sorted(PLANES))
@pytest.mark.parametrize("turns", [0, 2])
def test_helix_derivatives_match_finite_differences(plane: str, turns: int) -> None:
    arc, _, _ = make_helix(PLANES[plane], turns=turns)
    err1, err2 = derivative_errors(arc)
    assert err1 < 1e-7 and err2 < 1e-7
    assert speed_error(arc) < 1e-12


@pytest.mark.parametrize("plane", sorted(PLANES))
def test_helix_length_is_analytic_and_matches_quadrature(plane: str) -> None:
    arc, _, _ = make_helix(PLANES[plane], radius=0.015, angle=2.5, pitch=-0.004, turns=1)
    theta = 2.5 + 2 * np.pi
    assert arc.length == pytest.approx(np.hypot(0.015 * theta, 0.004), rel=1e-14)
    # independent: integrate |dx/dphi| of the same helix sampled by angle
    s_of_phi = lambda phi: phi / theta * arc.length  # noqa: E731
    def speed(phi: float) -> float:
        h = 1e-6
        a, _, _ = arc.evaluate(np.array([s_of_phi(phi - h)]))
        b, _, _ = arc.evaluate(np.array([s_of_phi(phi + h)]))
        return float(np.linalg.norm((b - a)[0, :3]) / (2 * h))
    numeric, _ = quad(speed, 0.0, theta, limit=200, epsabs=1e-14)
    assert numeric == pytest.approx(arc.length, rel=1e-8)


@pytest.mark.parametrize("plane", sorted(PLANES))
def test_helix_ends_on_programmed_points(plane: str) -> None:
    arc, start, end = make_helix(PLANES[plane], turns=1)
    x, _, _ = arc.evaluate(np.array([0.0, arc.length]))
    assert np.abs(x[0] - start).max() < 1e-15
    assert np.abs(x[1] - end).max() < 1e-15


def test_spiral_arc_with_radius_mismatch_is_exact_and_arc_length() -> None:
    arc, start, end = make_helix((0.0, 0.0, 1.0), radius=0.02, end_radius=0.0201, angle=3.0)
    err1, err2 = derivative_errors(arc)
    assert err1 < 1e-7 and err2 < 1e-7
    assert speed_error(arc) < 1e-12
    x, _, _ = arc.evaluate(np.array([0.0, arc.length]))
    assert np.abs(x[1] - end).max() < 1e-15
    numeric, _ = quad(lambda p: np.hypot(0.02 + 0.0001 * p / 3.0, np.hypot(0.0001 / 3.0, 0.005 / 3.0)), 0.0, 3.0,
                      epsabs=1e-15)
    assert arc.length == pytest.approx(numeric, rel=1e-12)


def test_full_circle_when_start_equals_end() -> None:
    start = np.r_[0.01, 0.0, 0.0, 0, 0, 0]
    arc = HelicalArc(start, start, np.zeros(3), np.array([0.0, 0.0, 1.0]), 0, INFO)
    assert arc.length == pytest.approx(2 * np.pi * 0.01, rel=1e-14)
    x, dx, ddx = arc.evaluate(np.array([arc.length / 4]))
    assert np.allclose(x[0, :3], [0.0, 0.01, 0.0], atol=1e-15)
    assert np.allclose(dx[0, :3], [-1.0, 0.0, 0.0], atol=1e-14)
    assert np.allclose(ddx[0, :3], [0.0, -100.0, 0.0], rtol=1e-12)


def test_orientation_is_linear_in_arc_length() -> None:
    arc, start, end = make_helix((0.0, 0.0, 1.0))
    s = np.linspace(0, arc.length, 7)
    x, dx, ddx = arc.evaluate(s)
    expected = start[3:] + np.outer(s / arc.length, end[3:] - start[3:])
    assert np.abs(x[:, 3:] - expected).max() < 1e-15
    assert np.all(ddx[:, 3:] == 0.0)


def test_line_derivatives_and_orientation() -> None:
    line = Line(np.r_[0.1, 0.2, 0.3, 0.0, 0.1, 0.0], np.r_[0.11, 0.19, 0.35, 0.2, 0.1, -0.3], LINE_INFO)
    err1, err2 = derivative_errors(line)
    assert err1 < 1e-12 and err2 == 0.0
    assert speed_error(line) < 1e-15
    assert not line.rotary_only
    assert line.length == pytest.approx(np.sqrt(0.01**2 + 0.01**2 + 0.05**2), rel=1e-15)


def test_rotary_only_line_is_parameterised_by_angle() -> None:
    line = Line(np.r_[0.1, 0.2, 0.3, 0.0, 0.0, 0.0], np.r_[0.1, 0.2, 0.3, 0.3, 0.0, 0.4], LINE_INFO)
    assert line.rotary_only
    assert line.length == pytest.approx(0.5, rel=1e-15)
    _, dx, _ = line.evaluate(np.array([0.25]))
    assert np.allclose(dx[0], [0, 0, 0, 0.6, 0, 0.8], atol=1e-15)


def test_trimmed_arc_is_the_same_arc() -> None:
    arc, _, _ = make_helix((1.0, 1.0, 0.0), turns=1)
    part = arc.trimmed(0.01, 0.05)
    assert isinstance(part, HelicalArc) and part.length == pytest.approx(0.04)
    s = np.linspace(0, 0.04, 9)
    for a, b in zip(part.evaluate(s), arc.evaluate(s + 0.01)):
        assert np.abs(a - b).max() < 1e-15


def test_degenerate_geometry_is_an_error() -> None:
    with pytest.raises(GeometryError):
        Line(np.zeros(6), np.zeros(6), LINE_INFO)
    with pytest.raises(GeometryError, match="zero radius"):
        HelicalArc(np.zeros(6), np.r_[0.0, 0.0, 0.01, 0, 0, 0], np.zeros(3), np.array([0.0, 0.0, 1.0]), 0, INFO)
