"""Arc centres and LinuxCNC's arc rules against hand-computed values."""

from __future__ import annotations

import math

import pytest

from contourfeed.nc.arcs import (
    SPIRAL_ABS_TOLERANCE_MM,
    ArcError,
    center_from_offsets,
    center_from_radius,
)


def test_radius_format_quarter_circle() -> None:
    # chord (0,0)-(1,1), R = 1: centres (1,0) (G2, clockwise) and (0,1) (G3)
    cw = center_from_radius(True, (0.0, 0.0), (1.0, 1.0), 1.0, False)
    ccw = center_from_radius(False, (0.0, 0.0), (1.0, 1.0), 1.0, False)
    assert cw == pytest.approx((1.0, 0.0), abs=1e-12)
    assert ccw == pytest.approx((0.0, 1.0), abs=1e-12)


def test_negative_radius_takes_the_long_way() -> None:
    # a negative R picks the other centre: more than 180 degrees
    long_cw = center_from_radius(True, (0.0, 0.0), (1.0, 1.0), -1.0, False)
    assert long_cw == pytest.approx((0.0, 1.0), abs=1e-12)


def test_semicircle_radius() -> None:
    assert center_from_radius(True, (0.0, 0.0), (2.0, 0.0), 1.0, False) == pytest.approx((1.0, 0.0), abs=1e-12)


def test_radius_too_small_tolerance_mm() -> None:
    half = math.sqrt(2.0) / 2.0
    center_from_radius(True, (0.0, 0.0), (1.0, 1.0), half - 0.00126, False)  # within 0.00127 mm
    with pytest.raises(ArcError, match="Arc radius too small to reach end point"):
        center_from_radius(True, (0.0, 0.0), (1.0, 1.0), half - 0.0013, False)
    with pytest.raises(ArcError, match="Arc radius too small"):
        center_from_radius(True, (0.0, 0.0), (1.0, 1.0), half - 0.0001, True)  # 0.00005 in inch
    center_from_radius(True, (0.0, 0.0), (1.0, 1.0), half - 0.00004, True)


def test_same_point_radius_arc() -> None:
    with pytest.raises(ArcError, match="Current point same as end point of arc"):
        center_from_radius(False, (1.0, 1.0), (1.0, 1.0), 2.0, False)


def test_centre_format_radius_difference_rules() -> None:
    letters = ("X", "Y")
    # r1 = 1, r2 = 1 + e: e just below the absolute tolerance is accepted, just above is not
    center_from_offsets(True, (0.0, 0.0), (2.0 + 0.99 * SPIRAL_ABS_TOLERANCE_MM, 0.0), (1.0, 0.0), letters, False)
    with pytest.raises(ArcError, match="Radius to end of arc differs from radius to start") as caught:
        center_from_offsets(True, (0.0, 0.0), (2.0 + 1.01 * SPIRAL_ABS_TOLERANCE_MM, 0.0), (1.0, 0.0), letters, False)
    assert "start=(X0.0000,Y0.0000) center=(X1.0000,Y0.0000)" in str(caught.value)
    # large radius: 0.15 % relative error beyond the absolute tolerance is rejected,
    # 0.09 % (2.7 mm on 3000 mm > 100 x abs tol? no: 2.7 < 2.83) is accepted
    center_from_offsets(True, (0.0, 0.0), (6000.0 + 2.7, 0.0), (3000.0, 0.0), letters, False)
    with pytest.raises(ArcError):
        center_from_offsets(True, (0.0, 0.0), (2000.0 + 1.5, 0.0), (1000.0, 0.0), letters, False)
    # beyond 100 x the absolute tolerance, any relative error is rejected
    with pytest.raises(ArcError):
        center_from_offsets(True, (0.0, 0.0), (40000.0 + 2.9, 0.0), (20000.0, 0.0), letters, False)


def test_zero_radius() -> None:
    with pytest.raises(ArcError, match="Zero-radius arc"):
        center_from_offsets(True, (0.0, 0.0), (0.0, 0.0), (0.0001, 0.0), ("X", "Y"), False)
