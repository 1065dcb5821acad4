"""Which corner strategy applies at each block transition, from the program's own path control.

The program decides, per join, as LinuxCNC does (the path control of the block *before* the
join); the API and the CLI can override:

- G64 P tol: the corner is replaced by a smoothing block within tol (``blend_tolerance``
  overrides tol; G64 without P uses :data:`contourfeed.path.DEFAULT_BLEND_TOLERANCE`);
- G61 (exact path, LinuxCNC: "moves will slow or stop as needed to reach every programmed
  point; if two sequential moves are exactly co-linear movement will not stop"): no smoothing;
  the feed at a corner is bounded by the corner feed (default 0: a stop; the paper's first
  strategy with ``corner_feed`` > 0), tangent joins run through;
- G61.1 (exact stop, LinuxCNC: "movement will stop at the end of each programmed segment"):
  no smoothing and a stop (sd = 0) at the end of every block, tangent joins included, whatever
  the corner feed;
- ``exact_stop``: every block is treated as G61.1 (no smoothing, a stop at every block end);
- under jerk or force-rate limits (``curvature_continuous``) a tangent join whose curvature
  jumps is an infinite jerk at any non-zero feed: under G64 it is replaced by a
  curvature-continuous transition within the tolerance (a G2 smoothing block, as at corners),
  under G61 (and where no transition fits, e.g. G64 P0) the feed stops there
  (reason ``"curvature jump"``); G61.1 stops at every block end anyway;
- rapids (G0) run as fast as the machine allows and stop at both ends, unless
  ``blend_rapids`` (then their corners are smoothed like any G64 corner);
- an event that stops the motion (dwell, M0/M1, program end, tool change, spindle command:
  :attr:`contourfeed.nc.Event.stops_motion`) forces sd = 0 at its place on the path; no
  smoothing block crosses it.

A change of programmed feed needs no bound here: the rows at both ends of the intervals meeting
at a join are evaluated with each side's own feed, so the join point keeps the lower of the two
and the feed has no step. Corners left on the smoothed path that no rule above covers (a G64
corner that could not be blended, e.g. a near-reversal) get the corner feed as well; a change
between rotary-only and translating motion (the path parameter changes its unit) always stops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contourfeed.errors import ConfigurationError
from contourfeed.nc.program import Event, Motion, Program
from contourfeed.path import DEFAULT_BLEND_TOLERANCE, Join, Path, Segment, classify_joins, smooth_corners
from contourfeed.path.nurbs import Nurbs


@dataclass(frozen=True)
class CornerPolicy:
    """Overrides of the program's own corner strategies (SI units).

    Parameters
    ----------
    corner_feed : float, optional
        Upper bound on the path speed at a corner that is not smoothed (m/s; default 0).
    blend_tolerance : float, optional
        Blend tolerance (m) for every G64 corner, instead of the program's P value.
    exact_stop : bool
        Treat every block as G61.1: no smoothing, a stop at the end of every block (tangent
        joins included).
    blend_rapids : bool
        Smooth corners with a rapid instead of stopping at the ends of rapids.
    curvature_continuous : bool
        Third-order limits are in force: replace curvature jumps by transitions (G64) or stop
        at them (see the module docstring).
    transition_jerk : float, optional
        The tool jerk limit (m/s^3, the lowest of X Y Z) the transitions are sized for
        (:func:`contourfeed.path.smooth_corners`); None: as long as the tolerance allows.
    """

    corner_feed: float | None = None
    blend_tolerance: float | None = None
    exact_stop: bool = False
    blend_rapids: bool = False
    curvature_continuous: bool = False
    transition_jerk: float | None = None

    def __post_init__(self) -> None:
        if self.corner_feed is not None and not (np.isfinite(self.corner_feed) and self.corner_feed >= 0):
            raise ConfigurationError(f"corner feed must be >= 0 (got {self.corner_feed!r})")
        if self.blend_tolerance is not None and not (np.isfinite(self.blend_tolerance) and self.blend_tolerance > 0):
            raise ConfigurationError(f"blend tolerance must be positive (got {self.blend_tolerance!r})")

    @property
    def corner_speed(self) -> float:
        """The bound at an unsmoothed corner (m/s)."""
        return 0.0 if self.corner_feed is None else float(self.corner_feed)


@dataclass(frozen=True)
class Stop:
    """An event that stops the motion, placed before motion ``before_motion``.

    Attributes
    ----------
    before_motion : int
        Index in ``Program.motions`` of the first motion after the event.
    event : Event
    """

    before_motion: int
    event: Event


@dataclass(frozen=True)
class CornerBound:
    """An upper bound on the path speed at a point of the (smoothed) path.

    Attributes
    ----------
    point : int
        Segment index whose start the bound applies to (``len(path)`` for the path's end).
    s : float
        Global path parameter (m).
    sd_max : float
        Largest path speed there (m/s).
    reason : str
        ``"G61"``, ``"G61.1"``, ``"exact stop"``, ``"corner"`` (unblended G64 corner),
        ``"rapid"``, ``"rotary"`` or the stopping event's kind (``"dwell"``, ``"tool_change"``...).
    line_before, line_after : int
        Source lines on either side (0 where there is none).
    angle : float
        Turn of the tangent (rad; 0 for a stop on a smooth join).
    """

    point: int
    s: float
    sd_max: float
    reason: str
    line_before: int
    line_after: int
    angle: float

    def to_json_dict(self) -> dict[str, object]:
        return {"s_m": self.s, "line_before": self.line_before, "line_after": self.line_after,
                "angle_deg": float(np.degrees(self.angle)), "sd_max_m_per_s": self.sd_max, "reason": self.reason}


def stops(program: Program) -> tuple[Stop, ...]:
    """The events that stop the motion, each with the index of the motion that follows it."""
    out: list[Stop] = []
    count = 0
    for item in program.items:
        if isinstance(item, Motion):
            count += 1
        elif item.stops_motion:
            out.append(Stop(count, item))
    return tuple(out)


def _stop_points(path: Path, stop_after: np.ndarray) -> np.ndarray:
    """Segment indices (sorted, unique, inside 1..M-1) whose start is a stopping event's place."""
    last = path.segment_last_blocks
    points = np.unique(np.searchsorted(last, stop_after, side="left"))
    return points[(points > 0) & (points < len(path))]


def nurbs_knot_spans(path: Path) -> Path:
    """``path`` with every exact NURBS cut at its inner knots (:meth:`Nurbs.knot_spans`): under
    jerk or force-rate limits a knot is a join like a block end, so that a curvature jump there
    is smoothed or stopped at, and no part of the output straddles a knot."""
    if not any(isinstance(seg, Nurbs) for seg in path.segments):
        return path
    segments = [part for seg in path.segments
                for part in (seg.knot_spans() if isinstance(seg, Nurbs) else (seg,))]
    return Path(segments, path.origin, path.skipped, path.source)


def smooth_program_path(path: Path, program: Program, policy: CornerPolicy) -> Path:
    """Replace the corners the program (and ``policy``) wants smoothed by smoothing blocks.

    The path is smoothed piecewise between stopping events, so that neither a smoothing block
    nor a G64 Q merge crosses one. Under jerk or force-rate limits its NURBS are cut at their
    knots first (:func:`nurbs_knot_spans`).
    """
    if policy.curvature_continuous:
        path = nurbs_knot_spans(path)
    if policy.exact_stop:
        return path
    stop_after = np.array(sorted({stop.before_motion for stop in stops(program)}), dtype=np.int64)

    def tolerance(join: Join, before: Segment, after: Segment) -> float | None:
        if not policy.blend_rapids and (before.kind == "rapid" or after.kind == "rapid"):
            return None
        if before.info.control.mode != "G64":
            return None
        if policy.blend_tolerance is not None:
            return policy.blend_tolerance
        tol = before.info.control.tolerance
        if tol is None:
            return DEFAULT_BLEND_TOLERANCE
        return tol if tol > 0.0 else None  # G64 P0: keep the corner

    bounds = [0, *_stop_points(path, stop_after).tolist(), len(path)]
    options = dict(blend_rapids=policy.blend_rapids, smooth_curvature_jumps=policy.curvature_continuous,
                   transition_jerk=policy.transition_jerk)
    if len(bounds) == 2:
        return smooth_corners(path, tolerance, **options)
    segments: list[Segment] = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        piece = Path(path.segments[a:b], path.origin, (), path.source)
        segments.extend(smooth_corners(piece, tolerance, **options).segments)
    return Path(segments, path.origin, path.skipped, path.source)


def corner_bounds(path: Path, program: Program, policy: CornerPolicy) -> tuple[CornerBound, ...]:
    """Upper bounds on sd at the joins of the (smoothed) path, one per bounded point.

    The path's start and end are not listed (the solver starts and ends at rest anyway).
    """
    m = len(path)
    bounds: dict[int, CornerBound] = {}

    def add(point: int, sd_max: float, reason: str, angle: float) -> None:
        old = bounds.get(point)
        if old is not None and old.sd_max <= sd_max:
            return
        before = path.segments[point - 1].line if point > 0 else 0
        after = path.segments[point].line if point < m else 0
        bounds[point] = CornerBound(point, float(path.offsets[point]), sd_max, reason, before, after, angle)

    for join in classify_joins(path):
        before, after = path.segments[join.index], path.segments[join.index + 1]
        point = join.index + 1
        if before.rotary_only != after.rotary_only:
            add(point, 0.0, "rotary", join.angle)
        if not policy.blend_rapids and (before.kind == "rapid" or after.kind == "rapid"):
            add(point, 0.0, "rapid", join.angle)
        mode = before.info.control.mode
        inside_block = before.info.block == after.info.block and before.info.last_block == after.info.last_block
        if (policy.exact_stop or mode == "G61.1") and not inside_block:
            # exact stop: the motion stops at the end of every programmed segment (a smoothing
            # block never follows a G61.1 block, so every join here is a block end, but for
            # the knots of a NURBS, inside its block)
            add(point, 0.0, "exact stop" if policy.exact_stop else "G61.1", join.angle)
        elif join.kind == "corner":
            add(point, policy.corner_speed, mode if mode != "G64" else "corner", join.angle)
        elif join.kind == "c2" and policy.curvature_continuous:
            add(point, 0.0, "curvature jump", 0.0)
    last_block = path.segment_last_blocks
    for stop in stops(program):
        point = int(np.searchsorted(last_block, stop.before_motion, side="left"))
        if 0 < point < m:
            add(point, 0.0, stop.event.kind, 0.0)
    return tuple(bounds[k] for k in sorted(bounds))
