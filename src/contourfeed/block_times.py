"""Time per program block from the optimised profile.

Each grid interval's time goes to the block it belongs to: a smoothing block's first half to
the incoming block and its second half to the outgoing one; a line merged from several blocks
(G64 Q) shares its time in proportion to where each original block lies along it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.grid import Grid
from contourfeed.nc.program import Program
from contourfeed.path import Path

FloatArray = NDArray[np.float64]


def _chord(motion) -> float:  # noqa: ANN001 - a Motion
    delta = np.subtract(motion.end[:3], motion.start[:3])
    return float(np.linalg.norm(delta))


def interval_blocks(path: Path, grid: Grid, program: Program) -> NDArray[np.int64]:
    """Program block (index in ``Program.motions``) of every grid interval (N,)."""
    seg = grid.segment
    first = np.fromiter((p.info.block for p in path.segments), np.int64, len(path))
    last = np.fromiter((p.info.last_block for p in path.segments), np.int64, len(path))
    middle = 0.5 * (grid.s[:-1] + grid.s[1:]) - path.offsets[seg]
    fraction = middle / path.lengths[seg]
    blocks = first[seg].copy()
    kinds = np.array([p.kind == "blend" for p in path.segments])
    blend = kinds[seg] & (fraction >= 0.5)
    blocks[blend] = last[seg][blend]
    motions = program.motions
    for j in np.flatnonzero((last > first) & ~kinds):
        chords = np.array([_chord(motions[b]) for b in range(first[j], last[j] + 1)])
        if not chords.sum() > 0:
            continue
        edges = np.cumsum(chords) / chords.sum()
        inside = np.flatnonzero(seg == j)
        where = np.minimum(np.searchsorted(edges, fraction[inside], side="right"), chords.size - 1)
        blocks[inside] = first[j] + where
    return blocks


def block_durations(path: Path, grid: Grid, program: Program, t: FloatArray) -> FloatArray:
    """Time (s) spent in every motion block (len(program.motions),) from grid times t (N + 1,)."""
    dt = np.diff(t)
    return np.bincount(interval_blocks(path, grid, program), weights=dt, minlength=len(program.motions))
