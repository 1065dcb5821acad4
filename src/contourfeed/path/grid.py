"""The optimisation grid: per-segment point density and points where an actuator reverses.

Every grid interval lies inside one path segment, so its rows can be evaluated one-sided with
that segment's own geometry (a join point is the end of one interval and the start of the next,
each evaluated with its own segment). The density is chosen per segment:

    n = clip(ceil(max(L / spacing, turn / max_turn)), min_intervals, max_intervals)

with L the segment length (m; rad for a rotary-only segment, with ``rotary_spacing``) and
``turn`` an estimate of its total tangent turn (L times the largest curvature of three samples),
so that short blocks still get ``min_intervals`` intervals, curved ones get points in proportion
to their turn and long straight ones are not oversampled. ``max_points`` caps the total by
widening the spacing uniformly.

Points where q'_j(s) = 0 (an actuator reverses) are inserted afterwards
(:func:`insert_reversals`), located by bracketing a sign change of q'_j between the ends of an
interval and a few safeguarded Newton steps on q'_j with q''_j, vectorised over all brackets:
then Coulomb friction has one sign inside every interval.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import ConfigurationError, ResourceLimitError
from contourfeed.path import Path

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Default largest grid spacing along a segment (m).
DEFAULT_SPACING = 2e-3
#: Default largest grid spacing along a rotary-only segment (rad).
DEFAULT_ROTARY_SPACING = 0.01
#: Default largest tangent turn per interval (rad).
DEFAULT_MAX_TURN = 0.1
#: Intervals per segment: at least / at most.
DEFAULT_MIN_INTERVALS = 2
DEFAULT_MAX_INTERVALS = 400
#: Newton steps when locating a reversal point.
REVERSAL_STEPS = 8


@dataclass(frozen=True)
class Grid:
    """Grid points along a path and the segment of every interval.

    Attributes
    ----------
    s : ndarray (N + 1,)
        Increasing global path parameter of the grid points (m; rad along rotary-only segments).
    segment : ndarray of int (N,)
        Path segment of every interval [s_k, s_k+1].
    segment_start : ndarray of int (M + 1,)
        Grid index of the start of every segment (and N at the end): the join points.
    reversals : int
        Number of points inserted where an actuator reverses.
    """

    s: FloatArray
    segment: IntArray
    segment_start: IntArray
    reversals: int = 0

    @property
    def n_intervals(self) -> int:
        """N."""
        return int(self.segment.size)

    def ends(self) -> tuple[FloatArray, IntArray]:
        """Both ends of every interval with the interval's own segment: s (N, 2), segment (N,)."""
        return np.stack([self.s[:-1], self.s[1:]], axis=1), self.segment


def intervals_per_segment(
    path: Path,
    *,
    spacing: float = DEFAULT_SPACING,
    rotary_spacing: float = DEFAULT_ROTARY_SPACING,
    max_turn: float = DEFAULT_MAX_TURN,
    min_intervals: int = DEFAULT_MIN_INTERVALS,
    max_intervals: int = DEFAULT_MAX_INTERVALS,
) -> IntArray:
    """Number of grid intervals of every segment (M,), see the module docstring."""
    for name, value in (("spacing", spacing), ("rotary_spacing", rotary_spacing), ("max_turn", max_turn)):
        if not value > 0:
            raise ConfigurationError(f"grid: {name} must be positive (got {value!r})")
    if not 1 <= min_intervals <= max_intervals:
        raise ConfigurationError(f"grid: need 1 <= min_intervals <= max_intervals (got {min_intervals}, {max_intervals})")
    m = len(path)
    lengths = path.lengths
    rotary = np.array([seg.rotary_only for seg in path.segments], dtype=bool)
    # Curvature of the translation at start, middle and end of every segment (vectorised).
    index = np.repeat(np.arange(m), 3)
    local = (np.tile([0.0, 0.5, 1.0], m)) * np.repeat(lengths, 3)
    _, dx, ddx = path.evaluate(path.offsets[index] + local, index)
    curvature = np.linalg.norm(ddx[:, :3], axis=1).reshape(m, 3).max(axis=1)
    curvature = np.where(rotary, 0.0, curvature)
    turn = lengths * curvature
    by_length = lengths / np.where(rotary, rotary_spacing, spacing)
    wanted = np.ceil(np.maximum(by_length, turn / max_turn))
    return np.clip(wanted, min_intervals, max_intervals).astype(np.int64)


