"""The interpreted NC program: what the machine is asked to do, in the program's own units.

The interpreter (built-in or LinuxCNC's ``rs274`` front end) produces a :class:`Program`: an
ordered tuple of :class:`Motion` and :class:`Event` items. Coordinates are those of LinuxCNC's
canonical motion commands (after work offsets, G92, units), lengths in the program's units of
that block (``"mm"`` or ``"inch"``), angles A/B/C in degrees. Conversion to SI happens once,
in :mod:`contourfeed.path`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import compress, repeat
from typing import Literal, TypeAlias

Pose6: TypeAlias = tuple[float, float, float, float, float, float]
"""(x, y, z, a, b, c): lengths in program units, angles in degrees."""

MotionKind: TypeAlias = Literal["rapid", "line", "arc", "nurbs"]
Units: TypeAlias = Literal["mm", "inch"]


@dataclass(frozen=True, slots=True)
class PathControl:
    """The path-control mode in force for a block (G61, G61.1 or G64 P Q).

    Parameters
    ----------
    mode : {"G61", "G61.1", "G64"}
        Exact path, exact stop, or blending.
    tolerance : float or None
        G64 P: blend tolerance in program units; ``None`` when G64 has no P.
    naive_cam_tolerance : float or None
        G64 Q: collinear-merge tolerance in program units; ``None`` when absent.
    """

    mode: Literal["G61", "G61.1", "G64"] = "G64"
    tolerance: float | None = None
    naive_cam_tolerance: float | None = None


@dataclass(frozen=True, slots=True)
class Motion:
    """One motion block as LinuxCNC's canonical interface would command it.

    Parameters
    ----------
    line : int
        1-based source line of the block.
    kind : {"rapid", "line", "arc", "nurbs"}
        STRAIGHT_TRAVERSE, STRAIGHT_FEED, ARC_FEED or NURBS_FEED (G5.2 ... G5.3 as the exact
        curve, see ``control_points``).
    start, end : Pose6
        Start and end pose (x, y, z in program units, a, b, c in degrees).
    feed : float or None
        Programmed feed in program units per minute (G94); for G93 inverse-time blocks the
        equivalent units per minute; ``None`` for rapids.
    units : {"mm", "inch"}
        Length units in force for this block.
    center : tuple of 3 floats, optional
        Arc centre on the arc's plane through the start point (arcs only).
    normal : tuple of 3 floats, optional
        Unit axis about which the arc turns counter-clockwise (arcs only).
    turns : int
        Full extra turns of an arc (0 for a simple arc; arcs only).
    path_control : PathControl
        G61 / G61.1 / G64 P Q in force.
    inverse_time : bool
        True when the block was programmed in G93 (then ``feed`` is already converted).
    tool_offset : Pose6
        Tool length offset in force (G43/G43.1/G43.2; program units, degrees). The canonical
        coordinates exclude it, as LinuxCNC's; the controlled point's path adds it (so that a
        change of the offset, which does not move the machine, leaves the path continuous).
    control_points : tuple of (x, y, weight), optional
        NURBS only: LinuxCNC's control points in the XY plane (program units, as ``start`` and
        ``end``; the first is the start point, the last the end point) with their weights; the
        curve keeps Z, A, B, C of ``start`` (``normal`` is (0, 0, 1), the XY plane). The knot
        vector is LinuxCNC's clamped integer one (``nc.splines.knot_vector``).
    order : int
        NURBS only: LinuxCNC's order L (degree L - 1, at least 3); 0 for other kinds.
    work_offset : Pose6
        How far the work coordinate system in force (G54-G59.3 with its G10 L2/L20 offset, plus
        G92) is from the one the program started in (program units, degrees). The canonical
        coordinates are relative to the system in force, as LinuxCNC's; the path adds this (a
        change of system does not move the machine, so the path stays continuous, and it is
        the program's start system in which the output is written).
    """

    line: int
    kind: MotionKind
    start: Pose6
    end: Pose6
    feed: float | None
    units: Units
    center: tuple[float, float, float] | None = None
    normal: tuple[float, float, float] | None = None
    turns: int = 0
    path_control: PathControl = field(default_factory=PathControl)
    inverse_time: bool = False
    tool_offset: Pose6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    control_points: tuple[tuple[float, float, float], ...] | None = None
    order: int = 0
    work_offset: Pose6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def path_offset(self) -> Pose6:
        """``tool_offset + work_offset``: what the path adds to the canonical coordinates."""
        if not any(self.work_offset):
            return self.tool_offset
        return tuple(a + b for a, b in zip(self.tool_offset, self.work_offset, strict=True))  # type: ignore[return-value]

    def to_json_dict(self) -> dict[str, object]:
        """The stable ``contourfeed parse --json`` record of this motion."""
        record: dict[str, object] = {
            "line": self.line,
            "kind": self.kind,
            "start": list(self.start),
            "end": list(self.end),
            "feed": self.feed,
            "units": self.units,
        }
        if any(self.tool_offset):
            record["tool_offset"] = list(self.tool_offset)
        if any(self.work_offset):
            record["work_offset"] = list(self.work_offset)
        if self.kind == "arc":
            record["center"] = list(self.center) if self.center is not None else None
            record["normal"] = list(self.normal) if self.normal is not None else None
            record["turns"] = self.turns
        if self.kind == "nurbs":
            record["control_points"] = [list(p) for p in self.control_points or ()]
            record["order"] = self.order
        return record


EventKind: TypeAlias = Literal["dwell", "stop", "end", "tool_change", "spindle", "coolant", "feed_change", "comment"]


@dataclass(frozen=True, slots=True)
class Event:
    """A non-motion command that matters for timing: the motion stops at it (except comments).

    Parameters
    ----------
    line : int
        1-based source line.
    kind : str
        ``"dwell"`` (G4, ``seconds`` set), ``"stop"`` (M0/M1), ``"end"`` (M2/M30),
        ``"tool_change"`` (M6), ``"spindle"`` (M3/M4/M5/S change), ``"coolant"``, ``"comment"``.
    seconds : float
        Dwell time in s (0 for other kinds).
    text : str
        Free text (the comment, the M/T word) for reports.
    """

    line: int
    kind: EventKind
    seconds: float = 0.0
    text: str = ""

    @property
    def stops_motion(self) -> bool:
        """Whether the feed must be zero at this event."""
        return self.kind in ("dwell", "stop", "end", "tool_change", "spindle")


@dataclass(frozen=True, slots=True)
class Program:
    """An interpreted program.

    Parameters
    ----------
    source : str
        File name as given (used in error messages and reports).
    items : tuple of Motion and Event
        In execution order.
    """

    source: str
    items: tuple[Motion | Event, ...]

    @property
    def motions(self) -> tuple[Motion, ...]:
        """The motion blocks in order."""
        items = self.items
        return tuple(compress(items, map(isinstance, items, repeat(Motion))))
