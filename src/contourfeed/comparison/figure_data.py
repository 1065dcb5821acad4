"""The data behind the feed plot (Fig. 6) and the comparison plot (Fig. 7), with their CSV files.

The plots (:mod:`contourfeed.report.plots`) draw exactly these arrays, and the CSV written next to each
PNG holds them, so a figure can be checked (and redrawn) from numbers.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from contourfeed.planning.optimize import OptimizationResult
from contourfeed.topp import FeedProfile
from contourfeed.files import atomic_open

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: m/s -> m/min.
PER_MINUTE = 60.0


@dataclass(frozen=True)
class FeedPlotData:
    """Fig. 6: the step-1 boundary feed and the optimal feed against s, block boundaries marked.

    Attributes
    ----------
    s : ndarray (2N,)
        Both ends of every grid interval, in order (a join appears twice), m.
    line : ndarray of int (2N,)
        Source line of the interval's block.
    boundary_feed, max_velocity, optimal_feed : ndarray (2N,)
        Step-1 boundary feed (largest feed with sdd = 0), maximum-velocity curve and the
        optimal feed, m/s (``inf`` where no limit binds).
    block_s : ndarray (M + 1,)
        Block (segment) boundaries, m.
    block_line : ndarray of int (M,)
        Source line of every segment.
    program, machine : str
    duration : float
        Optimal duration, s.
    """

    s: FloatArray
    line: IntArray
    boundary_feed: FloatArray
    max_velocity: FloatArray
    optimal_feed: FloatArray
    block_s: FloatArray
    block_line: IntArray
    program: str
    machine: str
    duration: float

    def write_csv(self, path: str | Path, *, force: bool = False) -> Path:
        """Columns ``s_m, line, boundary_feed_m_per_min, max_velocity_m_per_min,
        optimal_feed_m_per_min`` (both ends of every interval; ``inf`` where unbounded)."""
        path = Path(path)
        with atomic_open(path, "w", force=force) as handle:
            writer = csv.writer(handle)
            writer.writerow(["s_m", "line", "boundary_feed_m_per_min", "max_velocity_m_per_min",
                             "optimal_feed_m_per_min"])
            for s, line, b, m, o in zip(self.s, self.line, self.boundary_feed, self.max_velocity, self.optimal_feed):
                writer.writerow([f"{s:.12g}", int(line), f"{b * PER_MINUTE:.9g}", f"{m * PER_MINUTE:.9g}",
                                 f"{o * PER_MINUTE:.9g}"])
        return path


def feed_plot_data(opt: OptimizationResult, curves: FeedProfile) -> FeedPlotData:
    """Fig. 6's data from the model-based result and its profile with step-1 curves."""
    lines = opt.path.segment_lines
    s = np.stack([curves.s[:-1], curves.s[1:]], axis=1).ravel()
    optimal = np.stack([curves.sd[:-1], curves.sd[1:]], axis=1).ravel()
    return FeedPlotData(s=s, line=np.repeat(lines[opt.grid.segment], 2), boundary_feed=curves.boundary_feed.ravel(),
                        max_velocity=curves.max_velocity.ravel(), optimal_feed=optimal,
                        block_s=np.asarray(opt.path.offsets, float), block_line=lines,
                        program=str(opt.program.source), machine=opt.machine.name, duration=float(curves.duration))


@dataclass(frozen=True)
class ComparisonPlotData:
    """Fig. 7: every method's executed feed against s and against time.

    Attributes
    ----------
    methods : tuple of str
    t, s, feed : dict of str to ndarray (K_m,)
        Servo samples of each method's execution: time (s), path parameter (m), feed (m/s).
    duration : dict of str to float
        Executed duration of each method, s.
    block_s : ndarray (M + 1,)
        Block boundaries, m.
    program, machine : str
    """

    methods: tuple[str, ...]
    t: dict[str, FloatArray]
    s: dict[str, FloatArray]
    feed: dict[str, FloatArray]
    duration: dict[str, float]
    block_s: FloatArray
    program: str
    machine: str

    def write_csv(self, path: str | Path, *, force: bool = False) -> Path:
        """Long format: ``method, t_s, s_m, feed_m_per_min`` at every servo sample of every method."""
        path = Path(path)
        with atomic_open(path, "w", force=force) as handle:
            writer = csv.writer(handle)
            writer.writerow(["method", "t_s", "s_m", "feed_m_per_min"])
            for name in self.methods:
                for t, s, f in zip(self.t[name], self.s[name], self.feed[name]):
                    writer.writerow([name, f"{t:.12g}", f"{s:.12g}", f"{f * PER_MINUTE:.9g}"])
        return path


def comparison_plot_data(comparison: object) -> ComparisonPlotData:
    """Fig. 7's data from a :class:`~contourfeed.comparison.Comparison` (methods that ran)."""
    ran = {name: m for name, m in comparison.methods.items() if m.check is not None}
    opt = comparison.optimization
    return ComparisonPlotData(
        methods=tuple(ran), t={n: m.check.execution.t for n, m in ran.items()},
        s={n: m.check.execution.s for n, m in ran.items()}, feed={n: m.check.execution.sd for n, m in ran.items()},
        duration={n: m.check.duration for n, m in ran.items()}, block_s=np.asarray(opt.path.offsets, float),
        program=str(opt.program.source), machine=opt.machine.name)