def build_grid(
    path: Path,
    *,
    spacing: float = DEFAULT_SPACING,
    rotary_spacing: float = DEFAULT_ROTARY_SPACING,
    max_turn: float = DEFAULT_MAX_TURN,
    min_intervals: int = DEFAULT_MIN_INTERVALS,
    max_intervals: int = DEFAULT_MAX_INTERVALS,
    max_points: int | None = None,
) -> Grid:
    """Uniform points inside every segment, with the counts of :func:`intervals_per_segment`.

    Parameters
    ----------
    path : Path
    spacing, rotary_spacing, max_turn, min_intervals, max_intervals
        See the module docstring (m, rad, rad, counts).
    max_points : int, optional
        Cap on the number of grid points: the spacing and turn limits are widened until the
        grid fits (at least ``min_intervals`` per segment are kept).

    Raises
    ------
    ResourceLimitError
        If ``max_points`` is below ``min_intervals`` points per segment.
    """
    if len(path) == 0:
        raise ConfigurationError("grid: the path has no segments (no motion of non-zero length)")
    counts = intervals_per_segment(path, spacing=spacing, rotary_spacing=rotary_spacing, max_turn=max_turn,
                                   min_intervals=min_intervals, max_intervals=max_intervals)
    if max_points is not None:
        floor = min_intervals * len(path) + 1
        if max_points < floor:
            raise ResourceLimitError(
                f"grid: max_points {max_points} is below {min_intervals} intervals for each of "
                f"{len(path)} segments ({floor} points)")
        widen = 1.0
        while counts.sum() + 1 > max_points:
            widen *= 1.25
            counts = intervals_per_segment(path, spacing=spacing * widen, rotary_spacing=rotary_spacing * widen,
                                           max_turn=max_turn * widen, min_intervals=min_intervals,
                                           max_intervals=max_intervals)
    total = int(counts.sum())
    segment = np.repeat(np.arange(len(path), dtype=np.int64), counts)
    start = np.concatenate(([0], np.cumsum(counts))).astype(np.int64)
    # Local fraction j / n of interval j within its segment.
    fraction = (np.arange(total) - start[segment]) / counts[segment]
    s = np.empty(total + 1)
    s[:-1] = path.offsets[segment] + fraction * path.lengths[segment]
    s[-1] = path.offsets[-1]
    s[start[:-1]] = path.offsets[:-1]  # joins exactly on the offsets
    return Grid(s=s, segment=segment, segment_start=start)


SlopeFunction = Callable[[FloatArray, IntArray], tuple[FloatArray, FloatArray]]
"""``f(s (K,), segment (K,)) -> (q' (K, n), q'' (K, n))`` at global s with the given segment."""


def find_reversals(
    s0: FloatArray, s1: FloatArray, segment: IntArray, f0: FloatArray, f1: FloatArray,
    actuator: IntArray, slopes: SlopeFunction, steps: int = REVERSAL_STEPS,
) -> FloatArray:
    """Roots of q'_j inside brackets [s0, s1] where q'_j(s0) = f0 and q'_j(s1) = f1 differ in sign.

    Regula falsi start, then Newton steps (q''_j is the derivative of q'_j); where a Newton
    step leaves the current bracket (which shrinks with every evaluation) a secant step, else
    bisection. Vectorised over the K brackets; returns the best point of each (K,).
    """
    lo, hi, flo, fhi = s0.copy(), s1.copy(), f0.copy(), f1.copy()
    rows = np.arange(s0.size)
    x = lo - flo * (hi - lo) / (fhi - flo)
    best, best_f = x.copy(), np.full(x.size, np.inf)
    for _ in range(steps):
        x = np.clip(x, lo, hi)
        dq, ddq = slopes(x, segment)
        fx, dfx = dq[rows, actuator], ddq[rows, actuator]
        better = np.abs(fx) < best_f
        best, best_f = np.where(better, x, best), np.where(better, np.abs(fx), best_f)
        same = np.sign(fx) == np.sign(flo)
        lo, flo = np.where(same, x, lo), np.where(same, fx, flo)
        hi, fhi = np.where(same, hi, x), np.where(same, fhi, fx)
        newton = x - fx / np.where(dfx != 0.0, dfx, np.inf)
        secant = lo - flo * (hi - lo) / np.where(fhi != flo, fhi - flo, np.inf)
        inside = (newton >= lo) & (newton <= hi) & np.isfinite(newton)
        fallback = np.where((secant > lo) & (secant < hi), secant, 0.5 * (lo + hi))
        x = np.where(inside, newton, fallback)
    return best


