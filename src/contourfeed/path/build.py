"""Program -> Path: SI units and placement, once, here.

Lengths are converted from each block's own program units (``mm``, or ``inch`` = 25.4 mm),
angles A/B/C from degrees to rad, feeds from units (or degrees, for rotary-only moves) per
minute to m/s (rad/s). Program zero is placed at ``origin`` (machine coordinates, m; the
caller passes e.g. the machine's working-volume centre -- this module knows no machines).
Zero-length blocks are skipped and recorded in ``Path.skipped``. A motion's tool length offset
(``Motion.tool_offset``) and the change of the work offset (``Motion.work_offset``) are added to
its coordinates: the path is the controlled point's, in the program's start system.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from contourfeed.errors import GeometryError, SourceLocation
from contourfeed.nc.program import Motion, PathControl, Program
from contourfeed.path.nurbs import Nurbs, linuxcnc_knots
from contourfeed.path.path import Path, SkippedBlock
from contourfeed.path.segments import ZERO_LENGTH, Control, FloatArray, HelicalArc, Line, Segment, SegmentInfo

METRES_PER_UNIT = {"mm": 1e-3, "inch": 25.4e-3}

#: Shortest run of plain lines that :func:`build_path` builds as one batch.
MIN_BATCH = 16


def unit_scale(units: str) -> float:
    """Metres per program length unit."""
    try:
        return METRES_PER_UNIT[units]
    except KeyError:
        raise GeometryError(f"unknown length units {units!r} (expected 'mm' or 'inch')") from None


def _pose(values: tuple[float, ...], scale: float, origin: FloatArray) -> FloatArray:
    pose = np.asarray(values, dtype=float)
    out = np.empty(6)
    out[:3] = pose[:3] * scale + origin
    out[3:] = np.radians(pose[3:])
    return out


def _control(control: PathControl, scale: float) -> Control:
    """Path control in m. G64 P without Q merges with Q = P, as LinuxCNC does (its ``rs274``
    prints ``SET_NAIVECAM_TOLERANCE(P)`` for ``G64 P``; for plain G64 it sets 0, no merging)."""
    naive = control.naive_cam_tolerance
    if naive is None and control.mode == "G64":
        naive = control.tolerance
    return Control(
        mode=control.mode,
        tolerance=None if control.tolerance is None else control.tolerance * scale,
        naive_cam_tolerance=None if naive is None or naive <= 0.0 else naive * scale,
    )


def _on_axis(pose: FloatArray, center: FloatArray, normal: FloatArray) -> bool:
    """Whether a pose lies on the arc axis (within ZERO_LENGTH)."""
    n = normal / max(float(np.linalg.norm(normal)), 1e-300)
    radial = pose[:3] - center
    return float(np.linalg.norm(radial - (radial @ n) * n)) <= ZERO_LENGTH


def segment_from_motion(motion: Motion, block: int, origin: FloatArray, source: str | None = None) -> Segment | None:
    """The segment of one motion block in SI machine coordinates, or ``None`` if of zero length.

    Parameters
    ----------
    motion : Motion
        The block (program units, degrees, units per minute).
    block : int
        Its index in ``Program.motions``.
    origin : ndarray (3,)
        Machine position of program zero (m).
    source : str, optional
        Program file name for messages.
    """
    scale = unit_scale(motion.units)
    offset = motion.path_offset
    if any(offset):
        # the controlled point's path in the program's start system: canonical coordinates
        # plus the tool length offset and the change of the work offset
        motion = replace(
            motion, start=tuple(a + b for a, b in zip(motion.start, offset, strict=True)),
            end=tuple(a + b for a, b in zip(motion.end, offset, strict=True)),
            center=None if motion.center is None else tuple(a + b for a, b in zip(motion.center, offset[:3], strict=True)),
        )
    start = _pose(motion.start, scale, origin)
    end = _pose(motion.end, scale, origin)
    if not (np.all(np.isfinite(start)) and np.all(np.isfinite(end))):
        raise GeometryError("non-finite coordinate", location=SourceLocation(source, motion.line))
    kind = "rapid" if motion.kind == "rapid" else motion.kind
    delta = end - start
    rotary_only = float(np.linalg.norm(delta[:3])) <= ZERO_LENGTH
    feed = None
    if motion.feed is not None and kind != "rapid":
        per_minute = math.radians(1.0) if rotary_only and kind == "line" else scale
        feed = motion.feed * per_minute / 60.0
        if not feed > 0.0:
            raise GeometryError(f"feed {motion.feed} is not positive", location=SourceLocation(source, motion.line))
    info = SegmentInfo(
        block=block, line=motion.line, kind=kind, feed=feed, control=_control(motion.path_control, scale), source=source
    )
    if motion.kind == "nurbs":
        return _nurbs(motion, start, scale, origin, info, source)
    if motion.kind == "arc":
        if motion.center is None or motion.normal is None:
            raise GeometryError("arc without centre or axis", location=SourceLocation(source, motion.line))
        center = np.asarray(motion.center, dtype=float) * scale + origin
        normal = np.asarray(motion.normal, dtype=float)
        if _on_axis(start, center, normal) and _on_axis(end, center, normal):
            # a "helix" of zero radius (e.g. rs274's rounded output of a plunge circle): a line
            # along the axis is the same motion
            if float(np.linalg.norm(delta)) <= ZERO_LENGTH:
                return None
            return Line(start, end, replace(info, kind="line"))
        return HelicalArc(start, end, center, normal, motion.turns, info)
    if float(np.linalg.norm(delta[:3])) <= ZERO_LENGTH and float(np.linalg.norm(delta[3:])) <= ZERO_LENGTH:
        return None
    return Line(start, end, info)


def _nurbs(motion: Motion, start: FloatArray, scale: float, origin: FloatArray, info: SegmentInfo,
           source: str | None) -> Segment | None:
    """The exact NURBS of a G5.2/G5.3 motion: control points in the XY plane at the start's
    Z, A, B, C (the tool offset of ``start`` included), LinuxCNC's knots, degree = order - 1."""
    points = np.asarray(motion.control_points or (), dtype=float).reshape(-1, 3)
    if motion.order < 2 or len(points) < motion.order:
        raise GeometryError(f"NURBS of order {motion.order} with {len(points)} control points",
                            location=SourceLocation(source, motion.line))
    control = np.repeat(start[None, :], len(points), axis=0)
    offset = np.asarray(motion.path_offset[:2], dtype=float)
    control[:, :2] = (points[:, :2] + offset) * scale + origin[:2]
    if float(np.max(np.linalg.norm(control[:, :2] - control[0, :2], axis=1))) <= ZERO_LENGTH:
        return None
    return Nurbs(control, points[:, 2], linuxcnc_knots(len(points), motion.order), motion.order - 1, info)


