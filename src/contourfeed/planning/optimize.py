"""The whole-program optimisation: one time-optimal feed over an entire NC program.

The paper's overall routine (section 3.1): interpret the program, build its exact path in
machine coordinates, apply the corner strategy of every block transition
(:mod:`contourfeed.planning.corner_policy`: smoothing blocks for G64 P, corner feed bounds for G61 and
G61.1, stops at rapids' ends and at stopping events), lay the grid
(:mod:`contourfeed.path.grid`, with points where an actuator reverses), evaluate the machine's path
dynamics at both ends of every interval (:mod:`contourfeed.dynamics.intervals`), build the rows
(:mod:`contourfeed.planning.rows`) and solve once, from rest at the program's start to rest at
its end (:func:`contourfeed.topp.solve`).

An infeasible problem is a result with ``status == "infeasible"`` and its place (block, source
line, s); :meth:`OptimizationResult.raise_for_status` turns it into an
:class:`~contourfeed.errors.InfeasibleError`. A pose the machine cannot take raises a
:class:`~contourfeed.errors.KinematicsError` naming the block, the source line and the pose.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from contourfeed.planning.block_times import block_durations
from contourfeed.planning.chunks import DEFAULT_CHUNK_INTERVALS, ChunkReuse, solve_in_chunks
from contourfeed.planning.corner_policy import CornerBound, CornerPolicy, corner_bounds
from contourfeed.errors import (
    ConfigurationError,
    ContourfeedError,
    GeometryError,
    InfeasibleError,
    KinematicsError,
    ResourceLimitError,
    SourceLocation,
)
from contourfeed.path.grid import (
    DEFAULT_FINEST_SPACING,
    DEFAULT_SPACING,
    Grid,
    build_grid,
    insert_points,
    insert_reversals,
    refine_near,
)
from contourfeed.dynamics.intervals import evaluate_points, interval_terms
from contourfeed.machines import load_machine
from contourfeed.machines.base import Machine
from contourfeed.nc.program import Motion, Program
from contourfeed.nc.setup import NCSetup
from contourfeed.path import Path
from contourfeed.planning.program_path import build_program_path
from contourfeed.planning.rows import program_rows
from contourfeed.planning.third_order import REST_SPACING, ThirdOrderLimits, resolve_limits, solve_program_third_order
from contourfeed.topp import ConstraintRows, FeedProfile

FloatArray = NDArray[np.float64]

#: Stages in the order they run (the progress callback receives these names).
STAGES = ("parse", "path", "grid", "dynamics", "solve")

Progress = Callable[[str], None]


class BlockDuration(NamedTuple):
    """Time spent in one program block (motion) or event (dwell); a named tuple (a program
    has one per block, created anew by every solve: a frozen dataclass took 0.4 s per 100k).

    Attributes
    ----------
    line : int
        Source line.
    kind : str
        ``"rapid"``, ``"line"``, ``"arc"``, ``"nurbs"`` or ``"dwell"``.
    duration_s : float
        Time in s (a motion's share of the smoothing blocks at its ends included).
    """

    line: int
    kind: str
    duration_s: float


@dataclass(frozen=True)
class OptimizationResult:
    """The optimised feed of a whole program.

    Attributes
    ----------
    program : Program
    machine : Machine
    path : Path
        The path as optimised (smoothing blocks in place).
    grid : Grid
    profile : FeedProfile
        sd, sdd and t along ``grid.s``.
    block_durations : tuple of BlockDuration
        One per motion block (in program order), then one per dwell.
    corners : tuple of CornerBound
        The bounds on sd at the path's joins (corners, rapids' ends, stops).
    timing : dict
        Wall time per stage (s): ``total_s``, ``parse_s``, ``path_s``, ``grid_s``,
        ``dynamics_s``, ``solve_s``.
    status, message : str
        ``"optimal"`` or ``"infeasible"``, rarely ``"feasible"`` (a profile that meets every
        limit whose optimality is not certified; the message bounds the time lost), and what
        happened.
    location : SourceLocation or None
        Where the problem is infeasible (program file and source line).
    policy : CornerPolicy
    third_order : dict or None
        The report's ``third_order`` entry when jerk or force-rate limits were in force.
    third_order_limits : ThirdOrderLimits or None
        Those limits (None without any).
    """

    program: Program
    machine: Machine
    path: Path
    grid: Grid
    profile: FeedProfile
    block_durations: tuple[BlockDuration, ...]
    corners: tuple[CornerBound, ...]
    timing: dict[str, float]
    status: str
    message: str
    location: SourceLocation | None = None
    policy: CornerPolicy = field(default_factory=CornerPolicy)
    third_order: dict[str, object] | None = None
    third_order_limits: ThirdOrderLimits | None = None

    @property
    def success(self) -> bool:
        """True when a feed that meets every limit is available ("optimal" or "feasible")."""
        return self.status in ("optimal", "feasible")

    @property
    def certified_optimal(self) -> bool:
        """True only when the feed is certified the optimum (status "optimal")."""
        return self.status == "optimal"

    @property
    def duration(self) -> float:
        """Cycle time (s): motion plus dwells."""
        return float(sum(b.duration_s for b in self.block_durations))

    @property
    def feed_duration(self) -> float:
        """Time in G1/G2/G3 (and G5.2 NURBS) blocks (s), with their shares of smoothing blocks."""
        return float(sum(b.duration_s for b in self.block_durations if b.kind in ("line", "arc", "nurbs")))

    def raise_for_status(self) -> OptimizationResult:
        """Return self if a feed was found (optimal or feasible), else raise
        :class:`InfeasibleError` with the place."""
        if not self.success:
            raise InfeasibleError(self.message, location=self.location)
        return self

    def curvature_joins(self) -> dict[str, object]:
        """The tangent joins whose curvature jumps and what was done there (third-order limits):
        ``transitions`` (curvature-continuous smoothing blocks, G64) and ``stops``."""
        offsets = self.path.offsets
        transitions = [{"s_start_m": float(offsets[i]), "s_end_m": float(offsets[i + 1]),
                        "line_before": seg.line, "line_after": self.path.segments[i + 1].line
                        if i + 1 < len(self.path) else seg.line}
                       for i, seg in enumerate(self.path.segments) if seg.info.transition]
        stops = [c.to_json_dict() for c in self.corners if c.reason == "curvature jump"]
        return {"transitions": transitions, "stops": stops}

    def report(self) -> dict[str, object]:
        """The report JSON's content (see ``contourfeed optimize --report``)."""
        return {
            "program": self.program.source,
            "machine": self.machine.name,
            "status": self.status,
            "message": self.message,
            "optimality_gap": self.profile.optimality_gap if self.success else None,
            "blocks": len(self.program.motions),
            "segments": len(self.path),
            "grid_points": int(self.grid.s.size),
            "reversal_points": int(self.grid.reversals),
            "duration_s": self.duration,
            "feed_duration_s": self.feed_duration,
            "path_length_m": self.path.length,
            "corner_strategy": {"corner_feed_m_per_s": self.policy.corner_speed,
                                "blend_tolerance_m": self.policy.blend_tolerance,
                                "exact_stop": self.policy.exact_stop, "blend_rapids": self.policy.blend_rapids},
            "smoothing_blocks": sum(1 for seg in self.path.segments if seg.kind == "blend"),
            "corners": [c.to_json_dict() for c in self.corners],
            "block_durations": [{"line": b.line, "kind": b.kind, "duration_s": b.duration_s}
                                for b in self.block_durations],
            "timing": dict(self.timing),
            **({} if self.third_order is None else {"third_order": {**self.third_order,
                                                                   "curvature_joins": self.curvature_joins()}}),
        }


