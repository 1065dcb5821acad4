"""Execute a squared feed at the servo period against the exact machine model.

Any method's feed along a path (the model-based optimum, a conventional method's optimum, a
classical per-block profile, polynomials read back from an NC program) is a
:class:`~contourfeed.feedpoly.PiecewiseFeed` whose parts each lie inside one path segment. It
is stepped by the interpolator (:func:`contourfeed.execute.execute`, servo period T), and at
every servo sample, and at both ends of every part (one-sided, with the part's own polynomial
and segment, where the path acceleration jumps), the motion

    x(s),  xd = x' sd,  xdd = x' sdd + x'' sd^2

goes through the machine's exact inverse dynamics with friction and its Jacobian. Where the
path is at rest (sd = 0: the start, stops, the end) Coulomb friction takes its one-sided limit
in the direction the path moves next (or came from), the contract of the constraint rows
(docs/architecture.md): the sample is evaluated at a path speed of ``REST_SPEED`` instead of 0,
whose velocity terms are negligible. (The model's own value at qd = 0, zero friction, is the
mid-point of static friction's range, and a stop is measure-zero in time.) The utilisation of a limit is |value| / limit;
the largest over the run (and where it happens) is reported per kind: actuator ``force``,
actuator ``speed``, the programmed ``tool_feed`` (feed blocks only) and, where the machine has
them, actuator ``acceleration``. Nothing is clipped: a method that exceeds a limit shows a
utilisation above 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.execute import DEFAULT_PERIOD, Execution, execute
from contourfeed.feedpoly import PiecewiseFeed
from contourfeed.machines.base import Machine
from contourfeed.path import Path

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Samples per inverse-dynamics call (bounds the scratch memory).
CHUNK = 20000
#: Path speed (m/s) standing in for rest, so that Coulomb friction has its one-sided sign.
REST_SPEED = 1e-9


@dataclass(frozen=True)
class WorstPoint:
    """Where a limit's utilisation is largest.

    Attributes
    ----------
    utilization : float
        |value| / limit there.
    s : float
        Path parameter (m).
    t : float
        Time (s); NaN for a part-end sample (not on the servo clock).
    line : int
        Source line of the block.
    actuator : str
        Actuator name (``"tool"`` for the tool feed).
    """

    utilization: float
    s: float
    t: float
    line: int
    actuator: str

    def to_json_dict(self) -> dict[str, object]:
        return {"utilization": self.utilization, "s_m": self.s, "t_s": None if np.isnan(self.t) else self.t,
                "line": self.line, "actuator": self.actuator}


@dataclass(frozen=True)
class ExecutionCheck:
    """A feed executed against the exact model.

    Attributes
    ----------
    execution : Execution
        The servo samples (t, s, sd, sdd, part).
    force_utilization, speed_utilization : ndarray (M,)
        Largest |tau_j| / force_j and |qd_j| / speed_j over the actuators at every servo sample.
    worst : dict of str to WorstPoint
        The largest utilisation of every limit kind over servo samples and part ends.
    """

    execution: Execution
    force_utilization: FloatArray
    speed_utilization: FloatArray
    worst: dict[str, WorstPoint]

    @property
    def duration(self) -> float:
        """Executed duration (s)."""
        return self.execution.duration

    @property
    def max_utilization(self) -> dict[str, float]:
        """Largest utilisation per limit kind."""
        return {name: point.utilization for name, point in self.worst.items()}

    def within_limits(self, tolerance: float = 0.0) -> bool:
        """Whether every utilisation is at most 1 + tolerance."""
        return all(u <= 1.0 + tolerance for u in self.max_utilization.values())


def feed_from_profile(s: FloatArray, sd: FloatArray) -> PiecewiseFeed:
    """The exact piecewise squared feed of a solver profile: v = sd^2 linear on every interval.

    Parameters
    ----------
    s : ndarray (N + 1,)
        Grid (m), strictly increasing.
    sd : ndarray (N + 1,)
        Feed at the grid points (m/s).
    """
    v = np.asarray(sd, float) ** 2
    return PiecewiseFeed(np.asarray(s, float), np.stack([v[:-1], v[1:] - v[:-1]], axis=1))


def _motion(path: Path, s: FloatArray, segment: IntArray, sd: FloatArray, sdd: FloatArray
            ) -> tuple[FloatArray, FloatArray, FloatArray]:
    x, dx, ddx = path.evaluate(s, segment)
    xd = dx * np.where(sd > 0.0, sd, REST_SPEED)[:, None]
    xdd = dx * sdd[:, None] + ddx * (sd**2)[:, None]
    return x, xd, xdd


def _utilizations(machine: Machine, path: Path, s: FloatArray, segment: IntArray, sd: FloatArray,
                  sdd: FloatArray) -> dict[str, FloatArray]:
    """Per-sample, per-actuator utilisations (K, n) of force, speed (and acceleration)."""
    limits = machine.limits
    out: dict[str, list[FloatArray]] = {"force": [], "speed": []}
    if limits.acceleration is not None:
        out["acceleration"] = []
    for start in range(0, s.size, CHUNK):
        part = slice(start, start + CHUNK)
        x, xd, xdd = _motion(path, s[part], segment[part], sd[part], sdd[part])
        tau = machine.inverse_dynamics(x, xd, xdd, friction=True)
        _, qd, qdd = machine.actuator_motion(x, xd, xdd)
        out["force"].append(np.abs(tau) / limits.force)
        out["speed"].append(np.abs(qd) / limits.speed)
        if limits.acceleration is not None:
            out["acceleration"].append(np.abs(qdd) / limits.acceleration)
    return {name: np.concatenate(values) if values else np.zeros((0, len(limits.force)))
            for name, values in out.items()}


def check_execution(machine: Machine, path: Path, feed: PiecewiseFeed, part_segment: IntArray, *,
                    period: float = DEFAULT_PERIOD, tool_feed: FloatArray | None = None) -> ExecutionCheck:
    """Execute ``feed`` at the servo period and measure every limit on the exact model.

    Parameters
    ----------
    machine : Machine
    path : Path
        The path the feed runs along (global s in m).
    feed : PiecewiseFeed
        Squared feed (m/s)^2 over global s; every part inside one segment.
    part_segment : ndarray of int (K,)
        Path segment of every part.
    period : float
        Servo period (s).
    tool_feed : ndarray (M,), optional
        Programmed feed per path segment (m/s; ``inf`` or NaN for rapids); default the segments'
        ``feed``.

    Returns
    -------
    ExecutionCheck
    """
    part_segment = np.asarray(part_segment, np.int64)
    run = execute(feed, period)
    if tool_feed is None:
        tool_feed = np.array([np.inf if seg.feed is None else seg.feed for seg in path.segments])
    lines = np.fromiter((seg.line for seg in path.segments), np.int64, len(path))
    names = tuple(machine.actuator_names)

    # Servo samples, then both ends of every part with its own polynomial (one-sided).
    k = np.arange(feed.n_parts)
    ends_s = np.concatenate([feed.breaks[:-1], feed.breaks[1:]])
    ends_part = np.concatenate([k, k])
    value, slope = feed.evaluate(ends_s, ends_part)
    s = np.concatenate([run.s, ends_s])
    part = np.concatenate([np.asarray(run.part, np.int64), ends_part])
    sd = np.concatenate([run.sd, np.sqrt(np.maximum(value, 0.0))])
    sdd = np.concatenate([run.sdd, 0.5 * slope])
    t = np.concatenate([run.t, np.full(ends_s.size, np.nan)])
    segment = part_segment[part]
    per_kind = _utilizations(machine, path, s, segment, sd, sdd)
    with np.errstate(invalid="ignore", divide="ignore"):
        feed_use = np.where(np.isfinite(tool_feed[segment]), sd / tool_feed[segment], 0.0)
    per_kind["tool_feed"] = feed_use[:, None]

    worst = {}
    for name, values in per_kind.items():
        flat = int(np.argmax(values))
        i, j = np.unravel_index(flat, values.shape)
        worst[name] = WorstPoint(float(values[i, j]), float(s[i]), float(t[i]), int(lines[segment[i]]),
                                 "tool" if name == "tool_feed" else names[j])
    m = run.s.size
    return ExecutionCheck(execution=run, force_utilization=per_kind["force"][:m].max(axis=1),
                          speed_utilization=per_kind["speed"][:m].max(axis=1), worst=worst)
