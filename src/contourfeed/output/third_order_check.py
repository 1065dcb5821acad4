"""Tool jerk and actuator force rate of a fitted squared-feed polynomial, for the feed fit.

Under third-order limits (:mod:`contourfeed.planning.third_order`) the fit
(:mod:`contourfeed.output.fit`) keeps, besides the second-order limits, every jerk and
force-rate row on its dense samples.  With ``P(s)`` the squared feed, ``sd = sqrt(P)``,
``sdd = u = P'/2`` and ``sddd = sd w`` with ``w = P''/2`` (' = d/ds), each row is

    y = sqrt(P) (A w + B u + C P + D) + E u + F P

(tool jerk per axis: ``A = x'``, ``B = 3 x''``, ``C = x'''``, ``D = E = F = 0``; actuator
force rate without the Coulomb step: ``A = m``, ``B = m' + 2 b``, ``C = b'``, ``D = g'``,
``E = c``, ``F = c'``, the terms of :func:`contourfeed.planning.third_order.product_rows`),
evaluated at the samples themselves with the geometry of the part's own segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.machines.base import Machine
from contourfeed.path import Path
from contourfeed.path.third_derivative import path_third_derivative
from contourfeed.dynamics.third_order import ThirdOrderLimits, term_derivatives

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ThirdOrderTerms:
    """Coefficients of the rows at K samples (R rows each): A..F (K, R) and the limits (R,)."""

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    E: FloatArray
    F: FloatArray
    limit: FloatArray

    def values(self, v: FloatArray, u: FloatArray, w: FloatArray) -> FloatArray:
        """The rows' values (K, R) for P = v, u = P'/2, w = P''/2 (each (K,))."""
        root = np.sqrt(np.maximum(v, 0.0))[:, None]
        return (root * (self.A * w[:, None] + self.B * u[:, None] + self.C * v[:, None] + self.D)
                + self.E * u[:, None] + self.F * v[:, None])

    def utilisation(self, v: FloatArray, u: FloatArray, w: FloatArray) -> FloatArray:
        """|row| / limit (K, R)."""
        return np.abs(self.values(v, u, w)) / self.limit


class ThirdOrderChecker:
    """The rows of :class:`ThirdOrderTerms` at any samples of a path.

    Parameters
    ----------
    machine, path : the optimised program's
    limits : ThirdOrderLimits
        Tool jerk (6,) and force rate (n,), either may be None; ``inf`` entries are no limit.
    source : str, optional
        Program file for error messages.
    """

    def __init__(self, machine: Machine, path: Path, limits: ThirdOrderLimits, source: str | None = None) -> None:
        self.machine, self.path, self.limits, self.source = machine, path, limits, source
        self._jerk_axes = (np.flatnonzero(np.isfinite(limits.jerk)) if limits.jerk is not None
                           else np.zeros(0, np.int64))
        self._rate = limits.force_rate is not None

    def terms(self, s: FloatArray, segment: NDArray[np.int64]) -> ThirdOrderTerms:
        """The rows at samples ``s`` (K,) m, each on its path ``segment`` (K,)."""
        parts: list[tuple[FloatArray, ...]] = []
        k = s.size
        if self._jerk_axes.size:
            axes = self._jerk_axes
            _, dx, ddx = self.path.evaluate(s, segment)
            dddx = path_third_derivative(self.path, s, segment)
            zero = np.zeros((k, axes.size))
            parts.append((dx[:, axes], 3.0 * ddx[:, axes], dddx[:, axes], zero, zero, zero,
                          np.asarray(self.limits.jerk, dtype=float)[axes]))
        if self._rate:
            d = term_derivatives(self.machine, self.path, s, segment, self.source, None)
            viscous = np.asarray(self.machine.friction.viscous, dtype=float)
            parts.append((d["m"], d["dm"] + 2.0 * d["b"], d["db"], d["dg"], viscous * d["dq"],
                          viscous * d["ddq"], np.asarray(self.limits.force_rate, dtype=float)))
        if not parts:
            empty = np.zeros((k, 0))
            return ThirdOrderTerms(empty, empty, empty, empty, empty, empty, np.zeros(0))
        stacked = [np.concatenate([p[i] for p in parts], axis=1) for i in range(6)]
        return ThirdOrderTerms(*stacked, limit=np.concatenate([p[6] for p in parts]))


__all__ = ["ThirdOrderChecker", "ThirdOrderTerms"]
