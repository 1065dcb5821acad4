"""The feed of a long program solved in chunks of the grid, with exact joins.

Memory stays bounded: the rows (and the path dynamics behind them) of one chunk exist at a
time. The joins are exact, i.e. the result is the one-piece solution of
:func:`contourfeed.topp.solve`, because that solution is the greedy forward pass through the
controllable sets (see :mod:`contourfeed.topp.solver`):

1. Backward sweep, last chunk first: solving chunk c with the end condition
   v_end in [0, X_c+1] gives X_c = max K_0 of chunk c, the largest v at its start from which
   the rest of the program can be followed (``FeedProfile.controllable``).
2. Forward sweep, first chunk first: chunk c from the speed its predecessor arrived with, to
   an end in [0, X_c+1]: its greedy forward pass is the one-piece pass restricted to it.

An end condition v_end in [0, X] is posed with :func:`solve`'s fixed ``sd_end = 0`` by one
virtual interval after the chunk's end on which the only row is v <= X (the path acceleration
is free there, so any v in [0, X] can come to rest on it); its time is not counted. This relies
on K at a chunk's start being an interval that contains 0 (standstill is followable), which
holds unless gravity alone exceeds a force limit (then the program is infeasible anyway).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from contourfeed.path.grid import Grid
from contourfeed.topp import BoundaryConditions, ConstraintRows, FeedProfile, solve

FloatArray = NDArray[np.float64]

#: Grid intervals per chunk by default (about 0.5 GB of rows and dynamics for 6 actuators).
DEFAULT_CHUNK_INTERVALS = 150_000

Prepare = Callable[[int, bool], tuple[FloatArray, ConstraintRows, dict[int, float]]]
"""``prepare(chunk, first_time) -> (s (n+1,), rows (n intervals), caps {local index: sd})``."""


class ChunkReuse:
    """What the chunk solves of one optimisation leave for the next one of the same path on a
    grid with points added (the rounds of a local refinement).

    A chunk's solve depends on nothing but its grid (the rows and caps follow from it and the
    path) and its two boundary values: the v bound at its end (backward sweep) and, forward, the
    speed it starts with. Where a later round meets a chunk with the same grid, bitwise, and the
    same boundary values, it takes the result kept here instead of preparing and solving the
    chunk again. For this to happen the chunk boundaries must stay at the same grid points from
    round to round: the preparer keeps the first round's (``bounds_s``) and maps them onto the
    refined grid (an added point never falls on a grid point).
    """

    def __init__(self) -> None:
        #: Chunk boundaries of the first round: their s (m) and their rank among equal s.
        self.bounds_s: tuple[FloatArray, NDArray[np.int64]] | None = None
        self._grids: dict[int, tuple[FloatArray, NDArray[np.int64]]] = {}
        #: The refined grid (reversal points added) of every chunk solved, for the next round.
        self.refined: dict[int, Grid] = {}
        self._backward: dict[int, tuple[float | None, FeedProfile]] = {}
        self._forward: dict[int, tuple[float, float | None, FeedProfile]] = {}
        #: Chunk solves taken from the round before (both sweeps), in the last round.
        self.reused = 0

    def same_grid(self, c: int, s: FloatArray, segment: NDArray[np.int64]) -> bool:
        """True where chunk c's grid is the one of the round before (and keeps it for the next)."""
        kept = self._grids.get(c)
        same = kept is not None and np.array_equal(kept[0], s) and np.array_equal(kept[1], segment)
        if not same:
            self._grids[c] = (s.copy(), segment.copy())
            self._backward.pop(c, None)
            self._forward.pop(c, None)
        return same

    def backward(self, c: int, end_cap: float | None) -> FeedProfile | None:
        kept = self._backward.get(c)
        return kept[1] if kept is not None and kept[0] == end_cap else None

    def forward(self, c: int, sd_start: float, end_cap: float | None) -> FeedProfile | None:
        kept = self._forward.get(c)
        return kept[2] if kept is not None and kept[0] == sd_start and kept[1] == end_cap else None

    def keep_backward(self, c: int, end_cap: float | None, part: FeedProfile) -> None:
        # only what the next sweep reads (the controllable top at the chunk's start)
        self._backward[c] = (end_cap, replace(part, sd=part.sd[:1], sdd=part.sdd[:0], t=part.t[:1],
                                              controllable=part.controllable[:1], active_index=part.active_index[:1],
                                              boundary_feed=part.boundary_feed[:0], max_velocity=part.max_velocity[:0]))

    def keep_forward(self, c: int, sd_start: float, end_cap: float | None, part: FeedProfile) -> None:
        # the step-1 curves are not computed in chunks (zeros): not kept
        self._forward[c] = (sd_start, end_cap, replace(part, boundary_feed=part.boundary_feed[:0],
                                                       max_velocity=part.max_velocity[:0]))


