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
    for block, motion in enumerate(program.motions):
        segment = segment_from_motion(motion, block, origin, program.source)
        if segment is None:
            skipped.append(SkippedBlock(block, motion.line, "zero length"))
        else:
            segments.append(segment)
    return Path(segments, origin, skipped, program.source)