def build_path(program: Program, origin: FloatArray | tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Path:
    """The exact geometry of a program's motions.

    Parameters
    ----------
    program : Program
        Interpreted program.
    origin : array_like (3,)
        Machine coordinates in m of program zero (default: machine zero; callers pass the
        machine's working-volume centre).

    Returns
    -------
    Path
        One segment per motion block of non-zero length (rapids included, kind "rapid").
    """
    origin = np.asarray(origin, dtype=float).reshape(3)
    segments: list[Segment] = []
    skipped: list[SkippedBlock] = []
    motions = program.motions
    run: list[int] = []  # a run of plain lines, built together

    def flush() -> None:
        if len(run) < MIN_BATCH:  # a short run costs more in array set-up than it saves
            built = [segment_from_motion(motions[b], b, origin, program.source) for b in run]
        else:
            built = straight_segments([motions[b] for b in run], run, origin, program.source)
        for block, segment in zip(run, built):
            if segment is None:
                skipped.append(SkippedBlock(block, motions[block].line, "zero length"))
            else:
                segments.append(segment)
        run.clear()

    for block, motion in enumerate(motions):
        if motion.kind in ("line", "rapid") and not any(motion.path_offset):
            run.append(block)
            continue
        flush()
        segment = segment_from_motion(motion, block, origin, program.source)
        if segment is None:
            skipped.append(SkippedBlock(block, motion.line, "zero length"))
        else:
            segments.append(segment)
    flush()
    return Path(segments, origin, skipped, program.source)


def straight_segments(motions: list[Motion], blocks: list[int], origin: FloatArray,
                      source: str | None = None) -> list[Segment | None]:
    """:func:`segment_from_motion` of many line/rapid motions without a path offset at once:
    the same segments (the same floats: the poses, norms and rates are computed with the same
    operations, row by row), the same errors for the first bad motion.

    Parameters
    ----------
    motions : list of Motion
        Kind "line" or "rapid", ``path_offset`` zero.
    blocks : list of int
        Their indices in ``Program.motions``.
    origin : ndarray (3,)
        Machine position of program zero (m).
    """
    n = len(motions)
    if n == 0:
        return []
    scale = np.array([unit_scale(m.units) for m in motions])
    raw = np.array([m.start for m in motions] + [m.end for m in motions], dtype=float).reshape(2, n, 6)
    pose = np.empty((2, n, 6))
    with np.errstate(all="ignore"):  # a non-finite coordinate is an error below, in block order
        pose[:, :, :3] = raw[:, :, :3] * scale[None, :, None] + origin
        pose[:, :, 3:] = np.radians(raw[:, :, 3:])
        start, end = pose[0], pose[1]
        finite = np.all(np.isfinite(start), axis=1) & np.all(np.isfinite(end), axis=1)
        d = end - start
        # as np.linalg.norm of a 3-vector (sqrt of its dot product, summed in order)
        translation = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
        rotation = np.sqrt(d[:, 3] * d[:, 3] + d[:, 4] * d[:, 4] + d[:, 5] * d[:, 5])
        rotary_only = translation <= ZERO_LENGTH
        length = np.where(rotary_only, rotation, translation)
        rate = d / length[:, None]
    controls: dict[tuple[int, float], Control] = {}
    out: list[Segment | None] = []
    for i, motion in enumerate(motions):
        if not finite[i]:
            raise GeometryError("non-finite coordinate", location=SourceLocation(source, motion.line))
        kind = "rapid" if motion.kind == "rapid" else "line"
        only = bool(rotary_only[i])
        feed = None
        if motion.feed is not None and kind != "rapid":
            per_minute = math.radians(1.0) if only else float(scale[i])
            feed = motion.feed * per_minute / 60.0
            if not feed > 0.0:
                raise GeometryError(f"feed {motion.feed} is not positive", location=SourceLocation(source, motion.line))
        if only and rotation[i] <= ZERO_LENGTH:
            out.append(None)
            continue
        key = (id(motion.path_control), float(scale[i]))
        control = controls.get(key)
        if control is None:
            control = controls[key] = _control(motion.path_control, float(scale[i]))
        info = SegmentInfo(block=blocks[i], line=motion.line, kind=kind, feed=feed, rotary_only=only,
                           control=control, source=source)
        out.append(Line.trusted(start[i], end[i], float(length[i]), rate[i], info))
    return out
