"""The exact NURBS segment (path/nurbs.py): its piecewise polynomials against scipy's BSpline, an exact circle,
the arc-length parameterisation and its analytic derivatives against finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import BSpline

from contourfeed.nc.splines import knot_vector
from contourfeed.path.nurbs import Nurbs, linuxcnc_knots, piecewise_polynomial
from contourfeed.path.segments import SegmentInfo

INFO = SegmentInfo(block=0, line=1, kind="nurbs", feed=0.1)


def _poses(xy: list[tuple[float, float]]) -> np.ndarray:
    poses = np.zeros((len(xy), 6))
    poses[:, :2] = xy
    return poses


def assert_finite_differences(curve: Nurbs, s: np.ndarray, h: float) -> None:
    """x' and x'' of ``curve`` at local s (N,) against central differences of step h (m), |x'| = 1."""
    _, dx, ddx = curve.evaluate(s)
    xp, dxp, _ = curve.evaluate(s + h)
    xm, dxm, _ = curve.evaluate(s - h)
    np.testing.assert_allclose(dx, (xp - xm) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(ddx, (dxp - dxm) / (2 * h), atol=1e-4 * np.abs(ddx).max())
    np.testing.assert_allclose(np.linalg.norm(dx[:, :3], axis=1), 1.0, rtol=1e-12)


def test_piecewise_polynomial_matches_scipy() -> None:
    rng = np.random.default_rng(5)
    control = rng.normal(size=(7, 3))
    knots = np.array([0, 0, 0, 0, 0.2, 0.5, 0.55, 1, 1, 1, 1], dtype=float)
    t = np.linspace(0.0, 1.0, 101)
    reference = BSpline(knots, control, 3)
    np.testing.assert_allclose(piecewise_polynomial(knots, control, 3)(t), reference(t), atol=1e-13)


def test_non_rational_derivatives_match_scipy() -> None:
    control = _poses([(0, 0), (0.01, 0.02), (0.03, -0.01), (0.05, 0.01), (0.06, 0.0)])
    knots = linuxcnc_knots(5, 4).astype(float)
    curve = Nurbs(control, np.ones(5), knots, 3, INFO)
    t = np.linspace(knots[3], knots[5], 33)
    x, dx, ddx = curve.derivatives(t)
    spline = BSpline(knots, control, 3)
    np.testing.assert_allclose(x, spline(t), atol=1e-14)
    np.testing.assert_allclose(dx, spline.derivative(1)(t), atol=1e-12)
    np.testing.assert_allclose(ddx, spline.derivative(2)(t), atol=1e-10)


def test_rational_quarter_circle_is_exact() -> None:
    radius = 0.05
    curve = Nurbs(_poses([(radius, 0), (radius, radius), (0, radius)]), np.array([1, math.sqrt(0.5), 1]),
                  np.array([0, 0, 0, 1, 1, 1], dtype=float), 2, INFO)
    assert curve.length == pytest.approx(math.pi * radius / 2, rel=1e-13)
    s = np.linspace(0.0, curve.length, 41)
    x, dx, ddx = curve.evaluate(s)
    np.testing.assert_allclose(np.hypot(x[:, 0], x[:, 1]), radius, rtol=1e-13)
    np.testing.assert_allclose(np.linalg.norm(dx[:, :3], axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(ddx[:, :2], -x[:, :2] / radius**2, atol=1e-9)  # curvature 1/R, inward
    angle = s / radius  # arc length parameterisation: the angle grows linearly
    np.testing.assert_allclose(x[:, :2], radius * np.stack([np.cos(angle), np.sin(angle)], axis=1), atol=1e-14)


def test_arc_length_derivatives_match_finite_differences() -> None:
    control = _poses([(0, 0), (0.02, 0.03), (0.05, -0.02), (0.07, 0.04), (0.1, 0.0), (0.12, 0.02)])
    control[:, 2] = np.linspace(0, 0.01, 6)
    control[:, 5] = np.linspace(0, 0.3, 6)
    curve = Nurbs(control, np.array([1, 2, 0.5, 1, 3, 1]), linuxcnc_knots(6, 3), 2, INFO)
    assert_finite_differences(curve, np.linspace(0.001, curve.length - 0.001, 25), 1e-6)
    start, _, _ = curve.evaluate(np.array([0.0, curve.length]))
    np.testing.assert_allclose(start[[0, -1]], control[[0, -1]], atol=1e-15)


def test_trimmed_part_is_the_same_curve() -> None:
    curve = Nurbs(_poses([(0, 0), (0.02, 0.03), (0.05, -0.02), (0.07, 0.0)]), np.ones(4), linuxcnc_knots(4, 3), 2, INFO)
    part = curve.trimmed(0.01, 0.05)
    s = np.linspace(0.0, part.length, 9)
    for a, b in zip(part.evaluate(s), curve.evaluate(s + 0.01)):
        np.testing.assert_allclose(a, b, atol=1e-15)


def test_knots_are_linuxcncs() -> None:
    for count, order in [(3, 3), (4, 4), (6, 3), (7, 5)]:
        assert list(linuxcnc_knots(count, order)) == knot_vector(count - 1, order)
