"""Verification of an annotated program by simulated execution on the exact machine model.

:func:`verify_program` reads an annotated program (written by :mod:`contourfeed.output.writer`, or
edited by hand) with the built-in interpreter, builds its path as written (no further corner
smoothing: the output is G61; chords marked ``(CFBLEND sigma0 sigma1)`` are replaced by the
smoothing block their neighbours determine, :class:`contourfeed.path.blend.Blend`), reads the
``(CFPOLY ..)`` polynomial of every motion block and runs the feed as an interpolator would
(:func:`contourfeed.execution.interpolator.execute`: sd = sqrt(P(s)), sdd = P'(s)/2 at the servo period).
At every step it evaluates the machine's exact model with x' = dx/ds sd and
x'' = d2x/ds2 sd^2 + dx/ds sdd:

- tool feed: sd / programmed feed (the modal ``(CFFEED f)`` comment; a block after none uses
  its F word; rapids have no tool-feed limit),
- actuator speed: |q_dot_j| / speed_j,
- actuator force: |tau_j| / force_j from the machine's inverse dynamics plus friction
  (viscous, and Coulomb with the sign of q_dot_j; at rest, sd = 0, with the sign of the motion
  that starts or ends there, the one-sided limit the optimisation keeps),
- actuator acceleration: |q_ddot_j| / acceleration_j, where the machine has such limits,

- with a tool jerk or actuator force-rate limit (the arguments, else the program's
  ``(CFJERK ..)`` / ``(CFFORCERATE ..)`` header comments, else the machine's): tool jerk and
  force rate of the executed profile, inside the pieces and as steps at their boundaries
  (:mod:`contourfeed.execution.rates`),

and reports the largest utilisation of each with its place (line, s, actuator) and the
executed duration (motion plus dwells). A block that becomes several motions (G5.2/G5.3 read as
LinuxCNC's biarcs, ``nurbs="biarcs"``; G5, G5.1) spreads its polynomial over them by their
share of its arc length. A motion block without a CFPOLY comment is an
:class:`~contourfeed.errors.NCError` naming its line.
"""

from __future__ import annotations

import bisect
import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple
from pathlib import Path as FilePath

import numpy as np
from numpy.typing import NDArray

from contourfeed.dynamics.third_order import ThirdOrderLimits, resolve_limits
from contourfeed.errors import ConfigurationError, NCError, SourceLocation
from contourfeed.execution.interpolator import DEFAULT_PERIOD, Execution, execute
from contourfeed.execution.feedpoly import PiecewiseFeed, restrict
from contourfeed.execution.limits_header import read_third_order_header
from contourfeed.execution.peaks import LimitPeak, largest
from contourfeed.execution.rates import ThirdOrderMeasurement, measure_third_order
from contourfeed.machines import load_machine
from contourfeed.machines.base import Machine, motion_and_forces
from contourfeed.execution.cfpoly import feed_scale, find_cfpoly
from contourfeed.nc.program import Event, Program
from contourfeed.nc.setup import NCSetup
from contourfeed.parallel.forking import Deferred, available_cores, fork_map, start
from contourfeed.path import Path
from contourfeed.path.blend import Blend
from contourfeed.path.build import build_path, unit_scale
from contourfeed.path.segments import Segment, SegmentInfo

FloatArray = NDArray[np.float64]

#: A program passes when every utilisation is at most this.
TOLERANCE = 1.001

#: Steps per model evaluation (bounds the scratch memory).
CHUNK = 32768

_BLEND = re.compile(r"\(\s*cfblend\s+(\S+)\s+(\S+)\s*\)", re.IGNORECASE)
#: The first CFBLEND of a smoothing block right after another one: the junction tangent too.
_BLEND_TANGENT = re.compile(r"\(\s*cfblend\s+(\S+)\s+(\S+)((?:\s+\S+){6})\s*\)", re.IGNORECASE)
_FEED = re.compile(r"\(\s*cffeed\s+(\S+)\s*\)", re.IGNORECASE)
_ORIGIN = re.compile(r"\(\s*cforigin\s+(\S+)\s+(\S+)\s+(\S+)\s*\)", re.IGNORECASE)


