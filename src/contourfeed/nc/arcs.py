"""Arc centres from I J K or R words, with LinuxCNC 2.9's checks and messages.

Coordinates are in the arc's plane, in LinuxCNC's axis order (G17: X, Y; G18: Z, X;
G19: Y, Z), so that the right-handed normal is first x second (+Z, +Y, +X) and counter-
clockwise (G3) is positive rotation.

Tolerances (program units), measured against ``rs274`` 2.9 on probe programs:

- centre format: the radii to start and end may differ by at most ``abs_tol`` when they also
  differ by more than 0.1 % relative, and by at most ``100 * abs_tol`` in any case;
  ``abs_tol`` = 0.02*sqrt(2) mm or 0.002*sqrt(2) inch;
- radius format: half the chord may exceed the radius by at most 0.00127 mm (0.00005 inch).
"""

from __future__ import annotations

import math

SPIRAL_ABS_TOLERANCE_MM = 0.02 * math.sqrt(2.0)
SPIRAL_ABS_TOLERANCE_INCH = 0.002 * math.sqrt(2.0)
SPIRAL_REL_TOLERANCE = 0.001
RADIUS_TOLERANCE_MM = 0.00127
RADIUS_TOLERANCE_INCH = 0.00005
ZERO_RADIUS_MM = 0.00127
ZERO_RADIUS_INCH = 0.00005
TINY = 1e-12


class ArcError(Exception):
    """An arc LinuxCNC would reject (message as LinuxCNC's)."""


def center_from_offsets(
    clockwise: bool,
    current: tuple[float, float],
    end: tuple[float, float],
    center: tuple[float, float],
    letters: tuple[str, str],
    inch: bool,
) -> tuple[float, float]:
    """Check a centre-format arc (centre already absolute in plane coordinates).

    Parameters
    ----------
    clockwise : bool
        G2 (True) or G3.
    current, end, center : (float, float)
        Start, end and centre in plane coordinates (first, second axis), program units.
    letters : (str, str)
        Axis letters of the plane's first and second axis (for the message).
    inch : bool
        Units in force.

    Returns
    -------
    (float, float)
        The centre, unchanged.
    """
    r1 = math.hypot(center[0] - current[0], center[1] - current[1])
    r2 = math.hypot(center[0] - end[0], center[1] - end[1])
    zero = ZERO_RADIUS_INCH if inch else ZERO_RADIUS_MM
    if r1 < zero or r2 < zero:
        raise ArcError(f"Zero-radius arc: {_points(current, center, end, letters)} r1={r1:.4f} r2={r2:.4f}")
    abs_err = abs(r1 - r2)
    tol = SPIRAL_ABS_TOLERANCE_INCH if inch else SPIRAL_ABS_TOLERANCE_MM
    if abs_err > tol:
        rel_err = abs_err / max(r1, r2)
        if abs_err > tol * 100.0 or rel_err > SPIRAL_REL_TOLERANCE:
            raise ArcError(
                f"Radius to end of arc differs from radius to start: {_points(current, center, end, letters)} "
                f"r1={r1:.4f} r2={r2:.4f} abs_err={abs_err:.4g} rel_err={rel_err * 100:.4f}%"
            )
    return center


def _points(
    current: tuple[float, float], center: tuple[float, float], end: tuple[float, float], letters: tuple[str, str]
) -> str:
    a, b = letters
    return (
        f"start=({a}{current[0]:.4f},{b}{current[1]:.4f}) center=({a}{center[0]:.4f},{b}{center[1]:.4f}) "
        f"end=({a}{end[0]:.4f},{b}{end[1]:.4f})"
    )


def center_from_radius(
    clockwise: bool,
    current: tuple[float, float],
    end: tuple[float, float],
    radius: float,
    inch: bool,
) -> tuple[float, float]:
    """Centre of a radius-format arc (negative radius: the arc of more than 180 degrees).

    Parameters
    ----------
    clockwise : bool
        G2 (True) or G3.
    current, end : (float, float)
        Start and end in plane coordinates, program units.
    radius : float
        The R word.
    inch : bool
        Units in force.

    Returns
    -------
    (float, float)
        Centre in plane coordinates.
    """
    if end[0] == current[0] and end[1] == current[1]:
        raise ArcError("Current point same as end point of arc")
    abs_radius = abs(radius)
    mid_x = (end[0] + current[0]) / 2.0
    mid_y = (end[1] + current[1]) / 2.0
    half_length = math.hypot(mid_x - end[0], mid_y - end[1])
    tolerance = RADIUS_TOLERANCE_INCH if inch else RADIUS_TOLERANCE_MM
    if half_length - abs_radius > tolerance:
        raise ArcError("Arc radius too small to reach end point")
    if abs_radius == 0.0:
        # within the tolerance of a point-like arc, but the centre is undefined (rs274: NaN)
        raise ArcError("Arc radius R0 with distinct end points: the arc centre is undefined")
    if half_length / abs_radius > 1.0 - TINY:
        half_length = abs_radius  # allow a small error for a semicircle
    angle = math.atan2(end[1] - current[1], end[0] - current[0])
    if (clockwise and radius > 0.0) or (not clockwise and radius < 0.0):
        theta = angle - math.pi / 2.0
    else:
        theta = angle + math.pi / 2.0
    turn2 = math.asin(half_length / abs_radius)
    offset = abs_radius * math.cos(turn2)
    return mid_x + offset * math.cos(theta), mid_y + offset * math.sin(theta)
