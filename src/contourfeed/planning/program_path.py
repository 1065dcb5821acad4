"""Program -> smoothed Path, in parallel parts for long programs.

Building the segments and designing the smoothing blocks is independent per block and per
corner, and it is the pipeline's most expensive step in Python for programs of many short
blocks. On request (``workers``) long programs are cut into contiguous parts, each built and
smoothed in its own process, and the parts are joined again. A cut is put, where one is near, at a join
that is never smoothed (next to a rapid or a stopping event, or after a G61/G61.1 block), so the
result is identical to the one-process result; otherwise the corner at the cut is smoothed
afterwards between the two (already trimmed) neighbouring segments, which keeps the tolerance
and the safe shares but may give a slightly shorter smoothing block there.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from contourfeed.planning.corner_policy import CornerPolicy, smooth_program_path
from contourfeed.nc.program import Motion, Program
from contourfeed.path import Path, Segment, SkippedBlock, build_path
from contourfeed.path.build import segment_from_motion

#: Programs with fewer motions are built in one process.
PARALLEL_MIN_MOTIONS = 20000
#: How far (motions) to look for a cut at a join that is never smoothed.
CUT_SEARCH = 2000


def _never_smoothed(program_motions: tuple[Motion, ...], stop_after: set[int], p: int) -> bool:
    """Whether the join between motions p - 1 and p is never smoothed."""
    before, after = program_motions[p - 1], program_motions[p]
    return (p in stop_after or before.kind == "rapid" or after.kind == "rapid"
            or before.path_control.mode != "G64")


def _cuts(program: Program, parts: int, blend_rapids: bool) -> list[int]:
    motions = program.motions
    stop_after = set()
    count = 0
    for item in program.items:
        if isinstance(item, Motion):
            count += 1
        elif item.stops_motion:
            stop_after.add(count)
    cuts = []
    for k in range(1, parts):
        ideal = k * len(motions) // parts
        chosen = ideal
        if not blend_rapids:
            for offset in range(CUT_SEARCH):
                found = [p for p in (ideal - offset, ideal + offset)
                         if 0 < p < len(motions) and _never_smoothed(motions, stop_after, p)]
                if found:
                    chosen = found[0]
                    break
        cuts.append(chosen)
    return cuts


def _part(args: tuple[Program, int, int, np.ndarray, CornerPolicy]) -> tuple[list[Segment], list[SkippedBlock]]:
    """Build and smooth motions [first, last) of the program (run in a worker process)."""
    program, first, last, origin, policy = args
    segments: list[Segment] = []
    skipped: list[SkippedBlock] = []
    motions = program.motions
    for block in range(first, last):
        segment = segment_from_motion(motions[block], block, origin, program.source)
        if segment is None:
            skipped.append(SkippedBlock(block, motions[block].line, "zero length"))
        else:
            segments.append(segment)
    if not segments:
        return [], skipped
    path = smooth_program_path(Path(segments, origin, skipped, program.source), program, policy)
    return list(path.segments), skipped


def build_program_path(program: Program, origin: np.ndarray, policy: CornerPolicy, *,
                       workers: int | None = None) -> Path:
    """The program's path with the corner strategies of ``policy`` applied (smoothing blocks).

    Parameters
    ----------
    program : Program
    origin : ndarray (3,)
        Machine coordinates (m) of program zero.
    policy : CornerPolicy
    workers : int, optional
        Processes for long programs (default 1: in this process; 0: one per available CPU).
        Measured on the 2-core benchmark machine under load, two workers were slower than one
        (benchmarks/README.md, "Whole programs"): the program and the segments are pickled
        across, and the second core was busy; hence opt-in.
    """
    motions = program.motions
    if workers is None:
        workers = 1
    elif workers == 0:  # all CPUs available
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    if workers <= 1 or len(motions) < PARALLEL_MIN_MOTIONS:
        return smooth_program_path(build_path(program, origin), program, policy)
    cuts = _cuts(program, workers, policy.blend_rapids)
    bounds = [0, *cuts, len(motions)]
    jobs = [(program, a, b, origin, policy) for a, b in zip(bounds[:-1], bounds[1:])]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        results = list(pool.map(_part, jobs))
    segments: list[Segment] = []
    skipped: list[SkippedBlock] = []
    for part_segments, part_skipped in results:
        skipped.extend(part_skipped)
        if segments and part_segments:
            # Smooth the corner at the cut (a no-op where the join is never smoothed).
            pair = Path([segments[-1], part_segments[0]], origin, (), program.source)
            joined = smooth_program_path(pair, program, policy).segments
            segments[-1:] = list(joined[:-1])
            part_segments = [joined[-1], *part_segments[1:]]
        segments.extend(part_segments)
    return Path(segments, origin, sorted(skipped, key=lambda b: b.block), program.source)