@dataclass(frozen=True)
class Verification:
    """Result of :func:`verify_program`.

    Attributes
    ----------
    duration_s : float
        Executed duration (motion plus dwells), s.
    motion_duration_s : float
        Executed duration of the motion alone, s.
    peaks : dict of str to LimitPeak
        ``tool_feed``, ``actuator_speed``, ``actuator_force`` (and ``actuator_acceleration``
        where the machine limits it); with third-order limits also ``tool_jerk`` (actuator =
        the axis) and ``actuator_force_rate``, whose ``place`` says whether the peak is inside
        a piece or a step (:mod:`contourfeed.execution.rates`).
    steps : int
        Servo steps evaluated.
    period : float
        Servo period, s.
    third_order : ThirdOrderMeasurement or None
        With a jerk or force-rate limit: the limits, their sources, the peaks per place and
        the Coulomb steps (excluded from the force rate).
    """

    duration_s: float
    motion_duration_s: float
    peaks: dict[str, LimitPeak]
    steps: int
    period: float
    third_order: ThirdOrderMeasurement | None = None

    @property
    def max_utilization(self) -> dict[str, float]:
        return {name: peak.value for name, peak in self.peaks.items()}

    @property
    def ok(self) -> bool:
        """Every utilisation at most :data:`TOLERANCE`."""
        return all(peak.value <= TOLERANCE for peak in self.peaks.values())

    def to_json_dict(self) -> dict[str, object]:
        """The ``"verification"`` entry of the report JSON."""
        return {"duration_s": self.duration_s, "max_utilization": self.max_utilization, "ok": self.ok,
                "peaks": {name: peak.to_json_dict() for name, peak in self.peaks.items()},
                "steps": self.steps, "period_s": self.period,
                **({} if self.third_order is None else {"third_order": self.third_order.to_json_dict()})}


class _Piece(NamedTuple):
    segment: int
    line: int
    s0: float
    s1: float
    coefficients: FloatArray  # (6,) SI


def header_origin(text: str) -> FloatArray | None:
    """Program zero in machine coordinates (m) from a ``(CFORIGIN x y z)`` comment (mm)."""
    match = _ORIGIN.search(text)
    if match is None:
        return None
    try:
        return np.array([float(v) for v in match.groups()]) * 1e-3
    except ValueError:
        return None


_Annotations = tuple[dict[int, tuple[float, ...]], dict[int, tuple[float, ...]], dict[int, float]]


def _annotations(text: str, source: str) -> _Annotations:
    """CFPOLY per line, CFBLEND shares per motion line (the comment line before it; with the
    junction tangent, 6 more numbers, where a smoothing block follows another), and the
    programmed feed in force at every line that changes it."""
    polys = {c.line: c.coefficients for c in find_cfpoly(text, file=source)}
    blends: dict[int, tuple[float, ...]] = {}
    feeds: dict[int, float] = {}
    pending: tuple[float, ...] | None = None
    for number, content in enumerate(text.splitlines(), start=1):
        if "(" not in content:
            continue
        # the keywords' regular expressions only where the line holds them (case-insensitive)
        low = content.lower()
        match = (_BLEND.search(content) or _BLEND_TANGENT.search(content)) if "cfblend" in low else None
        if match is not None:
            try:
                pending = (float(match.group(1)), float(match.group(2)))
                if match.re is _BLEND_TANGENT:
                    pending += tuple(float(v) for v in match.group(3).split())
            except ValueError:
                raise NCError("CFBLEND needs two numbers (and the junction tangent, six)",
                              location=SourceLocation(source, number, match.start() + 1)) from None
            continue
        feed = _FEED.search(content) if "cffeed" in low else None
        if feed is not None:
            try:
                feeds[number] = float(feed.group(1))
            except ValueError:
                raise NCError("CFFEED needs a number", location=SourceLocation(source, number, feed.start() + 1)) from None
        if pending is not None and number in polys:
            blends[number] = pending
            pending = None
    return polys, blends, feeds


def _junction_tangent(share: tuple[float, ...], units: str, source: str, line: int) -> FloatArray:
    """x' (6,) in m, rad at the start of a smoothing block that follows another, from its
    first ``(CFBLEND 0.0 sigma1 tx ty tz ta tb tc)`` (a, b, c in degrees per program unit)."""
    if len(share) != 8:
        raise NCError("the first chord of a smoothing block right after another one needs the junction "
                      "tangent in its CFBLEND: (CFBLEND 0.0 sigma1 tx ty tz ta tb tc)",
                      location=SourceLocation(source, line, 1))
    tangent = np.array(share[2:], dtype=float)
    tangent[3:] = np.radians(tangent[3:]) / unit_scale(units)
    return tangent


