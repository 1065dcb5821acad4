"""The annotated NC program: the optimised path as RS274/NGC with a feed polynomial per block.

:func:`write_annotated` writes the path the feed was optimised on (smoothing blocks in place),
one NC block per fitted part:

- a block whose part boundaries fall inside it is split there: a line at the point, an arc
  into sub-arcs with their own centre offsets (I J K, incremental, G91.1) and, for a helix,
  their share of the axial travel; an arc of more than one turn gets its P word;
- a smoothing block (a quintic G2 blend, which no G code describes) is written as short G1
  chords within a tenth of its blend tolerance. Each chord is preceded by the comment line
  ``(CFBLEND sigma0 sigma1)``: the share [sigma0, sigma1] of the blend's arc length it stands
  for. The blend itself is determined by the blocks on both sides (their end points, tangents
  and curvatures, :class:`contourfeed.path.blend.Blend`), so a reader that knows the format
  (``contourfeed verify``) rebuilds the exact smoothing block from its neighbours. Where two
  blends meet (the line between two corners used up by their blends, curvature 0 there), no
  block stands between them: the first chord of the second one is preceded by
  ``(CFBLEND 0.0 sigma1 tx ty tz ta tb tc)``, the tangent x' at the junction (x, y, z a unit
  vector; a, b, c in degrees per program length unit);
- every motion block, rapids included, carries exactly one ``(CFPOLY c0 .. c5)`` comment
  (:mod:`contourfeed.execution.cfpoly`): the squared feed in (program units per minute)^2 over the
  block's normalised arc length (for a chord: over its share of the blend, for a rotary-only
  block: over its angle, in (deg/min)^2);
- the F word of a feed block is the smallest step-1 boundary feed over the block, rounded
  down to 0.001 program units per minute: the largest constant feed the machine can hold along
  the whole block, for a controller that ignores the comments;
- the programmed feed (the tool-feed limit the optimisation kept) is written as the modal
  comment line ``(CFFEED f)`` (program units per minute) wherever it changes.

The output keeps the program's length units (G20/G21, switched where the program switches) and
writes every arc in its plane (G17/G18/G19). Coordinates are those of the interpreted program
(LinuxCNC's canonical ones: relative to the work offsets and G92 in force, which are not
written, in the program's units): the output runs in the coordinate system the program
started in, absolute (G90), feed per minute (G94), without cutter compensation (the path is
the compensated one). Path control is G61 (exact path): the corner smoothing is in the
geometry already. Dwells are kept (G4 P); tool changes, spindle, coolant and stops are kept as
comments (``(event M6 T1)``), the program ends with M2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import GeometryError, OutputError
from contourfeed.execution.feedpoly import restrict, restrict_rows
from contourfeed.execution.cfpoly import feed_scale, format_cfpoly, format_cfpoly_rows, to_program_units
from contourfeed.nc.program import Event, Motion
from contourfeed.path.blend import Blend
from contourfeed.path.build import unit_scale
from contourfeed.path.corners import DEFAULT_BLEND_TOLERANCE
from contourfeed.path.nurbs import Nurbs, bezier_pieces
from contourfeed.path.segments import HelicalArc, Line, Segment
from contourfeed.output.chords import blend_chords
from contourfeed.output.program_fit import ProgramFeed
from contourfeed.parallel.forking import available_cores, fork_map

FloatArray = NDArray[np.float64]

#: LinuxCNC's rs274 rejects lines over 252 characters ("Command too long"); room for an N word.
MAX_LINE_LENGTH = 240

#: Share of the blend tolerance a chord may deviate from its smoothing block.
CHORD_SHARE = 0.1

#: Chords whose text is formatted together (one piece of work for a core).
TEXT_CHUNK = 32768


class WrittenBlock(NamedTuple):
    """One motion block of the written program (a named tuple: a CAM program writes hundreds of
    thousands).

    Attributes
    ----------
    line : int
        1-based line in the output.
    kind : str
        ``"rapid"``, ``"line"``, ``"arc"``, ``"nurbs"`` (a G5.2 ... G5.3, the G5.3 line) or
        ``"chord"`` (of a smoothing block).
    segment : int
        Path segment it belongs to.
    s_start, s_end : float
        Extent along the optimised path (m).
    source_line : int
        Line of the original block.
    """

    line: int
    kind: str
    segment: int
    s_start: float
    s_end: float
    source_line: int


@dataclass(frozen=True)
class AnnotatedProgram:
    """The text of an annotated program and where its blocks come from."""

    text: str
    blocks: tuple[WrittenBlock, ...]


def _number(value: float, decimals: int = 10) -> str:
    text = f"{value:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def floor_feed(value: float) -> float:
    """A feed rounded down to 0.001 program units per minute (at least 0.001; a value within
    1e-6 of a step counts as on it, so 90000 stays 90000)."""
    return max(math.floor(round(value * 1000.0, 3)) / 1000.0, 0.001)


#: Header line of the ``segments`` format: what became of the program's rapids.
RAPIDS_AS_FEED = ("rapids are written as G1 with their optimised feed F: a G0 would run at the "
                  "controller's own rapid rate")

#: Largest ratio of the fitted feed within one block of the ``segments`` format.
SEGMENT_RATIO = 1.1

#: Samples per fitted part for the ``segments`` format's cuts.
SEGMENT_SAMPLES = 400


def constant_feed_blocks(s_start: float, s_end: float, coefficients: FloatArray) -> list[tuple[float, float, float]]:
    """Sub-blocks of one fitted part for a constant feed each: (s0, s1, feed in m/s).

    Within a sub-block the fitted feed changes by at most 10 % (max / min <= 1.1) on a dense
    sample, and the feed written is its minimum there. A sub-block that touches a stop (feed 0
    at an end of the part) gets the feed at its other end; it reaches from the stop to where
    the feed first attains a tenth of the part's largest feed.
    """
    # uniform, plus geometric towards both ends (near a stop the feed grows like sqrt(sigma))
    ends = np.geomspace(1e-9, 0.5, SEGMENT_SAMPLES // 2)
    sigma = np.unique(np.concatenate([np.linspace(0.0, 1.0, SEGMENT_SAMPLES + 1), ends, 1.0 - ends]))
    from contourfeed.execution.feedpoly import polyval_sigma

    f = np.sqrt(np.maximum(polyval_sigma(np.asarray(coefficients, dtype=float), sigma), 0.0))
    s = s_start + sigma * (s_end - s_start)
    s[-1] = s_end
    top = float(f.max())
    if top <= 0.0:
        raise OutputError(f"zero feed over the part [{s_start!r}, {s_end!r}] m")
    blocks: list[tuple[float, float, float]] = []
    lo, hi = 0, f.size - 1
    tail: tuple[float, float, float] | None = None
    if f[0] <= 1e-9 * top:
        k = int(np.argmax(f >= 0.1 * top))
        blocks.append((s[0], s[k], float(f[k])))
        lo = k
    if f[-1] <= 1e-9 * top and hi > lo:
        k = int(f.size - 1 - np.argmax(f[::-1] >= 0.1 * top))
        k = max(k, lo)
        tail = (s[k], s[-1], float(f[k]))
        hi = k
    i = lo
    while i < hi:
        run_min = run_max = f[i]
        j = i + 1
        while j <= hi:
            new_min, new_max = min(run_min, f[j]), max(run_max, f[j])
            if new_max > SEGMENT_RATIO * new_min and j > i + 1:
                break
            run_min, run_max = new_min, new_max
            j += 1
        j -= 1
        blocks.append((s[i], s[j], float(run_min)))
        i = j
    if tail is not None and tail[1] > tail[0]:
        blocks.append(tail)
    return [b for b in blocks if b[1] > b[0]]


def _local(s_start: float, s_end: float, offset: float, length: float) -> tuple[float, float]:
    """Local extent of a piece on its segment; ends within rounding of the segment's ends are
    put on them exactly (so a smoothing block's shares start at 0 and end at 1)."""
    a, b = s_start - offset, s_end - offset
    eps = 1e-12 * max(abs(offset) + length, 1.0)
    a = 0.0 if a <= eps else a
    b = length if b >= length - eps else b
    return a, b


def _plane(normal: FloatArray, line: int) -> tuple[str, int, int, bool]:
    """(G17/G18/G19, the two in-plane axes, counter-clockwise) for an arc's unit normal."""
    axis = int(np.argmax(np.abs(normal)))
    if abs(abs(normal[axis]) - 1.0) > 1e-9:
        raise GeometryError(f"arc of line {line}: axis {np.round(normal, 6).tolist()} is not a coordinate axis")
    code, axes = {2: ("G17", (0, 1)), 1: ("G18", (2, 0)), 0: ("G19", (1, 2))}[axis]
    return code, axes[0], axes[1], bool(normal[axis] > 0)


class _Writer:
    def __init__(self, feed: ProgramFeed, header: tuple[str, ...], mode: str = "annotated", jobs: int = 0) -> None:
        self.mode = mode
        self.jobs = jobs or available_cores()
        self.feed = feed
        self.result = feed.result
        self.path = self.result.path
        self.motions = self.result.program.motions
        self.lines: list[str] = []
        self.blocks: list[WrittenBlock] = []
        self.units: str | None = None
        self.plane = "G17"
        self.programmed: float | None = None
        self.rotary = any(abs(v) > 0 for m in self.motions for v in (*m.start[3:], *m.end[3:]))
        # per smoothing block: its chords' (CFBLEND line or None, G1 line, s_start, s_end)
        self._blend_lines: dict[int, list[tuple[str | None, str, float, float]]] = {}
        for text in header:
            self.lines.append(f"({text})")

    # -- helpers -------------------------------------------------------------------------

    def _units_of(self, seg: Segment) -> str:
        return self.motions[seg.info.block].units

    def _coordinates(self, pose: FloatArray, units: str) -> str:
        scale = unit_scale(units)
        xyz = (pose[:3] - self.path.origin) / scale
        words = [f"{axis}{_number(v)}" for axis, v in zip("XYZ", xyz)]
        if self.rotary:
            words += [f"{axis}{_number(math.degrees(v), 8)}" for axis, v in zip("ABC", pose[3:])]
        return " ".join(words)

    def _emit(self, text: str) -> int:
        if len(text) > MAX_LINE_LENGTH:
            raise OutputError(f"output line {len(self.lines) + 1} would be {len(text)} characters long "
                              f"(rs274 accepts {MAX_LINE_LENGTH})")
        self.lines.append(text)
        return len(self.lines)

    def _set_units(self, units: str) -> None:
        if units != self.units:
            self._emit("G21" if units == "mm" else "G20")
            self.units = units
            self.programmed = None

    def _feed_comment(self, seg: Segment, units: str) -> None:
        if seg.feed is None:
            return
        value = seg.feed * feed_scale("deg" if seg.rotary_only else units)  # type: ignore[arg-type]
        if self.programmed is None or abs(value - self.programmed) > 1e-9 * value:
            self._emit(f"(CFFEED {value!r})")
            self.programmed = value

    def _f_word(self, seg: Segment, bound: float | None, units: str) -> str:
        if bound is None:
            return ""
        scale = feed_scale("deg" if seg.rotary_only else units)  # type: ignore[arg-type]
        return f" F{_number(floor_feed(bound * scale), 3)}"

    def _cfpoly(self, coefficients: FloatArray | None, seg: Segment, units: str) -> str:
        if coefficients is None:
            return ""
        return " " + format_cfpoly(to_program_units(coefficients, "deg" if seg.rotary_only else units))  # type: ignore[arg-type]

    # -- blocks ---------------------------------------------------------------------------

    def pieces(self, j: int) -> list[tuple[float, float, FloatArray | None, float | None]]:
        """(s_start, s_end, coefficients or None, feed bound in m/s or None) per block to write."""
        seg = self.path.segments[j]
        fit = self.feed.fit
        out = []
        for p in self.feed.segment_parts(j):
            part = fit.parts[int(p)]
            if self.mode == "annotated":
                bound = None if seg.feed is None else min(self.feed.min_boundary_feed(part.s_start, part.s_end), seg.feed)
                out.append((part.s_start, part.s_end, part.coefficients, bound))
            else:
                # a rapid's optimised feed is kept as an F word too (the block is written as G1)
                for s0, s1, value in constant_feed_blocks(part.s_start, part.s_end, part.coefficients):
                    out.append((s0, s1, None, value if seg.feed is None else min(value, seg.feed)))
        return out

    def segment(self, j: int) -> None:
        seg = self.path.segments[j]
        offset = float(self.path.offsets[j])
        units = self._units_of(seg)
        self._set_units(units)
        if self.mode == "annotated":
            self._feed_comment(seg, units)
        if isinstance(seg, Blend):
            self._blend(j, seg)
            return
        pieces = self.pieces(j)
        if isinstance(seg, Nurbs):
            for piece in pieces:
                self._nurbs(j, seg, offset, units, piece)
            return
        for s_start, s_end, coefficients, bound in pieces:
            a, b = _local(s_start, s_end, offset, seg.length)
            end = seg.evaluate(np.array([b]))[0][0]
            tail = self._f_word(seg, bound, units) + self._cfpoly(coefficients, seg, units)
            if isinstance(seg, Line):
                # segments format: a controller runs G0 at its own rapid rate, so a rapid whose
                # feed was optimised is a G1 with that feed
                code = "G0" if seg.kind == "rapid" and self.mode == "annotated" else "G1"
                text = f"{code} {self._coordinates(end, units)}{tail}"
                kind = "rapid" if seg.kind == "rapid" else "line"
            elif isinstance(seg, HelicalArc):
                text = self._arc(seg, a, b, end, units) + tail
                kind = "arc"
            else:
                raise GeometryError(f"line {seg.line}: cannot write a {type(seg).__name__} segment")
            line = self._emit(text)
            self.blocks.append(WrittenBlock(line, kind, j, s_start, s_end, seg.line))

    def _arc(self, seg: HelicalArc, a: float, b: float, end: FloatArray, units: str) -> str:
        start = seg.evaluate(np.array([a]))[0][0]
        normal = np.asarray(seg.normal, dtype=float)
        plane, i, k, ccw = _plane(normal, seg.line)
        if plane != self.plane:
            self._emit(plane)
            self.plane = plane
        center = np.asarray(seg.center) + normal * float((start[:3] - seg.center) @ normal)
        offset = (center - start[:3]) / unit_scale(units)
        letters = "IJK"
        angle = (b - a) * seg.theta / seg.full_length
        turns = max(1, math.ceil(angle / (2.0 * math.pi) - 1e-9))
        pword = f" P{turns}" if turns > 1 else ""
        return (f"{'G3' if ccw else 'G2'} {self._coordinates(end, units)} "
                f"{letters[i]}{_number(offset[i])} {letters[k]}{_number(offset[k])}{pword}")

    def _nurbs(self, j: int, seg: Nurbs, offset: float, units: str,
               piece: tuple[float, float, FloatArray | None, float | None]) -> None:
        """One part of a NURBS as G5.2 ... G5.3: the program's own NURBS when the part is all of
        it, else the rational Bezier curves of the part (exact, one per knot span, each with
        its share of the part's polynomial)."""
        s_start, s_end, part_c, bound = piece
        a, b = _local(s_start, s_end, offset, seg.length)
        if self.plane != "G17":
            self._emit("G17")  # LinuxCNC's task runs a NURBS as arcs in the active plane
            self.plane = "G17"
        if a == 0.0 and b == seg.length and seg.whole:
            curves = [(seg.control, seg.weights, seg.degree + 1)]
            shares = np.array([0.0, 1.0])
        else:
            curves = [(c, w, len(w)) for c, w in bezier_pieces(seg, a, b)]
            lengths = [Nurbs.bezier(c, w, seg.info).length for c, w, _ in curves]
            shares = np.concatenate([[0.0], np.cumsum(lengths) / sum(lengths)])
            shares[-1] = 1.0
        scale = unit_scale(units)
        origin = self.path.origin[:2]
        for k, (control, weights, order) in enumerate(curves):
            coefficients = part_c
            if part_c is not None and len(curves) > 1:
                coefficients = restrict(part_c, float(shares[k]), float(shares[k + 1]))
            xy = (control[:, :2] - origin) / scale
            w = weights / weights[0]  # the curve is the same for any common factor; P0 = 1
            for i in range(1, len(w)):
                head = "G5.2 " if i == 1 else ""
                tail = f" L{order}" + self._f_word(seg, bound, units) if i == 1 else ""
                self._emit(f"{head}X{_number(xy[i, 0])} Y{_number(xy[i, 1])} P{float(w[i])!r}{tail}")
            line = self._emit("G5.3" + self._cfpoly(coefficients, seg, units).rstrip())
            s0 = s_start + float(shares[k]) * (s_end - s_start)
            s1 = s_end if k == len(curves) - 1 else s_start + float(shares[k + 1]) * (s_end - s_start)
            self.blocks.append(WrittenBlock(line, "nurbs", j, s0, s1, seg.line))

    def _chord_limit(self, seg: Blend) -> float:
        tolerance = seg.info.control.tolerance or self.result.policy.blend_tolerance or DEFAULT_BLEND_TOLERANCE
        return CHORD_SHARE * tolerance

    def _prepare_blends(self) -> None:
        """The pieces of every smoothing block, their chords (all blocks in one search,
        :func:`contourfeed.output.chords.blend_chords`) and the chords' lines
        (:meth:`_chord_lines`)."""
        owners, a, b, limit = [], [], [], []
        pieces = []
        for j, seg in enumerate(self.path.segments):
            if not isinstance(seg, Blend):
                continue
            offset = float(self.path.offsets[j])
            for piece in self.pieces(j):
                lo, hi = _local(piece[0], piece[1], offset, seg.length)
                owners.append(j)
                pieces.append(piece)
                a.append(lo)
                b.append(hi)
                limit.append(self._chord_limit(seg))
        if not owners:
            return
        chords = blend_chords(self.path, np.array(owners, dtype=np.int64), np.array(a), np.array(b), np.array(limit),
                              jobs=self.jobs)
        self._chord_lines(owners, pieces, np.array(a), np.array(b), chords)

    def _chord_lines(self, owners: list[int], pieces: list, a: FloatArray, b: FloatArray,  # type: ignore[type-arg]
                     chords: list[tuple[FloatArray, FloatArray]]) -> None:
        """The text of every chord of every smoothing block, all chords at once (the numbers of
        each as a piece at a time would give them, to the bit): per block, a list of
        (CFBLEND line or None, G1 line, s_start, s_end along the path).

        Parameters
        ----------
        owners : list of int (P,)
            The blend segment of each piece.
        pieces : list (P,)
            :meth:`pieces` entries (s_start, s_end, coefficients or None, feed bound or None).
        a, b : ndarray (P,)
            Local s (m) of each piece's ends on its segment.
        chords : list of (cuts (n+1,), poses (n+1, 6)) (P,)
        """
        segments = self.path.segments
        count = np.array([cuts.size - 1 for cuts, _ in chords], dtype=np.int64)
        of = np.repeat(np.arange(len(chords)), count)
        s0 = np.concatenate([cuts[:-1] for cuts, _ in chords])
        s1 = np.concatenate([cuts[1:] for cuts, _ in chords])
        ends = np.concatenate([poses[1:] for _, poses in chords])
        blends = [segments[j] for j in owners]
        units = [self._units_of(seg) for seg in blends]
        feed_units = ["deg" if seg.rotary_only else u for seg, u in zip(blends, units)]
        offset = np.array([float(self.path.offsets[j]) for j in owners])[of]
        length = np.array([seg.length for seg in blends])[of]
        with_c = np.array([piece[2] is not None for piece in pieces])
        rows = np.flatnonzero(with_c[of])
        rank = np.full(s0.size, -1, dtype=np.int64)  # row of each chord in ``coefficients``
        rank[rows] = np.arange(rows.size)
        coefficients = np.empty((0, 6))
        sig0 = sig1 = np.empty(0)
        if rows.size:
            c = np.array([piece[2] if piece[2] is not None else np.zeros(6) for piece in pieces])[of[rows]]
            ar, br, s0r, s1r = a[of[rows]], b[of[rows]], s0[rows], s1[rows]
            with np.errstate(invalid="ignore", divide="ignore"):
                ta = np.where(s0r == ar, 0.0, (s0r - ar) / (br - ar))
                tb = np.where(s1r == br, 1.0, (s1r - ar) / (br - ar))
            coefficients = restrict_rows(c, ta, tb)
            whole = (ta == 0.0) & (tb == 1.0)
            coefficients[whole] = c[whole]
            squared = np.array([feed_scale(u) ** 2 for u in feed_units])[of[rows]]  # type: ignore[arg-type]
            coefficients = coefficients * squared[:, None]
            with np.errstate(invalid="ignore", divide="ignore"):
                sig0 = np.where(s0r == 0.0, 0.0, s0r / length[rows])
                sig1 = np.where(s1r == length[rows], 1.0, s1r / length[rows])
        bounds: list[float | None] = [pieces[p][3] for p in of.tolist()]
        fed = np.array([self.mode == "annotated" and seg.feed is not None for seg in blends])[of]
        if fed.any():
            seg_feed = np.array([seg.feed if seg.feed is not None else np.inf for seg in blends])[of[fed]]
            for i, value in zip(np.flatnonzero(fed).tolist(),
                                np.minimum(self.feed.min_boundary_feeds(offset[fed] + s0[fed], offset[fed] + s1[fed]),
                                           seg_feed).tolist()):
                bounds[i] = value
        scale = np.array([feed_scale(u) for u in feed_units])[of].tolist()  # type: ignore[arg-type]
        unit = np.array([unit_scale(u) for u in units])[of]
        total = s0.size
        junction = self._junction_tangents(owners, units, of, s0, with_c)

        def texts(k: int) -> list[tuple[str | None, str]]:
            """(CFBLEND line or None, G1 line) of the chords of text chunk k."""
            lo, hi = k * TEXT_CHUNK, min((k + 1) * TEXT_CHUNK, total)
            ranks = rank[lo:hi]
            with_poly = ranks[ranks >= 0]
            polys = iter(format_cfpoly_rows(coefficients[with_poly]) if with_poly.size else [])
            shares = iter(zip(sig0[with_poly].tolist(), sig1[with_poly].tolist()))
            coordinates = self._coordinates_rows(ends[lo:hi], unit[lo:hi])
            out = []
            for i, r in zip(range(lo, hi), ranks.tolist()):
                bound = bounds[i]
                f_word = "" if bound is None else f" F{_number(floor_feed(bound * scale[i]), 3)}"
                if r < 0:
                    out.append((None, f"G1 {coordinates[i - lo]}{f_word}"))
                    continue
                x, y = next(shares)
                out.append((f"(CFBLEND {x!r} {y!r}{junction.get(i, '')})", f"G1 {coordinates[i - lo]}{f_word} {next(polys)}"))
            return out

        # the text of many chords on every core (the same strings in any worker: pure formatting)
        count = -(-total // TEXT_CHUNK)
        written: list[list[tuple[str | None, str]]] = [[]] * count
        for k, found in fork_map(texts, count, self.jobs):
            written[k] = found
        start, stop = (offset + s0).tolist(), (offset + s1).tolist()
        lines = self._blend_lines
        chord_texts = (item for chunk in written for item in chunk)
        for i, j in enumerate(np.asarray(owners)[of].tolist()):
            share, text = next(chord_texts)
            lines.setdefault(j, []).append((share, text, start[i], stop[i]))

    def _junction_tangents(self, owners: list[int], units: list[str], of: NDArray[np.int64], s0: FloatArray,
                           with_c: NDArray[np.bool_]) -> dict[int, str]:
        """The tangent words of the chords (by index) that start a smoothing block right after
        another one: its x' there, in the output's units (see the module notes)."""
        segments = self.path.segments
        follows = np.array([j > 0 and isinstance(segments[j - 1], Blend) for j in owners])
        chosen = np.flatnonzero(follows[of] & (s0 == 0.0) & with_c[of])
        out = {}
        for i in chosen.tolist():
            p = int(of[i])
            tangent = segments[owners[p]].ends()[1][0].copy()
            tangent[3:] = np.degrees(tangent[3:]) * unit_scale(units[p])  # rad/m -> deg per unit
            out[i] = "".join(f" {float(v)!r}" for v in tangent)
        return out

    def _blend(self, j: int, seg: Blend) -> None:
        """The chords of a smoothing block (their lines from :meth:`_chord_lines`)."""
        for share, text, s_start, s_end in self._blend_lines.get(j, []):
            if share is not None:
                self._emit(share)
            line = self._emit(text)
            self.blocks.append(WrittenBlock(line, "chord", j, s_start, s_end, seg.line))

    def _coordinates_rows(self, poses: FloatArray, scale: FloatArray) -> list[str]:
        """:meth:`_coordinates` of poses (M, 6), row i in units of ``scale[i]`` m."""
        xyz = ((poses[:, :3] - self.path.origin) / scale[:, None]).tolist()
        if not self.rotary:
            return [f"X{_number(x)} Y{_number(y)} Z{_number(z)}" for x, y, z in xyz]
        abc = np.degrees(poses[:, 3:]).tolist()
        return [f"X{_number(p[0])} Y{_number(p[1])} Z{_number(p[2])} "
                f"A{_number(r[0], 8)} B{_number(r[1], 8)} C{_number(r[2], 8)}" for p, r in zip(xyz, abc)]

    def event(self, item: Event) -> None:
        if item.kind == "dwell":
            self._emit(f"G4 P{_number(item.seconds, 6)}")
        elif item.kind in ("stop", "tool_change", "spindle", "coolant"):
            text = item.text.replace("(", "[").replace(")", "]")
            self._emit(f"(event {text})")

    def run(self) -> AnnotatedProgram:
        units0 = self.motions[0].units if self.motions else "mm"
        self._prepare_blends()
        self._emit("G90 G91.1 G94 G40 G49 G17 G61")
        self._set_units(units0)
        items = self.result.program.items
        # events between motions: flushed before the first segment of a later block
        pending: list[tuple[int, Event]] = []
        index = 0
        for item in items:
            if isinstance(item, Motion):
                index += 1
            elif isinstance(item, Event):
                pending.append((index, item))
        position = 0
        for j, seg in enumerate(self.path.segments):
            while position < len(pending) and pending[position][0] <= seg.info.block:
                self.event(pending[position][1])
                position += 1
            self.segment(j)
        for _, item in pending[position:]:
            self.event(item)
        self._emit("M2")
        return AnnotatedProgram("\n".join(self.lines) + "\n", tuple(self.blocks))


def write_annotated(feed: ProgramFeed, *, header: tuple[str, ...] = (), jobs: int = 0) -> AnnotatedProgram:
    """The annotated program of a fitted feed (see the module notes).

    Parameters
    ----------
    feed : ProgramFeed
        From :func:`contourfeed.output.program_fit.fit_program_feed`.
    header : tuple of str
        Comment lines for the top of the program (without parentheses).
    jobs : int
        Worker processes for the chords of the smoothing blocks (0: every core; the same text
        with any number).

    Returns
    -------
    AnnotatedProgram
    """
    return _Writer(feed, tuple(h.replace("(", "[").replace(")", "]") for h in header), jobs=jobs).run()


def write_segments(feed: ProgramFeed, *, header: tuple[str, ...] = ()) -> AnnotatedProgram:
    """Plain G1/G2/G3 blocks with a constant F each, for any RS274 controller.

    Each fitted part is cut by :func:`constant_feed_blocks` (the fitted feed changes by at most
    10 % within a block, F its minimum there, rounded down); smoothing blocks are chords as in
    :func:`write_annotated` (without CFBLEND). Rapids are written as G1 with the optimised feed
    (a controller runs every G0 at its own rapid rate, which would lose the optimised feed and
    gain nothing from the pieces): the header says so. No other comments.
    """
    header = tuple(h.replace("(", "[").replace(")", "]") for h in header) + (RAPIDS_AS_FEED,)
    return _Writer(feed, header, mode="segments").run()
