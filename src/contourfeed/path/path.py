"""A Path: segments concatenated with a global arc length, placed in machine coordinates."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from contourfeed.errors import GeometryError, SourceLocation
from contourfeed.path.batch import BlendBatch, HelixBatch, LineBatch
from contourfeed.path.blend import Blend
from contourfeed.path.segments import FloatArray, HelicalArc, Line, Segment

_OWN, _LINES, _HELICES, _BLENDS = 0, 1, 2, 3


@dataclass(frozen=True, slots=True)
class SkippedBlock:
    """A block that produced no segment (zero length).

    Parameters
    ----------
    block : int
        Index in ``Program.motions``.
    line : int
        Source line.
    reason : str
        Why it was skipped.
    """

    block: int
    line: int
    reason: str


class Path:
    """Segments in order with a global arc length ``s``.

    Parameters
    ----------
    segments : sequence of Segment
        In path order; consecutive segments must meet (checked to ``join_tolerance`` m).
    origin : array_like (3,)
        Machine coordinates (m) of program zero; the segments are already placed there.
    skipped : sequence of SkippedBlock
        Blocks that produced no segment.
    source : str or None
        Program file name, for messages.

    Attributes
    ----------
    offsets : ndarray (M+1,)
        Global s at the start of every segment and at the end of the path.
    start_pose, end_pose, start_tangent, end_tangent, start_curvature, end_curvature : ndarray (M, 6)
        x, x' and x'' at both ends of every segment (one-sided: each segment's own geometry).
    """

    def __init__(
        self,
        segments: list[Segment] | tuple[Segment, ...],
        origin: FloatArray | tuple[float, float, float] = (0.0, 0.0, 0.0),
        skipped: list[SkippedBlock] | tuple[SkippedBlock, ...] = (),
        source: str | None = None,
        *,
        join_tolerance: float = 1e-9,
    ) -> None:
        self.segments: tuple[Segment, ...] = tuple(segments)
        self.origin = np.asarray(origin, dtype=float).reshape(3)
        self.skipped: tuple[SkippedBlock, ...] = tuple(skipped)
        self.source = source
        lengths = np.array([seg.length for seg in self.segments], dtype=float)
        self.lengths = lengths
        self.offsets = np.concatenate(([0.0], np.cumsum(lengths)))
        m = len(self.segments)
        self._build_batches()
        self._end_states()
        if m > 1:
            gap = np.linalg.norm(self.end_pose[:-1, :3] - self.start_pose[1:, :3], axis=1)
            bad = np.flatnonzero(gap > join_tolerance)
            if bad.size:
                j = int(bad[0])
                after = self.segments[j + 1]
                raise GeometryError(
                    f"segments of blocks {self.segments[j].block} and {after.block} "
                    f"do not meet (gap {gap[j]:.3g} m)",
                    location=SourceLocation(source, after.line),
                )

    def _build_batches(self) -> None:
        """Group segments by form for vectorised evaluation (see ``contourfeed.path.batch``)."""
        lines, helices, blends = [], [], []
        self._batch_kind = np.full(len(self.segments), _OWN, dtype=np.int8)
        self._batch_row = np.zeros(len(self.segments), dtype=np.int64)
        for j, seg in enumerate(self.segments):
            if type(seg) is Line:
                group, kind = lines, _LINES
            elif type(seg) is HelicalArc and seg._table is None:
                group, kind = helices, _HELICES
            elif type(seg) is Blend and seg._offset == 0.0 and seg._ends is not None:
                group, kind = blends, _BLENDS
            else:
                continue
            self._batch_kind[j] = kind
            self._batch_row[j] = len(group)
            group.append(seg)
        self._batches = {_LINES: LineBatch(lines), _HELICES: HelixBatch(helices), _BLENDS: BlendBatch(blends)}

    def _end_states(self) -> None:
        """x, x', x'' at both ends of every segment; lines in one vectorised step."""
        m = len(self.segments)
        pose, tangent, curvature = np.zeros((2, m, 6)), np.zeros((2, m, 6)), np.zeros((2, m, 6))
        lines = np.flatnonzero(self._batch_kind == _LINES)
        if lines.size:
            batch = self._batches[_LINES]
            rows = self._batch_row[lines]
            pose[0, lines] = batch.start[rows]
            pose[1, lines] = batch.start[rows] + self.lengths[lines, None] * batch.rate[rows]
            tangent[:, lines] = batch.rate[rows]
        for j in np.flatnonzero(self._batch_kind != _LINES):
            x, dx, ddx = self.segments[j].ends()
            pose[:, j], tangent[:, j], curvature[:, j] = x, dx, ddx
        self.start_pose, self.end_pose = pose[0], pose[1]
        self.start_tangent, self.end_tangent = tangent[0], tangent[1]
        self.start_curvature, self.end_curvature = curvature[0], curvature[1]

    def __len__(self) -> int:
        return len(self.segments)

    # Per-segment attributes as arrays (M,), built once: callers index them per sample, so a
    # call never costs O(M) Python work (the fit and the checks call per part).
    def _frozen(self, values: np.ndarray) -> np.ndarray:
        values.flags.writeable = False
        return values

    @cached_property
    def segment_blocks(self) -> np.ndarray:
        """(M,) int: index in ``Program.motions`` of each segment's (first) block."""
        return self._frozen(np.fromiter((seg.info.block for seg in self.segments), np.int64, len(self)))

    @cached_property
    def segment_last_blocks(self) -> np.ndarray:
        """(M,) int: index of each segment's last block (a merged or smoothing segment spans several)."""
        return self._frozen(np.fromiter((seg.info.last_block for seg in self.segments), np.int64, len(self)))

    @cached_property
    def segment_lines(self) -> np.ndarray:
        """(M,) int: source line of each segment."""
        return self._frozen(np.fromiter((seg.line for seg in self.segments), np.int64, len(self)))

    @cached_property
    def segment_feeds(self) -> np.ndarray:
        """(M,) float: programmed feed of each segment (m/s; rad/s when rotary-only), inf for rapids."""
        return self._frozen(np.array([np.inf if seg.feed is None else seg.feed for seg in self.segments], dtype=float))

    @property
    def length(self) -> float:
        """Total path parameter length (m, with rad for rotary-only segments)."""
        return float(self.offsets[-1])

    def locate(self, s: FloatArray) -> np.ndarray:
        """Segment index (N,) for global s (N,); a join point belongs to the following segment."""
        s = np.asarray(s, dtype=float)
        return np.clip(np.searchsorted(self.offsets, s, side="right") - 1, 0, len(self.segments) - 1)

    def evaluate(self, s: FloatArray, segment: np.ndarray | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Pose, x' and x'' at global s (N,), each sample with the geometry of ``segment`` (N,).

        Parameters
        ----------
        s : array_like (N,)
            Global path parameter in m.
        segment : array_like of int (N,), optional
            Segment index per sample (default: :meth:`locate`); a join point may be evaluated
            with either neighbour (one-sided).

        Returns
        -------
        x, dx, ddx : ndarray (N, 6)
            Machine-coordinate pose (m, rad) and its derivatives w.r.t. s.
        """
        s = np.asarray(s, dtype=float).reshape(-1)
        index = self.locate(s) if segment is None else np.asarray(segment, dtype=np.int64).reshape(-1)
        if index.shape != s.shape:
            raise ValueError("s and segment must have the same shape")
        if index.size and (index.min() < 0 or index.max() >= len(self.segments)):
            raise IndexError("segment index out of range")
        return self.evaluate_local(s - self.offsets[index], index)

    def evaluate_local(self, local: FloatArray, segment: np.ndarray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`evaluate` at local s (N,) of ``segment`` (N,) (0..length of each segment, m):
        the samples of many segments in one vectorised call."""
        local = np.asarray(local, dtype=float).reshape(-1)
        index = np.asarray(segment, dtype=np.int64).reshape(-1)
        x = np.empty((len(local), 6))
        dx = np.empty((len(local), 6))
        ddx = np.empty((len(local), 6))
        kinds = self._batch_kind[index]
        for kind, batch in self._batches.items():
            chosen = np.flatnonzero(kinds == kind)
            if chosen.size:
                x[chosen], dx[chosen], ddx[chosen] = batch.evaluate(self._batch_row[index[chosen]], local[chosen])
        own = np.flatnonzero(kinds == _OWN)
        if own.size:
            order = own[np.argsort(index[own], kind="stable")]
            bounds = np.flatnonzero(np.diff(index[order])) + 1
            for chunk in np.split(order, bounds):
                j = int(index[chunk[0]])
                x[chunk], dx[chunk], ddx[chunk] = self.segments[j].evaluate(local[chunk])
        return x, dx, ddx