def _programmed_feed(lines: list[int], feeds: dict[int, float], line: int) -> float | None:
    """The CFFEED in force at ``line`` (``lines``: the sorted lines of ``feeds``)."""
    k = bisect.bisect_right(lines, line)
    return feeds[lines[k - 1]] if k else None


def build_verified_path(program: Program, text: str, origin: FloatArray, *,
                        annotations: Deferred[_Annotations] | None = None) -> tuple[Path, list[_Piece], list[float]]:
    """The path as written (smoothing blocks rebuilt from CFBLEND chords) and its feed pieces.

    Two passes: the first takes the written blocks in order and notes each smoothing block's
    end states (the neighbours' own), the second builds all smoothing blocks at once
    (:meth:`Blend.many`, as the optimisation builds them) and places the pieces on the path.

    Returns the path, the pieces (segment, line, s range, SI coefficients) and, per segment,
    the programmed feed (m/s; inf for rapids). ``annotations``: the text's annotations being
    read in a worker (:func:`contourfeed.parallel.forking.start` of :func:`_annotations`),
    default read here.
    """
    source = program.source
    raw = build_path(program, origin)
    polys, blend_lines, feeds = annotations.result() if annotations is not None else _annotations(text, source)
    feed_lines = sorted(feeds)
    motions = program.motions
    segments: list[Segment | None] = []
    # per piece: segment index, line, where on the segment (shares of a blend, or the whole
    # segment: None), the block's share of its polynomial (None: all of it); the CFPOLY
    # coefficients and their units' squared feed scale, converted to SI together at the end
    placed: list[tuple[int, int, tuple[float, float] | None, tuple[float, float] | None]] = []
    written: list[tuple[float, ...]] = []
    squared_scale: list[float] = []
    limits: list[float] = []
    blend_at: list[int] = []  # segment index of each smoothing block
    ends: list[tuple[tuple[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray, FloatArray]]] = []
    infos: list[SegmentInfo] = []
    j = 0
    raw_segments = raw.segments
    while j < len(raw_segments):
        seg = raw_segments[j]
        line = seg.line
        if line not in polys:
            raise NCError(f"motion block without a (CFPOLY c0 .. c5) comment (block {seg.info.block})",
                          location=SourceLocation(source, line, 1))
        motion = motions[seg.info.block]
        units = "deg" if seg.rotary_only else motion.units
        programmed = _programmed_feed(feed_lines, feeds, line)
        if seg.feed is None:
            limit = np.inf
        elif programmed is not None:
            limit = programmed / feed_scale(units)
        else:
            limit = float(seg.feed)
        if line in blend_lines and blend_lines[line][0] == 0.0:
            # a run of chords standing for one smoothing block
            group = [j]
            while blend_lines.get(raw_segments[group[-1]].line, (0.0, 0.0))[1] < 1.0 - 1e-12:
                nxt = group[-1] + 1
                if nxt >= len(raw_segments) or raw_segments[nxt].line not in blend_lines:
                    raise NCError("CFBLEND chords end before the share 1", location=SourceLocation(source, line, 1))
                group.append(nxt)
            if j == 0 or group[-1] + 1 >= len(raw_segments):
                raise NCError("CFBLEND chords need a block on both sides", location=SourceLocation(source, line, 1))
            after = raw_segments[group[-1] + 1]
            if segments[-1] is None:  # right after another smoothing block: its end state
                x0, dx0, ddx0 = (np.stack([e, e]) for e in ends[-1][1])
            else:
                x0, dx0, ddx0 = segments[-1].ends()
            x1, dx1, ddx1 = after.ends()
            if blend_lines.get(after.line, (1.0,))[0] == 0.0:
                # another smoothing block follows: the used-up line between them, with the
                # tangent its first CFBLEND gives, curvature 0
                dx1, ddx1 = dx1.copy(), np.zeros_like(ddx1)
                dx1[0] = _junction_tangent(blend_lines[after.line], motions[after.info.block].units, source,
                                           after.line)
            infos.append(SegmentInfo(block=seg.info.block, line=line, kind="blend", feed=seg.feed,
                                     last_block=raw_segments[group[-1]].info.block, source=source))
            ends.append(((x0[1], dx0[1], ddx0[1]), (x1[0], dx1[0], ddx1[0])))
            index = len(segments)
            blend_at.append(index)
            segments.append(None)
            limits.append(limit)
            square = feed_scale(units) ** 2  # type: ignore[arg-type]
            for k in group:
                chord = raw_segments[k]
                placed.append((index, chord.line, blend_lines[chord.line], None))
                written.append(polys[chord.line])
                squared_scale.append(square)
            j = group[-1] + 1
            continue
        # a block that is several motions (a G5.2 NURBS read as LinuxCNC's biarcs, G5, G5.1)
        # spreads its polynomial over them by their share of its arc length
        group = j + 1
        while group < len(raw_segments) and raw_segments[group].line == line and line not in blend_lines:
            group += 1
        square = feed_scale(units) ** 2  # type: ignore[arg-type]
        if group == j + 1:  # the common case: one motion, all of the polynomial
            placed.append((len(segments), line, None, None))
            written.append(polys[line])
            squared_scale.append(square)
            segments.append(seg)
            limits.append(limit)
            j = group
            continue
        lengths = np.array([raw_segments[k].length for k in range(j, group)])
        shares = np.concatenate([[0.0], np.cumsum(lengths) / lengths.sum()])
        shares[-1] = 1.0
        for k in range(j, group):
            placed.append((len(segments), line, None, (float(shares[k - j]), float(shares[k - j + 1]))))
            written.append(polys[line])
            squared_scale.append(square)
            segments.append(raw_segments[k])
            limits.append(limit)
        j = group
    if ends:
        states = tuple(tuple(np.array([e[side][m] for e in ends]) for m in range(3)) for side in range(2))
        for index, blend in zip(blend_at, Blend.many(states[0], states[1], infos, np.zeros((len(ends), 2)))):
            segments[index] = blend
    path = Path(segments, origin, raw.skipped, source, join_tolerance=1e-7)  # type: ignore[arg-type]
    # the pieces' ends on the path's own offsets
    offsets = path.offsets.tolist()
    # from_program_units of every piece at once (the same division, row by row)
    coefficients = np.array(written, dtype=float).reshape(-1, 6) / np.array(squared_scale)[:, None]
    pieces = []
    for (index, line, share, part), c in zip(placed, coefficients):
        if part is not None:
            c = restrict(c, part[0], part[1])
        lo, hi = offsets[index], offsets[index + 1]
        if share is None:
            s0, s1 = lo, hi
        else:
            length = path.segments[index].length
            s0, s1 = lo + share[0] * length, lo + share[1] * length
            s0 = lo if abs(s0 - lo) <= 1e-12 * max(1.0, hi) else s0
            s1 = hi if abs(s1 - hi) <= 1e-12 * max(1.0, hi) else s1
        pieces.append(_Piece(index, line, s0, s1, c))
    return path, pieces, limits


