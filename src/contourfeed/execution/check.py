"""Execute any method's squared feed at the servo period against the exact machine model.

A method's feed along a path (the model-based optimum, a conventional method's optimum, a
classical per-block profile) is a :class:`~contourfeed.execution.feedpoly.PiecewiseFeed` whose parts each
lie inside one path segment. :func:`check_execution` steps it as the interpolator does
(:func:`contourfeed.execution.interpolator.execute`) and measures every limit at every servo step with the
verifier's own measurement (:func:`contourfeed.execution.verify.measure_execution`: exact inverse
dynamics with friction, Coulomb at rest with the sign of the motion that starts or ends there),
so the comparison and ``contourfeed verify`` judge feeds by the same rule. Nothing is clipped: a
feed that exceeds a limit shows a utilisation above 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.dynamics.third_order import ThirdOrderLimits
from contourfeed.execution.interpolator import DEFAULT_PERIOD, Execution, execute
from contourfeed.execution.feedpoly import PiecewiseFeed
from contourfeed.machines.base import Machine
from contourfeed.path import Path
from contourfeed.execution.verify import LimitPeak, measure_execution

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class ExecutionCheck:
    """A feed executed against the exact model.

    Attributes
    ----------
    execution : Execution
        The servo steps (t, s, sd, sdd, part).
    peaks : dict of str to LimitPeak
        Largest utilisation of ``tool_feed``, ``actuator_speed``, ``actuator_force`` (and
        ``actuator_acceleration``) with its place.
    """

    execution: Execution
    peaks: dict[str, LimitPeak]

    @property
    def duration(self) -> float:
        """Executed duration of the motion (s)."""
        return self.execution.duration

    @property
    def max_utilization(self) -> dict[str, float]:
        """Largest utilisation per limit."""
        return {name: peak.value for name, peak in self.peaks.items()}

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


def check_execution(machine: Machine, path: Path, feed: PiecewiseFeed, part_segment: IntArray, *,
                    period: float = DEFAULT_PERIOD, tool_feed: FloatArray | None = None,
                    third_order: ThirdOrderLimits | None = None) -> ExecutionCheck:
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
        Programmed feed per path segment (m/s; ``inf`` for rapids); default the segments' ``feed``.
    third_order : ThirdOrderLimits, optional
        Tool jerk and force-rate limits: adds ``tool_jerk`` and ``actuator_force_rate``
        (:mod:`contourfeed.execution.rates`); default none.
    """
    part_segment = np.asarray(part_segment, np.int64)
    if tool_feed is None:
        tool_feed = path.segment_feeds
    lines = path.segment_lines
    run = execute(feed, period)
    peaks = measure_execution(machine, path, run, part_segment, lines[part_segment], np.asarray(tool_feed, float),
                              feed=feed, third_order=third_order)
    return ExecutionCheck(execution=run, peaks=peaks)
