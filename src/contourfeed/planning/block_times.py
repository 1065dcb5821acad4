"""Time per program block from the optimised profile.

The path is cut at the places where one program block hands over to the next: segment starts,
the middle of every smoothing block (its first half belongs to the last block before it, its
second half to the first block after it), and, inside a line merged from several blocks
(G64 Q), the points that divide it in proportion to the original blocks' lengths. The time at
any s follows exactly from the profile (constant path acceleration per interval:
t(s) = t_k + 2 (s - s_k) / (sd_k + sd(s)) with sd(s)^2 linear in s), so the per-block times
sum to the profile's duration and do not depend on how the grid intervals fall on the blocks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.path.grid import Grid
from contourfeed.nc.program import Program
from contourfeed.path import Path

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def handovers(path: Path, program: Program) -> tuple[FloatArray, IntArray]:
    """Global s (K,) where each block's share of the path begins, and that block (K,), sorted."""
    first = path.segment_blocks
    last = path.segment_last_blocks
    blend = np.array([p.kind == "blend" for p in path.segments], dtype=bool)
    before = np.concatenate(([first[0]], last[:-1]))
    positions = [path.offsets[:-1]]
    blocks = [np.where(blend, before, first)]
    positions.append(path.offsets[:-1][blend] + 0.5 * path.lengths[blend])
    blocks.append(last[blend])
    merged = np.flatnonzero((last > first) & ~blend)
    if merged.size:
        motions = program.motions
        ends = np.array([mo.end[:3] for mo in motions], dtype=float)
        starts = np.array([mo.start[:3] for mo in motions], dtype=float)
        cumulative = np.concatenate(([0.0], np.cumsum(np.linalg.norm(ends - starts, axis=1))))
        inner = last[merged] - first[merged]  # block changes inside each merged line
        j = np.repeat(merged, inner)
        step = np.arange(j.size) - np.repeat(np.cumsum(inner) - inner, inner) + 1
        block = first[j] + step
        low, high = cumulative[first[j]], cumulative[last[j] + 1]
        share = np.where(high > low, (cumulative[block] - low) / np.where(high > low, high - low, 1.0), 0.0)
        positions.append(path.offsets[j] + share * path.lengths[j])
        blocks.append(block)
    s = np.concatenate(positions)
    b = np.concatenate(blocks)
    order = np.argsort(s, kind="stable")
    return s[order], b[order]


def time_at(grid: Grid, sd: FloatArray, t: FloatArray, s: FloatArray) -> FloatArray:
    """Exact time (K,) at global positions s (K,) on the profile (sd, t on ``grid.s``)."""
    k = np.clip(np.searchsorted(grid.s, s, side="right") - 1, 0, grid.n_intervals - 1)
    s0, s1 = grid.s[k], grid.s[k + 1]
    v0, v1 = sd[k] ** 2, sd[k + 1] ** 2
    ds = np.clip(s - s0, 0.0, s1 - s0)
    speed = np.sqrt(np.maximum(v0 + (v1 - v0) * ds / (s1 - s0), 0.0))
    total = sd[k] + speed
    return t[k] + np.where(total > 0, 2.0 * ds / np.where(total > 0, total, 1.0), 0.0)


def block_durations(path: Path, grid: Grid, program: Program, sd: FloatArray, t: FloatArray) -> FloatArray:
    """Time (s) spent in every motion block (len(program.motions),)."""
    s, blocks = handovers(path, program)
    times = time_at(grid, sd, t, np.append(s, grid.s[-1]))
    times[-1] = t[-1]
    return np.bincount(blocks, weights=np.diff(times), minlength=len(program.motions))