_peak = largest


def measure_execution(machine: Machine, path: Path, run: Execution, piece_segment: NDArray[np.int64],
                      piece_line: NDArray[np.int64], feed_limit: FloatArray, *, feed: PiecewiseFeed | None = None,
                      third_order: ThirdOrderLimits | None = None, jobs: int = 0) -> dict[str, LimitPeak]:
    """The largest utilisation of every limit over the servo steps of an execution.

    Parameters
    ----------
    machine : Machine
    path : Path
        The path the feed runs along.
    run : Execution
        The servo steps (:func:`contourfeed.execution.interpolator.execute` of the feed).
    piece_segment, piece_line : ndarray of int (K,)
        Path segment and source line of every part of the feed.
    feed_limit : ndarray (M,)
        Programmed feed per path segment (m/s; inf for rapids).
    feed : PiecewiseFeed, optional
        The squared feed ``run`` executes (needed with ``third_order``).
    third_order : ThirdOrderLimits, optional
        Tool jerk and force-rate limits: adds ``tool_jerk`` and ``actuator_force_rate``
        (:func:`contourfeed.execution.rates.measure_third_order`, inside the pieces and the
        steps at their boundaries).
    jobs : int
        Worker processes for the chunks of servo steps (0: every core, 1: none); the peaks are
        the same with any number (:func:`contourfeed.parallel.forking.fork_map`).

    Returns
    -------
    dict of str to LimitPeak
        ``tool_feed``, ``actuator_speed``, ``actuator_force`` (and ``actuator_acceleration``;
        ``tool_jerk``, ``actuator_force_rate``).
    """
    lim, friction = machine.limits, machine.friction
    names = tuple(machine.actuator_names)
    worst: dict[str, LimitPeak] = {}

    def keep(name: str, peak: LimitPeak) -> None:
        if name not in worst or peak.value > worst[name].value:
            worst[name] = peak

    def chunk_peaks(index: int) -> dict[str, LimitPeak]:
        part = slice(index * CHUNK, (index + 1) * CHUNK)
        found: dict[str, LimitPeak] = {}

        def keep(name: str, peak: LimitPeak) -> None:
            if name not in found or peak.value > found[name].value:
                found[name] = peak

        s, sd, sdd, t = run.s[part], run.sd[part], run.sdd[part], run.t[part]
        k = np.minimum(run.part[part], piece_segment.size - 1)
        seg = piece_segment[k]
        x, dx, ddx = path.evaluate(s, seg)
        xd = dx * sd[:, None]
        xdd = ddx * (sd**2)[:, None] + dx * sdd[:, None]
        qd, qdd, rigid = motion_and_forces(machine, x, xd, xdd)
        # friction: viscous plus Coulomb with the sign of the actuator's motion; at rest (a stop,
        # sd = 0) the one-sided limit from the direction the path moves in (as the solver's rows)
        direction = qd
        rest = np.flatnonzero(sd <= 0.0)
        if rest.size:
            direction = qd.copy()
            direction[rest] = machine.actuator_motion(x[rest], dx[rest], np.zeros_like(dx[rest]))[1]
        tau = rigid + friction.coulomb * np.sign(direction) + friction.viscous * qd
        lines = piece_line[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            tool = np.where(np.isfinite(feed_limit[seg]), sd / feed_limit[seg], 0.0)
        keep("tool_feed", _peak(tool, (None,), lines, s, t))
        keep("actuator_speed", _peak(np.abs(qd) / np.asarray(lim.speed), names, lines, s, t))
        keep("actuator_force", _peak(np.abs(tau) / np.asarray(lim.force), names, lines, s, t))
        if lim.acceleration is not None:
            keep("actuator_acceleration", _peak(np.abs(qdd) / np.asarray(lim.acceleration), names, lines, s, t))
        return found

    # the chunks on every core, their peaks taken in step order (the first of equal peaks wins,
    # as in one pass)
    chunks = -(-run.s.size // CHUNK)
    found: list[dict[str, LimitPeak]] = [{}] * chunks
    for index, peaks in fork_map(chunk_peaks, chunks, jobs or available_cores()):
        found[index] = peaks
    for peaks in found:
        for name, peak in peaks.items():
            keep(name, peak)
    if third_order is not None and third_order.active:
        if feed is None:
            raise ConfigurationError("measure_execution: third-order limits need the executed feed (feed=)")
        worst.update(measure_third_order(machine, path, run, feed, piece_segment, piece_line, third_order).peaks)
    return worst


def _third_order_limits(machine: Machine, text: str, source: str,
                        jerk: float | list[float] | FloatArray | None,
                        force_rate: float | list[float] | FloatArray | None) -> tuple[ThirdOrderLimits, dict[str, str]]:
    """The jerk and force-rate limits of a verification and where each came from: the
    arguments, else the program's header comments, else the machine's limits."""
    header_jerk, header_rate = read_third_order_header(text, len(machine.actuator_names), source)
    sources: dict[str, str] = {}
    chosen = []
    for name, given, header, own in (("jerk", jerk, header_jerk, machine.limits.jerk),
                                     ("force_rate", force_rate, header_rate, machine.limits.force_rate)):
        value = given if given is not None else header
        if value is not None or own is not None:
            sources[name] = "option" if given is not None else "header" if header is not None else "machine"
        chosen.append(value)
    return resolve_limits(machine, chosen[0], chosen[1]), sources


def verify_program(
    program: str | os.PathLike[str],
    machine: Machine | str = "hexaglide",
    *,
    origin: FloatArray | tuple[float, float, float] | None = None,
    period: float = DEFAULT_PERIOD,
    text: str | None = None,
    nc_setup: NCSetup | None = None,
    progress: Callable[[str], None] | None = None,
    jerk: float | list[float] | FloatArray | None = None,
    force_rate: float | list[float] | FloatArray | None = None,
) -> Verification:
    """Execute an annotated program at the servo period and measure every limit.

    Parameters
    ----------
    program : path-like
        The annotated NC file (its name is used in messages when ``text`` is given).
    machine : Machine or str
    origin : array_like (3,), optional
        Machine coordinates (m) of program zero; default the program's ``(CFORIGIN x y z)``
        comment (mm), else the working-volume centre.
    period : float
        Servo period, s.
    text : str, optional
        The program text (default: read from ``program``).
    nc_setup : NCSetup, optional
        Tool table and parameter file the program is interpreted with (the built-in
        interpreter always: it reads the CFPOLY comments); its ``nurbs`` says whether G5.2/G5.3
        runs along the exact curve (default) or along LinuxCNC's biarcs (each G5.3 block's
        polynomial spread over its biarcs by arc-length share, as LinuxCNC's task runs it).
    progress : callable, optional
        ``progress(stage)`` as each stage starts: ``"read"``, ``"execute"``, ``"measure"``.
    jerk : float or sequence, optional
        Tool jerk limit (SI: one value for X Y Z in m/s^3, or 3, or 6 with A B C in rad/s^3);
        default the program's ``(CFJERK ..)`` comment, else the machine's ``limits.jerk``.
    force_rate : float or sequence, optional
        Actuator force-rate limit (N/s; one value or one per actuator); default the
        program's ``(CFFORCERATE ..)`` comment, else the machine's ``limits.force_rate``.
        With neither limit from any source, no third-order peak is measured.

    Returns
    -------
    Verification
    """
    from contourfeed.nc import interpret

    source = str(program)
    if text is None:
        file = FilePath(program)
        if not file.is_file():
            raise ConfigurationError(f"program {source!r}: no such file")
        text = file.read_text(encoding="utf-8", errors="replace")
    if not (period > 0 and np.isfinite(period)):
        raise ConfigurationError(f"servo period must be positive (got {period!r})")
    machine = load_machine(machine)
    if origin is None:
        origin = header_origin(text)
    if origin is None:
        box = machine.working_volume
        origin = 0.5 * (np.asarray(box.lower) + np.asarray(box.upper))
    origin = np.asarray(origin, dtype=float).reshape(3)
    limits, sources = _third_order_limits(machine, text, source, jerk, force_rate)
    tick = progress or (lambda stage: None)
    tick("read")
    tools = nc_setup.tools if nc_setup is not None else None
    parameters = nc_setup.parameters if nc_setup is not None else None
    nurbs = nc_setup.nurbs if nc_setup is not None else "exact"
    # the comments are read on another core while the program is interpreted and its path built
    annotations = start(lambda: _annotations(text, source))
    try:
        parsed = interpret(text, filename=source, tools=tools, parameters=parameters, nurbs=nurbs)
        path, pieces, feed_limits = build_verified_path(parsed, text, origin, annotations=annotations)
    finally:
        annotations.cancel()  # after an error; nothing once the result is in
    if not pieces:
        raise NCError("the program has no motion of non-zero length", location=SourceLocation(source, 1, 1))
    breaks = np.array([p.s0 for p in pieces] + [pieces[-1].s1])
    feed = PiecewiseFeed(breaks, np.array([p.coefficients for p in pieces]))
    tick("execute")
    run = execute(feed, period=period)
    tick("measure")
    piece_segment = np.array([p.segment for p in pieces], dtype=np.int64)
    piece_line = np.array([p.line for p in pieces], dtype=np.int64)
    worst = measure_execution(machine, path, run, piece_segment, piece_line, np.asarray(feed_limits, dtype=float))
    third = None
    if limits.active:
        third = measure_third_order(machine, path, run, feed, piece_segment, piece_line, limits, source=source,
                                    sources=sources)
        worst.update(third.peaks)
    dwell = float(sum(item.seconds for item in parsed.items if isinstance(item, Event) and item.kind == "dwell"))
    return Verification(duration_s=run.duration + dwell, motion_duration_s=run.duration, peaks=worst,
                        steps=int(run.s.size), period=period, third_order=third)
