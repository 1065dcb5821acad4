"""Exact arc-length parameterisation of a smooth parametric curve.

A curve given in a parameter ``t`` (a spiral arc's angle, a blend's polynomial parameter) is
turned into a function of its arc length ``s`` by a table of cumulative lengths at panel
breakpoints (Gauss-Legendre quadrature per panel, panels doubled until the total converges
to ``1e-15`` relative) and, for each requested ``s``, Newton's method on
``s(t) - s = 0`` started from the table's linear interpolation. Both the quadrature and the
inversion converge to machine precision, so ``x(t(s))`` is an arc-length parameterisation to
about ``1e-13`` relative (|x'| = 1 to 1e-15 by construction), enough for finite-difference
checks at ``1e-7``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import GeometryError

FloatArray = NDArray[np.float64]

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
_MAX_PANELS = 1024
_NEWTON_ITERATIONS = 40
_NEWTON_TOLERANCE = 1e-8
"""Newton takes a last step once |s(t) - s| <= this times the curve length: with quadratic
convergence (the speed varies by O(1) over the parameter range) that step leaves an error of
order 1e-16 of the length."""


def _subdivide(base: FloatArray, count: int) -> FloatArray:
    """The breakpoints ``base`` (K+1,) with every interval split into ``count`` equal panels."""
    steps = np.linspace(0.0, 1.0, count + 1)[:-1]
    inner = (base[:-1, None] + (base[1:] - base[:-1])[:, None] * steps[None, :]).ravel()
    return np.concatenate((inner, base[-1:]))


class ArcLengthTable:
    """Cumulative arc length of a curve with speed ``|dx/dt| > 0`` on ``[t0, t1]``.

    Parameters
    ----------
    speed : callable
        ``speed(t) -> |dx/dt|`` (translational part), vectorised over any array shape, in m
        per unit of ``t``; must be positive on ``[t0, t1]``.
    t0, t1 : float
        Parameter range, ``t0 < t1``.
    knots : array_like, optional
        Parameters where the speed is not smooth (a NURBS's knots): panel ends.
    """

    def __init__(self, speed: Callable[[FloatArray], FloatArray], t0: float, t1: float,
                 knots: FloatArray | None = None) -> None:
        self._speed = speed
        # ``knots``: parameters inside (t0, t1) where the speed is not smooth (a spline's knots);
        # panels never straddle them, so the quadrature converges as on a smooth curve
        inner = np.unique(np.asarray([] if knots is None else knots, dtype=float))
        base = np.concatenate(([t0], inner[(inner > t0) & (inner < t1)], [t1]))
        panels = 4
        while True:
            # this table (panels) and the next finer one (2 panels) in one quadrature call
            coarse = _subdivide(base, panels // (len(base) - 1) or 1) if len(base) > 2 else np.linspace(t0, t1, panels + 1)
            panels = len(coarse) - 1
            fine = _subdivide(base, 2 * panels // (len(base) - 1)) if len(base) > 2 else np.linspace(t0, t1, 2 * panels + 1)
            both = self._integral(np.concatenate((coarse[:-1], fine[:-1])), np.concatenate((coarse[1:], fine[1:])))
            total, finer = both[:panels].sum(), both[panels:]
            breaks, lengths, panels = fine, finer, 2 * panels
            if abs(finer.sum() - total) <= 1e-15 * finer.sum() or panels >= _MAX_PANELS:
                break
        if not np.all(lengths > 0.0):
            raise GeometryError("curve with a stationary point: its arc length cannot parameterise it")
        self.breaks: FloatArray = breaks
        self.cumulative: FloatArray = np.concatenate(([0.0], np.cumsum(lengths)))
        self.length = float(self.cumulative[-1])

    @classmethod
    def from_table(
        cls, speed: Callable[[FloatArray], FloatArray], breaks: FloatArray, cumulative: FloatArray
    ) -> ArcLengthTable:
        """A table computed elsewhere (e.g. for many curves at once) with the same accuracy."""
        table = object.__new__(cls)
        table._speed = speed
        table.breaks = breaks
        table.cumulative = cumulative
        table.length = float(cumulative[-1])
        return table

    def _integral(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Gauss-Legendre integral of the speed over [a, b], elementwise; a, b (N,)."""
        half = 0.5 * (b - a)
        nodes = (0.5 * (a + b))[:, None] + half[:, None] * _NODES[None, :]
        return half * (self._speed(nodes) @ _WEIGHTS)

    def s_of_t(self, t: FloatArray) -> FloatArray:
        """Arc length from ``t0`` to ``t`` (N,) in m."""
        t = np.asarray(t, dtype=float)
        panel = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, len(self.breaks) - 2)
        return self.cumulative[panel] + self._integral(self.breaks[panel], t)

    def t_of_s(self, s: FloatArray) -> FloatArray:
        """The parameter at arc length ``s`` (N,), in ``[t0, t1]``; ``s`` is clipped to [0, length]."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        panel = np.clip(np.searchsorted(self.cumulative, s, side="right") - 1, 0, len(self.breaks) - 2)
        t_lo, t_hi = self.breaks[panel], self.breaks[panel + 1]
        s_lo, s_hi = self.cumulative[panel], self.cumulative[panel + 1]
        t = t_lo + (s - s_lo) / (s_hi - s_lo) * (t_hi - t_lo)
        tolerance = _NEWTON_TOLERANCE * self.length
        active = np.arange(len(s))
        for _ in range(_NEWTON_ITERATIONS):  # Newton on the samples not yet converged
            a = t[active]
            residual = s_lo[active] + self._integral(t_lo[active], a) - s[active]
            t[active] = np.clip(a - residual / self._speed(a), t_lo[active], t_hi[active])
            active = active[np.abs(residual) > tolerance]
            if active.size == 0:
                break
        return t
