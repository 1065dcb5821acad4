"""Vectorised evaluation of many segments of one kind at once.

A path of a CAM program has tens of thousands of segments; evaluating them one Python call
at a time costs more than the arithmetic. These batches gather the parameters of all lines,
all circular helices and all blends of a path into arrays and evaluate any samples of them in
a few numpy operations, with the same formulas as the segment classes (results agree to
rounding, ~1e-16 relative). Segments of other forms (spiral arcs, trimmed blends) are
evaluated by their own class.
"""

from __future__ import annotations

import numpy as np

from contourfeed.path.arclength import _NEWTON_ITERATIONS, _NEWTON_TOLERANCE, _NODES, _WEIGHTS
from contourfeed.path.batch_kernel import blend_evaluate
from contourfeed.path.blend import Blend
from contourfeed.path.segments import FloatArray, HelicalArc, Line

Evaluation = tuple[FloatArray, FloatArray, FloatArray]


class LineBatch:
    """All lines of a path: x = start + rate * s."""

    def __init__(self, lines: list[Line]) -> None:
        self.start = np.array([seg.start for seg in lines]).reshape(-1, 6)
        self.rate = np.array([seg._rate for seg in lines]).reshape(-1, 6)

    def evaluate(self, row: np.ndarray, s: FloatArray) -> Evaluation:
        rate = self.rate[row]
        return self.start[row] + s[:, None] * rate, rate, np.zeros_like(rate)


class HelixBatch:
    """All circular helical arcs (equal start and end radius) of a path."""

    def __init__(self, arcs: list[HelicalArc]) -> None:
        def gather(name: str) -> np.ndarray:
            return np.array([getattr(seg, name) for seg in arcs], dtype=float)

        self.center, self.u, self.v, self.normal = (gather(n).reshape(-1, 3) for n in ("center", "u", "v", "normal"))
        self.radius = gather("r0")
        self.theta = gather("theta")
        self.full_length = gather("full_length")
        self.offset = gather("offset")
        self.h = gather("h")
        self.abc0 = np.array([seg.start[3:] for seg in arcs]).reshape(-1, 3)
        self.abc_rate = np.array([(seg.end[3:] - seg.start[3:]) / seg.full_length for seg in arcs]).reshape(-1, 3)

    def evaluate(self, row: np.ndarray, s: FloatArray) -> Evaluation:
        s_full = s + self.offset[row]
        scale = self.theta[row] / self.full_length[row]
        phi = s_full * scale
        cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
        u, v, n = self.u[row], self.v[row], self.normal[row]
        radius = self.radius[row][:, None]
        pitch = (self.h[row] / self.theta[row])[:, None]
        e_r = cos * u + sin * v
        e_t = -sin * u + cos * v
        m = len(s)
        x, dx, ddx = np.empty((m, 6)), np.empty((m, 6)), np.zeros((m, 6))
        x[:, :3] = self.center[row] + radius * e_r + pitch * phi[:, None] * n
        dx[:, :3] = (radius * e_t + pitch * n) * scale[:, None]
        ddx[:, :3] = -radius * e_r * (scale**2)[:, None]
        rate = self.abc_rate[row]
        x[:, 3:] = self.abc0[row] + s_full[:, None] * rate
        dx[:, 3:] = rate
        return x, dx, ddx


class BlendBatch:
    """All untrimmed blends of a path: their polynomials and arc-length tables as arrays."""

    def __init__(self, blends: list[Blend]) -> None:
        self.coefficients = np.array([seg.coefficients for seg in blends]).reshape(-1, 6, 6)
        self.velocity = np.array([seg._velocity for seg in blends]).reshape(-1, 5, 3)
        panels = np.array([len(seg._table.breaks) - 1 for seg in blends], dtype=np.int64)
        width = int(panels.max(initial=1)) + 1
        self.panels = panels
        self.breaks = np.ones((len(blends), width))
        self.cumulative = np.full((len(blends), width), np.inf)
        for r, seg in enumerate(blends):
            self.breaks[r, : panels[r] + 1] = seg._table.breaks
            self.cumulative[r, : panels[r] + 1] = seg._table.cumulative
        self.length = np.array([seg._table.length for seg in blends], dtype=float)

    def evaluate(self, row: np.ndarray, s: FloatArray) -> Evaluation:
        """Pose, x' and x'' (N, 6) at arc length s (N,) of blends ``row`` (N,), compiled
        (:func:`~contourfeed.path.batch_kernel.blend_evaluate`)."""
        m = len(s)
        x, dx, ddx = np.empty((m, 6)), np.empty((m, 6)), np.empty((m, 6))
        blend_evaluate(self.coefficients, self.velocity, self.breaks, self.cumulative, self.panels,
                       self.length, np.ascontiguousarray(row, dtype=np.int64),
                       np.ascontiguousarray(s, dtype=float), _NODES, _WEIGHTS, _NEWTON_ITERATIONS,
                       _NEWTON_TOLERANCE, x, dx, ddx)
        return x, dx, ddx
