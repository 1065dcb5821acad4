"""Shared numerical checks for path tests: finite differences and arc-length speed."""

from __future__ import annotations

import numpy as np

from contourfeed.path.segments import Segment


def derivative_errors(segment: Segment, samples: int = 41) -> tuple[float, float]:
    """Relative error of x' and x'' against central differences of x and x' inside the segment.

    The step is 1e-5 of the length, so truncation (~1e-10 relative) and rounding (~1e-10)
    stay far below the 1e-7 the tests demand.
    """
    length = segment.length
    h = 1e-5 * length
    s = np.linspace(2 * h, length - 2 * h, samples)
    _, dx, ddx = segment.evaluate(s)
    x_plus, dx_plus, _ = segment.evaluate(s + h)
    x_minus, dx_minus, _ = segment.evaluate(s - h)
    fd1 = (x_plus - x_minus) / (2 * h)
    fd2 = (dx_plus - dx_minus) / (2 * h)
    scale1 = max(float(np.abs(dx).max()), 1e-300)
    scale2 = max(float(np.abs(ddx).max()), float(np.abs(fd2).max()), 1e-300)
    err1 = float(np.abs(fd1 - dx).max()) / scale1
    err2 = float(np.abs(fd2 - ddx).max()) / scale2 if scale2 > 1e-300 else 0.0
    return err1, err2


def speed_error(segment: Segment, samples: int = 201) -> float:
    """max | |x'_xyz| - 1 | over the segment (arc-length parameterisation)."""
    _, dx, _ = segment.evaluate(np.linspace(0.0, segment.length, samples))
    return float(np.abs(np.linalg.norm(dx[:, :3], axis=1) - 1.0).max())