def with_virtual_end(s: FloatArray, rows: ConstraintRows, cap_v: float) -> tuple[FloatArray, ConstraintRows]:
    """Append the virtual interval that turns ``sd_end = 0`` into ``v_end <= cap_v``.

    The feed row (row 0: ``b = 1``, an upper bound on v) keeps ``v <= cap_v`` at both ends of
    the virtual interval; every other row is 0 within finite bounds there.
    """
    r = rows.n_rows
    zeros = np.zeros((1, 2, r))
    b = zeros.copy()
    b[:, :, 0] = 1.0
    lower = np.full((1, 2, r), -1.0)
    lower[:, :, 0] = -np.inf
    upper = np.ones((1, 2, r))
    upper[:, :, 0] = max(cap_v, 0.0)
    extra = ConstraintRows(zeros, b, zeros.copy(), zeros.copy(), lower, upper, rows.names, rows.actuator)

    def cat(name: str) -> FloatArray:
        return np.concatenate([getattr(rows, name), getattr(extra, name)], axis=0)

    joined = ConstraintRows(cat("a"), cat("b"), cat("c"), cat("d"), cat("lower"), cat("upper"), rows.names,
                            rows.actuator)
    step = max(float(s[-1] - s[0]), 1.0)
    return np.append(s, s[-1] + step), joined


def _solve_part(s: FloatArray, rows: ConstraintRows, caps: dict[int, float], sd_start: float,
                end_cap_v: float | None) -> FeedProfile:
    if end_cap_v is None or end_cap_v <= 0.0:  # a stop at the chunk's end: no virtual interval
        return solve(s, rows, BoundaryConditions(sd_start, 0.0, caps), curves=False)
    s_ext, rows_ext = with_virtual_end(s, rows, end_cap_v)
    return solve(s_ext, rows_ext, BoundaryConditions(sd_start, 0.0, caps), curves=False)


