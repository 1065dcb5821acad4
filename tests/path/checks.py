"""Shared numerical checks for path tests: finite differences and arc-length speed."""

from __future__ import annotations

import numpy as np

from contourfeed.path.segments import Segment


def _richardson(f, s: np.ndarray, h: float) -> np.ndarray:
    """Fourth-order central difference (Richardson-extrapolated) of f at s."""
    d_h = (f(s + h) - f(s - h)) / (2 * h)
    d_half = (f(s + h / 2) - f(s - h / 2)) / h
    return (4 * d_half - d_h) / 3


def derivative_errors(segment: Segment, samples: int = 41) -> tuple[float, float]:
    """Relative error of x' and x'' against finite differences of x and x' inside the segment.

    Fourth-order differences with a step of 1e-3 of the length keep both truncation and the
    rounding of machine-coordinate poses (|x| ~ 0.5 m against blends of ~1e-5 m) near 1e-10,
    far below the 1e-7 the tests demand.
    """
    length = segment.length
    h = 1e-3 * length
    s = np.linspace(2 * h, length - 2 * h, samples)
    _, dx, ddx = segment.evaluate(s)
    fd1 = _richardson(lambda t: segment.evaluate(t)[0], s, h)
    fd2 = _richardson(lambda t: segment.evaluate(t)[1], s, h)
    scale1 = max(float(np.abs(dx).max()), 1e-300)
    scale2 = max(float(np.abs(ddx).max()), float(np.abs(fd2).max()))
    err1 = float(np.abs(fd1 - dx).max()) / scale1
    err2 = float(np.abs(fd2 - ddx).max()) / scale2 if scale2 > 0.0 else 0.0
    return err1, err2


def speed_error(segment: Segment, samples: int = 201) -> float:
    """max | |x'_xyz| - 1 | over the segment (arc-length parameterisation)."""
    _, dx, _ = segment.evaluate(np.linspace(0.0, segment.length, samples))
    return float(np.abs(np.linalg.norm(dx[:, :3], axis=1) - 1.0).max())
