"""Chords of smoothing blocks: as few G1 chords as keep the tolerance, for all blocks at once.

A controller follows a smoothing block (a quintic blend) as the written G1 chords. Each piece
[a, b] of a blend (local s, m) gets n chords of equal length, n the smallest power of two for
which every chord stays within ``limit`` of the curve: the distance of the curve from its chord,
probed at 7 interior points per chord, at most ``limit / 2`` (n at most 4096). The search
doubles n from 1 for every piece together, one vectorised evaluation of all pending pieces'
chord ends and probes per round (:meth:`contourfeed.path.Path.evaluate_local`), instead of a
Python call per piece and try: the writer's cost on CAM programs with thousands of blends.
The pieces are searched in chunks of :data:`CHUNK_PIECES`: every round of a chunk costs as
much as its pending pieces, and a chunk ends with its last piece, so small chunks stop
carrying the few pieces that need many chords (measured on a 15 000-block CAM raster, 3 447
pieces: 1.6-1.8 s in one chunk, 0.8-0.9 s in chunks of 512, the same chords).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.parallel.forking import fork_map
from contourfeed.path import Path

FloatArray = NDArray[np.float64]

#: Probes per chord (interior points at 1/8 .. 7/8 of its length).
_PROBES = np.linspace(0.0, 1.0, 9)[1:-1]

#: Most chords per piece.
MAX_CHORDS = 4096

#: Pieces searched together.
CHUNK_PIECES = 512

#: Fewest chunks worth worker processes (below, forking costs more than it saves).
MIN_FORK_CHUNKS = 8


def blend_chords(path: Path, segment: NDArray[np.int64], a: FloatArray, b: FloatArray,
                 limit: FloatArray, *, jobs: int = 1) -> list[tuple[FloatArray, FloatArray]]:
    """Chord ends of every piece.

    Parameters
    ----------
    path : Path
    segment : ndarray of int (P,)
        The blend segment of each piece.
    a, b : ndarray (P,)
        Local s (m) of the piece's ends on its segment.
    limit : ndarray (P,)
        Largest distance (m) of the curve from a chord, times 2 (see the module notes).
    jobs : int
        Worker processes for the chunks (:func:`contourfeed.parallel.forking.fork_map`; the
        same chords with any number).

    Returns
    -------
    list of (cuts, poses)
        Per piece: local s of the chord ends (n+1,) and the poses there (n+1, 6).
    """
    count = -(-len(segment) // CHUNK_PIECES)

    def chunk(k: int) -> list[tuple[FloatArray, FloatArray]]:
        part = slice(k * CHUNK_PIECES, (k + 1) * CHUNK_PIECES)
        return _search(path, segment[part], a[part], b[part], limit[part])

    # the chunks on every core (each chunk's search is the same in any process)
    found: list[list[tuple[FloatArray, FloatArray]]] = [[]] * count
    for k, chords in fork_map(chunk, count, jobs if count >= MIN_FORK_CHUNKS else 1):
        found[k] = chords
    return [chords for part in found for chords in part]


def _search(path: Path, segment: NDArray[np.int64], a: FloatArray, b: FloatArray,
            limit: FloatArray) -> list[tuple[FloatArray, FloatArray]]:
    """The doubling search of :func:`blend_chords` for one chunk of pieces."""
    count = len(segment)
    n = np.ones(count, dtype=np.int64)
    out: list[tuple[FloatArray, FloatArray] | None] = [None] * count
    pending = np.arange(count)
    while pending.size:
        chords = n[pending]
        total = int(chords.sum())
        # the chord ends of every pending piece, as np.linspace(a, b, n + 1) gives them
        # (j * step + a, the last one b), all pieces in one array
        first = np.concatenate(([0], np.cumsum(chords + 1)[:-1]))
        piece = np.repeat(np.arange(pending.size), chords + 1)
        j = np.arange(total + pending.size) - first[piece]
        lo_end, hi_end = a[pending], b[pending]
        ends = j * ((hi_end - lo_end) / chords)[piece] + lo_end[piece]
        ends[first] = lo_end
        ends[first + chords] = hi_end
        # chord c of piece i runs from end (first_i + k) to (first_i + k + 1)
        chord_start = np.repeat(first, chords) + (np.arange(total) - np.repeat(np.cumsum(chords) - chords, chords))
        starts = ends[chord_start]
        widths = ends[chord_start + 1] - starts
        probe = (starts[:, None] + widths[:, None] * _PROBES[None, :]).ravel()
        owner = np.concatenate([np.repeat(segment[pending], chords + 1),
                                np.repeat(segment[pending], chords * _PROBES.size)])
        pose = path.evaluate_local(np.concatenate([ends, probe]), owner)[0]
        at_ends = pose[: ends.size, :3]
        x = pose[ends.size:, :3].reshape(total, _PROBES.size, 3)
        p0, p1 = at_ends[chord_start], at_ends[chord_start + 1]
        d = p1 - p0
        length = np.maximum(np.linalg.norm(d, axis=1), 1e-300)
        rel = x - p0[:, None, :]
        along = np.einsum("nkj,nj->nk", rel, d) / length[:, None]
        dist = np.linalg.norm(rel - along[:, :, None] * (d / length[:, None])[:, None, :], axis=2).max(axis=1)
        worst = np.maximum.reduceat(dist, np.cumsum(chords) - chords)
        done = (worst <= 0.5 * limit[pending]) | (chords >= MAX_CHORDS)
        for local, i in enumerate(pending):
            if done[local]:
                lo = int(first[local])
                out[i] = (ends[lo: lo + int(chords[local]) + 1], pose[lo: lo + int(chords[local]) + 1])
        pending = pending[~done]
        n[pending] *= 2
    return out  # type: ignore[return-value]
