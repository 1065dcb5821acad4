"""Third-order limits (tool jerk, actuator force rate) and the path terms they need.

Shared by the optimiser (:mod:`contourfeed.planning.third_order`, the rows) and the
verification (:mod:`contourfeed.execution.rates`, the executed profile):

- :class:`ThirdOrderLimits` and :func:`resolve_limits`: the limits in force, from arguments
  or the machine's ``limits.jerk`` / ``limits.force_rate``;
- :func:`term_derivatives`: the path dynamics m, b, g, q', q'' at samples and m', b', g'
  (d/ds) by three-point differences of the exact path dynamics along the segment (step
  :data:`DERIVATIVE_STEP`, central inside the segment, one-sided of second order within it
  at its ends; error O(step^2)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.dynamics.intervals import evaluate_points
from contourfeed.errors import ConfigurationError
from contourfeed.machines.base import Machine
from contourfeed.path import Path

FloatArray = NDArray[np.float64]

#: Step of the differences of m, b, g along s (m; rad on rotary-only segments).
DERIVATIVE_STEP = 1e-5

#: Tool-space axes of a jerk limit, in the order of ``ThirdOrderLimits.jerk``.
AXES = ("X", "Y", "Z", "A", "B", "C")

__all__ = ["AXES", "DERIVATIVE_STEP", "ThirdOrderLimits", "resolve_limits", "term_derivatives"]


@dataclass(frozen=True)
class ThirdOrderLimits:
    """Tool jerk (6,) in m/s^3, rad/s^3 (``inf``: none) and force rate (n,) in N/s, each optional."""

    jerk: FloatArray | None = None
    force_rate: FloatArray | None = None

    @property
    def active(self) -> bool:
        return self.jerk is not None or self.force_rate is not None


def resolve_limits(machine: Machine, jerk: float | list[float] | FloatArray | None,
                   force_rate: float | list[float] | FloatArray | None) -> ThirdOrderLimits:
    """The limits in force: the arguments (SI; jerk one value for X Y Z, 3 or 6 values; force
    rate one value or one per actuator) where given, else the machine's."""
    n = len(machine.actuator_names)
    out_jerk = machine.limits.jerk
    if jerk is not None:
        value = np.atleast_1d(np.asarray(jerk, dtype=float))
        if value.size not in (1, 3, 6) or not np.all(value > 0) or np.any(np.isnan(value)):
            raise ConfigurationError(f"jerk: expected 1, 3 or 6 positive values (X Y Z [A B C]) from --jerk or "
                                     f"limits.jerk; got {value.tolist()}")
        out_jerk = np.full(6, np.inf)
        out_jerk[:3] = value[:3] if value.size > 1 else value[0]
        if value.size == 6:
            out_jerk[3:] = value[3:]
    out_rate = machine.limits.force_rate
    if force_rate is not None:
        value = np.atleast_1d(np.asarray(force_rate, dtype=float))
        if value.size not in (1, n) or not np.all(value > 0) or np.any(np.isnan(value)):
            raise ConfigurationError(
                f"force rate: expected 1 or {n} positive values (N/s), one per actuator of {machine.name} "
                f"({', '.join(machine.actuator_names)}), from --force-rate or limits.force_rate; got {value.tolist()}")
        out_rate = np.broadcast_to(value, (n,)).astype(float)
    return ThirdOrderLimits(out_jerk, out_rate)


def term_derivatives(machine: Machine, path: Path, s: FloatArray, seg: NDArray[np.int64],
                     source: str | None = None, condition: float | None = None) -> dict[str, FloatArray]:
    """m, b, g, dq, ddq at (s, seg) and their s-derivatives dm, db, dg, each (K, n).

    Parameters
    ----------
    machine : Machine
    path : Path
    s : ndarray (K,)
        Global path parameter (m).
    seg : ndarray of int (K,)
        Segment of every sample (a join point may be evaluated with either neighbour).
    source : str, optional
        File name for error messages.
    condition : float, optional
        Jacobian condition limit of :func:`contourfeed.dynamics.reduction.path_dynamics`.

    Returns
    -------
    dict of str to ndarray (K, n)
        ``m``, ``b``, ``g``, ``dq``, ``ddq`` (the terms of
        :func:`contourfeed.dynamics.intervals.evaluate_points`) and ``dm``, ``db``, ``dg``
        (per m) by three-point differences inside the segment (see the module docstring).
    """
    local = s - path.offsets[seg]
    length = path.offsets[seg + 1] - path.offsets[seg]
    step = np.minimum(DERIVATIVE_STEP, 0.25 * length)
    back, ahead = local >= step, local + step <= length
    o1 = np.where(back & ahead, -1.0, np.where(ahead, 1.0, -1.0))
    o2 = np.where(back & ahead, 1.0, np.where(ahead, 2.0, -2.0))
    keys = dict(source=source, jacobian_condition_limit=condition)
    f0 = evaluate_points(machine, path, s, seg, **keys)
    f1 = evaluate_points(machine, path, s + o1 * step, seg, **keys)
    f2 = evaluate_points(machine, path, s + o2 * step, seg, **keys)
    w0 = (-(o1 + o2) / (o1 * o2) / step)[:, None]
    w1 = (o2 / (o1 * (o2 - o1)) / step)[:, None]
    w2 = (-o1 / (o2 * (o2 - o1)) / step)[:, None]
    out = dict(f0)
    for name in ("m", "b", "g"):
        out["d" + name] = w0 * f0[name] + w1 * f1[name] + w2 * f2[name]
    return out