def _read_program(program: Program | str | os.PathLike[str], frontend: str, setup: NCSetup | None = None) -> Program:
    if isinstance(program, Program):
        return program
    from dataclasses import replace

    from contourfeed.nc.setup import read_program

    setup = NCSetup(frontend) if setup is None else replace(setup, frontend=frontend)
    return read_program(program, setup, filename=str(program))


def _with_column(error: ContourfeedError) -> ContourfeedError:
    """Errors of a block point at its first column (a block starts its line)."""
    loc = error.location
    if loc is not None and loc.line is not None and loc.col is None:
        error.location = SourceLocation(loc.file, loc.line, 1)
    return error


def _infeasible_location(result: FeedProfile, path: Path, grid: Grid, source: str | None) -> tuple[str, SourceLocation]:
    loc = result.location
    k = 0 if loc is None else min(max(int(loc.index), 0), grid.n_intervals - 1)
    seg = path.segments[int(grid.segment[k])]
    s = float(grid.s[k]) if loc is None else loc.s
    limit = "" if loc is None else f", limit {loc.row}"
    text = (f"no feasible feed: block {seg.info.block} ({seg.kind}, line {seg.line}), s = {s:.6g} m{limit}: "
            f"{result.message}")
    return text, SourceLocation(source, seg.line, 1)