def solve_in_chunks(chunks: int, prepare: Prepare, reuse: ChunkReuse | None = None) -> tuple[FeedProfile, int]:
    """Time-optimal feed over ``chunks`` consecutive grid chunks (see the module docstring).

    Parameters
    ----------
    chunks : int
        Number of chunks; chunk c + 1 starts at the last grid point of chunk c.
    prepare : callable
        ``prepare(c, first_time)`` builds chunk c's grid, rows and sd caps (local indices);
        called twice per chunk (backward, then forward sweep) and must return the same grid
        both times (``first_time`` lets it refine the grid once and keep it).

    reuse : ChunkReuse, optional
        The chunk solves of the round before on the same path (local refinement): chunks whose
        grid and boundary values are unchanged are taken from there. ``prepare`` then has
        ``chunk_grid(c) -> (s, segment)`` (the chunk's grid before any refinement of its own)
        and ``adopt(c) -> s`` (takes the kept refined grid of chunk c, returns its s).

    Returns
    -------
    profile : FeedProfile
        Over the whole grid (the step-1 curves are not computed: zeros); when infeasible, the
        profile of the chunk that is, with its location in that chunk's grid.
    failed : int
        Index of the infeasible chunk, -1 when optimal.
    """
    limit: list[float | None] = [None] * chunks  # v cap at each chunk's end
    certificate_s = 0.0  # of every chunk solve run, both sweeps
    same = [reuse is not None and reuse.same_grid(c, *prepare.chunk_grid(c))  # type: ignore[attr-defined]
            for c in range(chunks)] if chunks > 1 else [False]
    if reuse is not None:
        reuse.reused = 0
    for c in range(chunks - 1, 0, -1):
        part = reuse.backward(c, limit[c]) if same[c] else None  # type: ignore[union-attr]
        if part is None:
            s, rows, caps = prepare(c, True)
            part = _solve_part(s, rows, caps, 0.0, limit[c])
            certificate_s += part.certificate_s
            del rows
            if reuse is not None:
                reuse.keep_backward(c, limit[c], part)
        else:
            prepare.adopt(c)  # type: ignore[attr-defined]
            reuse.reused += 1  # type: ignore[union-attr]
        if not part.success:
            return replace(part, certificate_s=certificate_s), c
        limit[c - 1] = float(part.controllable[0]) ** 2
    if chunks == 1:
        s, rows, caps = prepare(0, True)
        part = _solve_part(s, rows, caps, 0.0, None)
        return part, (-1 if part.success else 0)
    pieces: list[FeedProfile] = []
    sd_start = 0.0
    t0 = 0.0
    for c in range(chunks):
        if c > 0:  # arrived within chunk c's controllable set; clip rounding
            sd_start = min(sd_start, float(np.sqrt(limit[c - 1])))
        part = reuse.forward(c, sd_start, limit[c]) if same[c] else None  # type: ignore[union-attr]
        if part is None:
            s, rows, caps = prepare(c, c == 0)
            part = _solve_part(s, rows, caps, sd_start, limit[c])
            certificate_s += part.certificate_s
            del rows
            if reuse is not None:
                reuse.keep_forward(c, sd_start, limit[c], part)
        else:
            s = prepare.adopt(c)  # type: ignore[attr-defined]
            reuse.reused += 1  # type: ignore[union-attr]
        if not part.success:
            return replace(part, certificate_s=certificate_s), c
        n = s.size - 1
        pieces.append(FeedProfile(
            s=s, sd=part.sd[: n + 1], sdd=part.sdd[:n], t=part.t[: n + 1] + t0, duration=0.0,
            boundary_feed=np.zeros((n, 2)), max_velocity=np.zeros((n, 2)),
            controllable=part.controllable[: n + 1], active_index=part.active_index[: n + 1],
            names=part.names, status=part.status, message=part.message,
            optimality_gap=part.optimality_gap))
        t0 = float(part.t[n]) + t0
        sd_start = float(part.sd[n])
    return replace(_joined(pieces), certificate_s=certificate_s), -1


def _joined(pieces: list[FeedProfile]) -> FeedProfile:
    """One profile from consecutive pieces that share their boundary points."""
    def cat(name: str, points: bool) -> np.ndarray:
        arrays = [getattr(p, name) for p in pieces]
        if points:
            arrays = [arrays[0]] + [a[1:] for a in arrays[1:]]
        return np.concatenate(arrays)

    t = cat("t", True)
    n = t.size - 1
    feasible = [c for c, p in enumerate(pieces) if p.status != "optimal"]
    if feasible:
        # each bound is relative to the optimum of its chunk from the speed it starts with,
        # which a better profile of the chunks before could raise: no bound on the whole
        status, gap = "feasible", np.inf
        message = ("feasible feed, optimality not certified in chunk(s) "
                   + "; ".join(f"{c}: {pieces[c].message}" for c in feasible)
                   + f" (solved in {len(pieces)} chunks with exact joins; no bound on the whole)")
    else:
        status, gap = "optimal", 0.0
        message = f"optimal feed of the discretised problem (solved in {len(pieces)} chunks with exact joins)"
    return FeedProfile(
        s=cat("s", True), sd=cat("sd", True), sdd=cat("sdd", False), t=t, duration=float(t[-1]),
        boundary_feed=np.zeros((n, 2)), max_velocity=np.zeros((n, 2)), controllable=cat("controllable", True),
        active_index=cat("active_index", True), names=pieces[0].names, status=status,
        message=message, optimality_gap=gap)