def insert_reversals(grid: Grid, dq_ends: FloatArray, slopes: SlopeFunction,
                     *, steps: int = REVERSAL_STEPS) -> tuple[Grid, IntArray, FloatArray]:
    """Insert the points where some q'_j changes sign inside an interval.

    Parameters
    ----------
    grid : Grid
    dq_ends : ndarray (N, 2, n)
        q' at both ends of every interval (one-sided).
    slopes : callable
        ``(s, segment) -> (q', q'')`` of shape (K, n) each.

    Returns
    -------
    grid : Grid
        With the new points (interval k split into two intervals of the same segment). Several
        reversals inside one interval (of different actuators) are all inserted, in order.
    split : ndarray of int (R,)
        Index (in the old grid) of the interval each new point splits, sorted.
    roots : ndarray (R,)
        The new points' s, sorted within each interval.
    """
    sign = np.sign(dq_ends)
    crossing = (sign[:, 0, :] * sign[:, 1, :]) < 0
    k, j = np.nonzero(crossing)
    if k.size == 0:
        return grid, np.zeros(0, np.int64), np.zeros(0)
    s0, s1 = grid.s[k], grid.s[k + 1]
    roots = find_reversals(s0, s1, grid.segment[k], dq_ends[k, 0, j], dq_ends[k, 1, j], j.astype(np.int64),
                           slopes, steps)
    # Keep roots strictly inside their interval and distinct within it.
    width = s1 - s0
    roots = np.clip(roots, s0 + 1e-9 * width, s1 - 1e-9 * width)
    # An interval narrower than ~1e9 ulps (refined next to a micrometre block) may have no
    # float strictly inside at that margin: it keeps its ends (the sign error spans < 1e-10 m).
    inside = (roots > s0) & (roots < s1)
    k, roots, width = k[inside], roots[inside], width[inside]
    if k.size == 0:
        return grid, np.zeros(0, np.int64), np.zeros(0)
    order = np.lexsort((roots, k))
    k, roots = k[order], roots[order]
    keep = np.ones(k.size, bool)
    keep[1:] = ~((k[1:] == k[:-1]) & (roots[1:] - roots[:-1] <= 1e-9 * width[order][1:]))
    k, roots = k[keep], roots[keep]
    s = np.insert(grid.s, k + 1, roots)
    segment = np.insert(grid.segment, k + 1, grid.segment[k])
    start = grid.segment_start + np.searchsorted(k, grid.segment_start, side="left")
    return Grid(s=s, segment=segment, segment_start=start, reversals=grid.reversals + int(k.size)), k, roots


#: Finest spacing next to a point where the feed is bounded (m; rad on rotary-only segments).
DEFAULT_FINEST_SPACING = 1e-6


def refine_near(grid: Grid, points: IntArray, *, finest: float = DEFAULT_FINEST_SPACING) -> Grid:
    """Add points geometrically (halving) towards the given grid points from both sides.

    Next to a stop (or a corner-feed bound) the true profile reaches the feed within the
    acceleration distance v^2 / (2 a), often micrometres at low feeds; an interval of constant
    path acceleration longer than that would spread the speed-up over the whole interval (an
    extra time of up to spacing / feed per side). Points at distances spacing * 2^-i from the
    bounded point, down to ``finest``, keep that error below ``finest / feed``.

    Parameters
    ----------
    grid : Grid
    points : ndarray of int (P,)
        Grid indices of the bounded points (the path's start and end included by the caller).
    finest : float
        Smallest distance of an added point from its bounded point.
    """
    if not finest > 0:
        raise ConfigurationError(f"grid: finest spacing must be positive (got {finest!r})")
    points = np.unique(np.asarray(points, dtype=np.int64))
    new_s, new_segment = [], []
    for side in (-1, 1):  # the interval before (-1) and after (+1) each point
        k = points - 1 if side < 0 else points
        k = k[(k >= 0) & (k < grid.n_intervals)]
        anchor = grid.s[k + 1] if side < 0 else grid.s[k]
        width = grid.s[k + 1] - grid.s[k]
        count = np.maximum(np.ceil(np.log2(np.maximum(width / finest, 1.0))).astype(np.int64), 0)
        j = np.repeat(np.arange(k.size), count)
        level = np.arange(j.size) - np.repeat(np.cumsum(count) - count, count) + 1
        new_s.append(anchor[j] + side * width[j] * 0.5**level)
        new_segment.append(grid.segment[k][j])
    s_add = np.concatenate(new_s)
    seg_add = np.concatenate(new_segment)
    # Each new point lies strictly inside an old interval; insert keeping the order.
    where = np.searchsorted(grid.s, s_add, side="right") - 1
    order = np.lexsort((s_add, where))
    s_add, seg_add, where = s_add[order], seg_add[order], where[order]
    keep = np.ones(s_add.size, bool)
    keep[1:] = s_add[1:] > s_add[:-1]
    s_add, seg_add, where = s_add[keep], seg_add[keep], where[keep]
    s = np.insert(grid.s, where + 1, s_add)
    segment = np.insert(grid.segment, where + 1, seg_add)
    start = grid.segment_start + np.searchsorted(where, grid.segment_start, side="left")
    return Grid(s=s, segment=segment, segment_start=start, reversals=grid.reversals)


def insert_points(grid: Grid, points: FloatArray) -> Grid:
    """The grid with points added inside its intervals (a local refinement).

    Parameters
    ----------
    grid : Grid
    points : ndarray (P,)
        Global s (m); any order. A point on a grid point or outside the grid is ignored; a point
        inside interval k belongs to that interval's segment (it splits the interval in two).
    """
    points = np.unique(np.asarray(points, dtype=float))
    where = np.searchsorted(grid.s, points, side="right") - 1
    inside = (where >= 0) & (where < grid.n_intervals)
    inside[inside] &= points[inside] > grid.s[where[inside]]
    points, where = points[inside], where[inside]
    if points.size == 0:
        return grid
    s = np.insert(grid.s, where + 1, points)
    segment = np.insert(grid.segment, where + 1, grid.segment[where])
    start = grid.segment_start + np.searchsorted(where, grid.segment_start, side="left")
    return Grid(s=s, segment=segment, segment_start=start, reversals=grid.reversals)