def _same_points(s: FloatArray, at: FloatArray, rank: NDArray[np.int64]) -> NDArray[np.int64]:
    """Indices in grid s of the points with values ``at`` (the ``rank``-th of equal values): the
    points of an earlier grid that s refines (added points never fall on a grid point)."""
    return np.searchsorted(s, at, side="left") + rank


class _ChunkPreparer:
    """Grid, rows and caps of one grid chunk at a time (see :mod:`contourfeed.planning.chunks`).

    The first call for a chunk inserts the reversal points and keeps the refined chunk grid;
    later calls rebuild the rows on it. ``seconds`` accumulates the time spent here.
    """

    def __init__(self, machine: Machine, path: Path, grid: Grid, corners: tuple[CornerBound, ...],
                 source: str | None, condition_limit: float | None, chunk_intervals: int,
                 reuse: ChunkReuse | None = None) -> None:
        self.machine, self.path, self.base, self.source = machine, path, grid, source
        self.condition_limit = condition_limit
        self.reuse = reuse
        n = grid.n_intervals
        points = np.array([int(grid.segment_start[c.point]) for c in corners], dtype=np.int64)
        if reuse is not None and reuse.bounds_s is not None:
            self.bounds = _same_points(grid.s, *reuse.bounds_s)  # the first round's boundaries
        else:
            chunks = max(1, -(-n // max(int(chunk_intervals), 1)))
            self.bounds = np.linspace(0, n, chunks + 1).round().astype(np.int64)
            # A chunk must not start one interval before a stop: its backward solve from rest
            # would see an interval without motion. Start it at the stop instead.
            stops = set(points[[c.sd_max == 0.0 for c in corners]].tolist()) if points.size else set()
            for i in range(1, chunks):
                if int(self.bounds[i]) + 1 in stops and self.bounds[i] + 1 < self.bounds[i + 1]:
                    self.bounds[i] += 1
            if reuse is not None:
                at = grid.s[self.bounds]
                reuse.bounds_s = (at, self.bounds - np.searchsorted(grid.s, at, side="left"))
        self.chunks = self.bounds.size - 1
        self.cap_s = grid.s[points] if points.size else np.zeros(0)
        self.cap_v = np.array([c.sd_max for c in corners])
        self.refined: dict[int, Grid] = {}
        self.seconds = 0.0

    def chunk_grid(self, c: int) -> tuple[FloatArray, NDArray[np.int64]]:
        """Chunk c's grid before its reversal points: s (n+1,) and segment (n,)."""
        a, b = int(self.bounds[c]), int(self.bounds[c + 1])
        return self.base.s[a:b + 1], self.base.segment[a:b]

    def adopt(self, c: int) -> FloatArray:
        """Take chunk c's refined grid from the round before (its solve is reused); its s."""
        assert self.reuse is not None
        self.refined[c] = self.reuse.refined[c]
        return self.refined[c].s

    def _evaluate(self, s: FloatArray, segment: NDArray[np.int64]) -> dict[str, FloatArray]:
        return evaluate_points(self.machine, self.path, s, segment, source=self.source,
                               jacobian_condition_limit=self.condition_limit)

    def __call__(self, c: int, first_time: bool) -> tuple[FloatArray, ConstraintRows, dict[int, float]]:
        started = time.perf_counter()
        if c not in self.refined:
            a, b = int(self.bounds[c]), int(self.bounds[c + 1])
            segment = self.base.segment[a:b]
            starts = np.concatenate(([0], np.flatnonzero(np.diff(segment)) + 1, [segment.size]))
            sub = Grid(s=self.base.s[a:b + 1], segment=segment, segment_start=starts.astype(np.int64))
            terms = interval_terms(self.machine, self.path, sub, source=self.source,
                                   jacobian_condition_limit=self.condition_limit)

            def slopes(s: FloatArray, seg: NDArray[np.int64]) -> tuple[FloatArray, FloatArray]:
                values = self._evaluate(s, seg)
                return values["dq"], values["ddq"]

            refined, split, roots = insert_reversals(sub, terms.dq, slopes)
            if split.size:
                terms = terms.split(split, self._evaluate(roots, sub.segment[split]))
            self.refined[c] = refined
            if self.reuse is not None:
                self.reuse.refined[c] = refined
        else:
            refined = self.refined[c]
            terms = interval_terms(self.machine, self.path, refined, source=self.source,
                                   jacobian_condition_limit=self.condition_limit)
        rows = program_rows(self.machine, terms, self.path.segment_feeds[refined.segment])
        del terms
        index = np.searchsorted(refined.s, self.cap_s)
        inside = (index < refined.s.size)
        inside[inside] &= refined.s[index[inside]] == self.cap_s[inside]
        caps = {int(k): float(v) for k, v in zip(index[inside], self.cap_v[inside])}
        self.seconds += time.perf_counter() - started
        return refined.s, rows, caps

    def grid(self, failed: int) -> Grid:
        """The refined grid of the whole path (or of the infeasible chunk when failed >= 0)."""
        if failed >= 0:
            return self.refined[failed]
        parts = [self.refined[c] for c in range(self.chunks)]
        s = np.concatenate([parts[0].s] + [p.s[1:] for p in parts[1:]])
        segment = np.concatenate([p.segment for p in parts])
        starts = np.concatenate(([0], np.flatnonzero(np.diff(segment)) + 1, [segment.size])).astype(np.int64)
        return Grid(s=s, segment=segment, segment_start=starts, reversals=sum(p.reversals for p in parts))


#: Default bound on the grid (points before the reversal points of the solve are added). A
#: whole optimisation takes about 3 kB per grid point (path, grid, profile, per-block results;
#: measured 220 MB for 20 000 blocks and 74 000 points), so 4 M points stay near 12 GB.
MAX_GRID_POINTS = 4_000_000


def _bounded_grid(path: Path, corners: tuple[CornerBound, ...], spacing: float, finest: float,
                  max_points: int) -> Grid:
    """The grid refined next to its bounded points, at most ``max_points`` points.

    The refinement adds points next to every stop and corner bound; when the refined grid
    exceeds the bound, the base grid is rebuilt with that many points fewer (a few rounds).
    """
    budget = max_points
    for _ in range(6):
        base = build_grid(path, spacing=spacing, max_points=budget)
        bounded = [0, base.n_intervals, *(int(base.segment_start[c.point]) for c in corners)]
        grid = refine_near(base, np.array(bounded, dtype=np.int64), finest=finest)
        excess = grid.s.size - max_points
        if excess <= 0:
            return grid
        budget = base.s.size - excess
        if budget < 2:
            break
    raise ResourceLimitError(
        f"grid: {grid.s.size} points (with the refinement next to the path's ends, stops and "
        f"corner bounds) exceed the bound of {max_points} (max_grid_points, --max-grid-points); "
        "allow more points or refine less (finest_spacing)")


@dataclass(frozen=True)
class PreparedPath:
    """A program's path with its corner strategy applied, ready for grids (:func:`prepare_path`).

    Attributes
    ----------
    program : Program
    machine : Machine
    path : Path
        Smoothing blocks in place, in machine coordinates.
    corners : tuple of CornerBound
    policy : CornerPolicy
    timing : dict
        ``parse_s`` and ``path_s`` (s).
    """

    program: Program
    machine: Machine
    path: Path
    corners: tuple[CornerBound, ...]
    policy: CornerPolicy
    timing: dict[str, float]


def prepare_path(
    program: Program | str | os.PathLike[str],
    machine: Machine | str = "hexaglide",
    *,
    origin: FloatArray | tuple[float, float, float] | None = None,
    corner_feed: float | None = None,
    blend_tolerance: float | None = None,
    exact_stop: bool = False,
    blend_rapids: bool = False,
    workers: int | None = None,
    frontend: str = "builtin",
    nc_setup: NCSetup | None = None,
    progress: Progress | None = None,
    jerk: float | list[float] | FloatArray | None = None,
    force_rate: float | list[float] | FloatArray | None = None,
) -> PreparedPath:
    """The stages of :func:`optimize_program` before the grid: parse, path, corners (the
    parameters are its own; ``jerk`` and ``force_rate`` only decide whether third-order limits
    are in force, which makes curvature jumps transitions or stops, see
    :mod:`contourfeed.planning.corner_policy`). :func:`optimize_prepared` then solves on any
    grid of this path, so a refinement does not build the path again."""
    tick = progress or (lambda stage: None)
    clock = time.perf_counter()
    timing: dict[str, float] = {}
    tick("parse")
    program = _read_program(program, frontend, nc_setup)
    now = time.perf_counter()
    timing["parse_s"], clock = now - clock, now
    tick("path")
    machine = load_machine(machine)
    limits = resolve_limits(machine, jerk, force_rate)
    tool_jerk = None if limits.jerk is None else float(np.min(limits.jerk[:3]))
    policy = CornerPolicy(corner_feed=corner_feed, blend_tolerance=blend_tolerance,
                          exact_stop=exact_stop, blend_rapids=blend_rapids, curvature_continuous=limits.active,
                          transition_jerk=tool_jerk if tool_jerk is not None and np.isfinite(tool_jerk) else None)
    if origin is None:
        box = machine.working_volume
        origin = 0.5 * (np.asarray(box.lower) + np.asarray(box.upper))
    origin = np.asarray(origin, dtype=float).reshape(3)
    if not np.all(np.isfinite(origin)):
        raise ConfigurationError(f"origin must be finite (got {origin.tolist()})")
    try:
        path = build_program_path(program, origin, policy, workers=workers)
    except GeometryError as error:
        raise _with_column(error) from None
    if len(path) == 0:
        raise ConfigurationError(f"{program.source}: the program has no motion of non-zero length")
    corners = corner_bounds(path, program, policy)
    timing["path_s"] = time.perf_counter() - clock
    return PreparedPath(program, machine, path, corners, policy, timing)


def optimize_program(
    program: Program | str | os.PathLike[str],
    machine: Machine | str = "hexaglide",
    *,
    origin: FloatArray | tuple[float, float, float] | None = None,
    corner_feed: float | None = None,
    blend_tolerance: float | None = None,
    exact_stop: bool = False,
    blend_rapids: bool = False,
    grid_spacing: float = DEFAULT_SPACING,
    max_grid_points: int | None = None,
    finest_spacing: float | None = None,
    jacobian_condition_limit: float | None = None,
    workers: int | None = None,
    chunk_intervals: int = DEFAULT_CHUNK_INTERVALS,
    frontend: str = "builtin",
    nc_setup: NCSetup | None = None,
    progress: Progress | None = None,
    jerk: float | list[float] | FloatArray | None = None,
    force_rate: float | list[float] | FloatArray | None = None,
) -> OptimizationResult:
    """Time-optimal feed along a whole NC program on a machine.

    Parameters
    ----------
    program : Program or path-like
        An interpreted program, or an NC file (read with the built-in interpreter).
    machine : Machine or str
        A machine object or a name/file for :func:`contourfeed.load_machine`.
    origin : array_like (3,), optional
        Machine coordinates (m) of program zero; default the centre of the working volume.
    corner_feed : float, optional
        Bound on sd (m/s) at corners that are not smoothed (G61, unblended G64 corners); default 0.
        G61.1 and ``exact_stop`` stop at every block end whatever this is.
    blend_tolerance : float, optional
        Blend tolerance (m) at every G64 corner instead of the program's P.
    exact_stop : bool
        Treat every block as G61.1 (no smoothing, a stop at the end of every block).
    blend_rapids : bool
        Smooth corners with rapids instead of stopping at the ends of rapids.
    grid_spacing : float
        Largest grid spacing along a segment (m), see :func:`contourfeed.path.grid.build_grid`.
    max_grid_points : int, optional
        Cap on the grid size, refinement next to stops included (the spacing widens to fit);
        default :data:`MAX_GRID_POINTS`. The solve adds a point where an actuator reverses.
    finest_spacing : float, optional
        Smallest grid spacing next to stops and corner-feed bounds (m), see
        :func:`contourfeed.path.grid.refine_near`; default
        :data:`~contourfeed.path.grid.DEFAULT_FINEST_SPACING`, under jerk or force-rate limits
        :data:`contourfeed.planning.third_order.REST_SPACING`.
    jacobian_condition_limit : float, optional
        Near-singularity bound passed to :func:`contourfeed.dynamics.reduction.path_dynamics`.
    workers : int, optional
        Processes for building and smoothing the path of long programs
        (:func:`contourfeed.planning.program_path.build_program_path`; default 1, 0: one per CPU).
    chunk_intervals : int
        Grid intervals solved at a time (bounds the memory; the joins are exact, see
        :mod:`contourfeed.planning.chunks`).
    frontend : {"builtin", "rs274"}
        Interpreter for a program given as a file (LinuxCNC's ``rs274`` must be installed).
    nc_setup : NCSetup, optional
        Tool table and parameter file for a program given as a file
        (:class:`contourfeed.nc.setup.NCSetup`; its front end is replaced by ``frontend``).
    progress : callable, optional
        Called with each stage's name (:data:`STAGES`) as it starts.
    jerk : float or sequence, optional
        Tool jerk limit (m/s^3; one value for X Y Z, or 3, or 6 with A B C in rad/s^3);
        default the machine's ``limits.jerk`` (none if it has none).
    force_rate : float or sequence, optional
        Actuator force-rate limit (N/s, one value or one per actuator); default the
        machine's ``limits.force_rate``.  With either limit the second-order optimum is the
        start of :func:`contourfeed.planning.third_order.solve_program_third_order`; without
        both nothing changes.

    Returns
    -------
    OptimizationResult

    Raises
    ------
    KinematicsError
        A pose is unreachable or near-singular (names block, line, s and pose).
    NCError, GeometryError, ConfigurationError
        Bad program or options.
    """
    started = time.perf_counter()
    prepared = prepare_path(program, machine, origin=origin, corner_feed=corner_feed, blend_tolerance=blend_tolerance,
                            exact_stop=exact_stop, blend_rapids=blend_rapids, workers=workers, frontend=frontend,
                            nc_setup=nc_setup, progress=progress, jerk=jerk, force_rate=force_rate)
    return optimize_prepared(prepared, grid_spacing=grid_spacing, max_grid_points=max_grid_points,
                             finest_spacing=finest_spacing, jacobian_condition_limit=jacobian_condition_limit,
                             chunk_intervals=chunk_intervals, progress=progress, started=started, jerk=jerk,
                             force_rate=force_rate)


def finest_spacing_under(finest_spacing: float | None, limits: ThirdOrderLimits) -> float:
    """The grid's finest spacing next to stops (m): the caller's, else
    :data:`~contourfeed.path.grid.DEFAULT_FINEST_SPACING`, under third-order limits
    :data:`contourfeed.planning.third_order.REST_SPACING` (the fitted feed follows the
    jerk-limited start on that grading)."""
    if finest_spacing is not None:
        return finest_spacing
    return REST_SPACING if limits.active else DEFAULT_FINEST_SPACING


def optimize_prepared(
    prepared: PreparedPath,
    *,
    grid_spacing: float = DEFAULT_SPACING,
    max_grid_points: int | None = None,
    finest_spacing: float | None = None,
    extra_grid_points: FloatArray | None = None,
    jacobian_condition_limit: float | None = None,
    chunk_intervals: int = DEFAULT_CHUNK_INTERVALS,
    progress: Progress | None = None,
    started: float | None = None,
    jerk: float | list[float] | FloatArray | None = None,
    force_rate: float | list[float] | FloatArray | None = None,
    chunk_reuse: ChunkReuse | None = None,
) -> OptimizationResult:
    """The stages of :func:`optimize_program` from the grid on (grid, dynamics, solve) for a
    :func:`prepare_path` result.

    Parameters
    ----------
    prepared : PreparedPath
    grid_spacing, max_grid_points, finest_spacing, jacobian_condition_limit, chunk_intervals, jerk, force_rate
        As for :func:`optimize_program`.
    extra_grid_points : ndarray (P,), optional
        Global s (m) of points added to the grid (inside its intervals; points on the grid are
        ignored): a local refinement, see :func:`contourfeed.path.grid.insert_points`.
    progress : callable, optional
    started : float, optional
        ``time.perf_counter()`` when the whole optimisation started (for ``timing["total_s"]``).
    chunk_reuse : ChunkReuse, optional
        Shared by the rounds of a local refinement (the same path, spacing and options, more
        ``extra_grid_points`` each round): the chunk boundaries stay at the first round's grid
        points, and a chunk whose grid and boundary values are unchanged is not solved again
        (:class:`contourfeed.planning.chunks.ChunkReuse`; the same result, bitwise).
    """
    tick = progress or (lambda stage: None)
    started = time.perf_counter() if started is None else started
    program, machine, path, corners, policy = (prepared.program, prepared.machine, prepared.path,
                                               prepared.corners, prepared.policy)
    timing: dict[str, float] = dict(prepared.timing)
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timing[f"{name}_s"] = now - clock
        clock = now

    limits = resolve_limits(machine, jerk, force_rate)
    finest_spacing = finest_spacing_under(finest_spacing, limits)
    tick("grid")
    grid = _bounded_grid(path, corners, grid_spacing, finest_spacing,
                         MAX_GRID_POINTS if max_grid_points is None else max_grid_points)
    if extra_grid_points is not None and len(extra_grid_points):
        grid = insert_points(grid, np.asarray(extra_grid_points, dtype=float))
    lap("grid")
    tick("dynamics")
    preparer = _ChunkPreparer(machine, path, grid, corners, program.source, jacobian_condition_limit,
                              chunk_intervals, chunk_reuse)
    tick("solve")  # dynamics and solve alternate per chunk (timed apart below)
    try:
        profile, failed = solve_in_chunks(preparer.chunks, preparer, chunk_reuse)
    except KinematicsError as error:
        raise _with_column(error) from None
    timing["dynamics_s"] = preparer.seconds
    lap("solve")
    timing["solve_s"] -= preparer.seconds
    timing["certificate_s"] = profile.certificate_s  # part of solve_s
    source = program.source
    grid = preparer.grid(failed)
    third = None
    if limits.active and profile.success:
        third_started = time.perf_counter()
        index = np.searchsorted(grid.s, preparer.cap_s)
        inside = index < grid.s.size
        inside[inside] &= grid.s[index[inside]] == preparer.cap_s[inside]
        caps: dict[int, float] = {}
        for k, v in zip(index[inside], preparer.cap_v[inside]):
            caps[int(k)] = min(float(v), caps.get(int(k), np.inf))
        try:
            profile, third = solve_program_third_order(machine, path, grid, profile, caps, limits, source,
                                                       jacobian_condition_limit)
        except KinematicsError as error:
            raise _with_column(error) from None
        timing["third_order_s"] = time.perf_counter() - third_started
    location = None
    message = profile.message
    if profile.success:
        per_block = block_durations(path, grid, program, profile.sd, profile.t)
    else:
        message, location = _infeasible_location(profile, path, grid, source)
        per_block = np.zeros(len(program.motions))
    motions = program.motions
    durations = [BlockDuration(m.line, m.kind, t) for m, t in zip(motions, per_block.tolist())]
    durations += [BlockDuration(item.line, "dwell", float(item.seconds))
                  for item in program.items if not isinstance(item, Motion) and item.kind == "dwell"]
    timing["total_s"] = time.perf_counter() - started
    return OptimizationResult(program=program, machine=machine, path=path, grid=grid, profile=profile,
                              block_durations=tuple(durations), corners=corners, timing=timing,
                              status=profile.status, message=message, location=location, policy=policy,
                              third_order=third, third_order_limits=limits if limits.active else None)
