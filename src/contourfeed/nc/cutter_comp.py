"""Cutter radius compensation G40, G41, G42, G41.1, G42.1 as LinuxCNC 2.9 computes it.

LinuxCNC compensates in the interpreter (``convert_straight_comp1/comp2``,
``convert_arc_comp1/comp2`` in interp_convert.cc) with a queue of canonical moves
(interp_queue.cc): the last compensated move stays in the queue until the next one decides
where it really ends (a concave corner pulls it back, a convex one adds an arc about the
programmed corner). This module follows that algorithm step for step, with LinuxCNC's
tolerances and messages:

- positions: ``self.pos`` is LinuxCNC's current (compensated) point, ``comp_prog`` its
  programmed point; both in program units; the compensation works in plane coordinates
  (G17: X Y Z, G18: Z X Y), as LinuxCNC's ``comp_get_current``;
- the queue holds the motions already appended to ``self.items`` whose end may still move
  (:class:`_Queued`); moving an end rebuilds those motions (and the start of the next one);
- events the program issues meanwhile (feed changes, comments) are appended after the queued
  motions, as LinuxCNC's ``enqueue_*`` keeps them behind the queued moves;
- lathe tools (orientation 1-8, G18) move the emitted point from the radius centre to the
  tool's origin (``latheorigin_x/z``).

The tool table gives the diameters: ``Interpreter(tools=...)`` maps a tool number to its Z
length (a number, mm) or to ``(z_length, diameter)`` or ``(z_length, diameter, orientation)``
(mm); :func:`tool_geometry` reads either form.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from contourfeed.nc.arcs import ArcError, center_from_offsets, center_from_radius
from contourfeed.nc.blocks import Block
from contourfeed.nc.codes import AXES_AND_POLAR, CYCLES, MM_PER_INCH, NORMALS, PLANE_AXES, PLANE_LETTERS
from contourfeed.nc.program import Motion
from contourfeed.nc.tool_table import ToolEntry

LEFT = 1
RIGHT = 2
#: LinuxCNC's TOLERANCE_CONCAVE_CORNER (rad) and TOLERANCE_EQUAL.
SMALL = 0.05
TOLERANCE_EQUAL = 0.0001
#: LinuxCNC's default centre-format tolerance (``center_arc_radius_tolerance``).
SPIRAL_MM = 2 * 0.01 * math.sqrt(2.0)
SPIRAL_INCH = 2 * 0.001 * math.sqrt(2.0)
HALF_PI = math.pi / 2.0
TWO_PI = 2.0 * math.pi

#: the codes that turn compensation on, with the side they ask for.
COMP_ON = {410: LEFT, 411: LEFT, 420: RIGHT, 421: RIGHT}

_GOUGE_ARC = "Arc move in concave corner cannot be reached by the tool without gouging"


def tool_geometry(entry: object) -> tuple[float, float, int]:
    """(Z length, diameter, orientation) of a tool-table entry (lengths in mm).

    ``entry`` is a number (the Z length; diameter 0), a sequence ``(z, diameter[, orientation])``
    or an object with ``z_offset``/``z`` and ``diameter`` (and optionally ``orientation``)
    attributes. ``None`` is a tool of zero length and diameter.
    """
    if entry is None:
        return 0.0, 0.0, 0
    if isinstance(entry, (int, float)):
        return float(entry), 0.0, 0
    if isinstance(entry, Sequence):
        values = list(entry)
        z = float(values[0]) if values else 0.0
        diameter = float(values[1]) if len(values) > 1 else 0.0
        orientation = int(values[2]) if len(values) > 2 else 0
        return z, diameter, orientation
    if isinstance(entry, ToolEntry):
        return entry.length, entry.diameter, entry.orientation
    z = getattr(entry, "z_offset", getattr(entry, "z", 0.0))
    return float(z or 0.0), float(getattr(entry, "diameter", 0.0) or 0.0), int(getattr(entry, "orientation", 0) or 0)


def inside_arc(side: int, turn: int) -> bool:
    """LinuxCNC's TOOL_INSIDE_ARC: the tool on the centre's side of the arc."""
    return (side == LEFT and turn > 0) or (side == RIGHT and turn < 0)


def find_turn(x1: float, y1: float, cx: float, cy: float, turn: int, x2: float, y2: float) -> float:
    """Signed swept angle of an arc (LinuxCNC's ``find_turn``; 0 when turn is 0)."""
    if turn == 0:
        return 0.0
    alpha = math.atan2(y1 - cy, x1 - cx)
    beta = math.atan2(y2 - cy, x2 - cx)
    if turn > 0:
        if beta <= alpha:
            beta += TWO_PI
        return beta - alpha + (turn - 1) * TWO_PI
    if alpha <= beta:
        alpha += TWO_PI
    return beta - alpha + (turn + 1) * TWO_PI


@dataclass(slots=True)
class _Queued:
    """A motion in ``items`` whose end may still move (plane coordinates, not shifted)."""

    index: int
    kind: str
    end: list[float]  # 6-D end pose, program coordinates (before the lathe-origin shift)
    dx: float = 0.0  # direction of the programmed move (lines), plane coordinates
    dy: float = 0.0
    center: tuple[float, float] = (0.0, 0.0)
    turn: int = 0
    sweep: float = 0.0  # LinuxCNC's original_turns: the arc's sweep when it was queued


class CompError(Exception):
    """A compensation step LinuxCNC rejects (its message)."""


class CutterCompMixin:
    """Cutter radius compensation of :class:`~contourfeed.nc.interpreter.Interpreter`."""

    comp_side = 0  # 0 off, LEFT, RIGHT
    comp_code = 400  # the G40/G41/G41.1/G42/G42.1 code in force (tenths)
    comp_radius = 0.0  # program units, >= 0
    comp_orientation = 0
    comp_first = True
    arc_not_allowed = False
    comp_prog: list[float] | None = None  # programmed point (x, y, z)
    _comp_resume = False  # the next motion starts where the tool is, not at self.pos
    _cq: list[_Queued] | None = None
    _cq_endpoint: tuple[float, float] | None = None  # LinuxCNC's set_endpoint (valid when set)

    # ---------------------------------------------------------------- plane helpers
    @property
    def comp_active(self) -> bool:
        """Compensation moves the path (side set and radius > 0)."""
        return bool(self.comp_side) and self.comp_radius > 0.0

    def _pl(self, pose: Sequence[float]) -> tuple[float, float, float]:
        i, j, k = PLANE_AXES[self.plane]
        return pose[i], pose[j], pose[k]

    def _pose_from(self, base: Sequence[float], a: float, b: float, c: float) -> list[float]:
        i, j, k = PLANE_AXES[self.plane]
        pose = list(base)
        pose[i], pose[j], pose[k] = a, b, c
        return pose

    def _shift(self, pose: list[float]) -> list[float]:
        """LinuxCNC's ``latheorigin_x/z``: the tool origin of a lathe tool in G18."""
        o = self.comp_orientation
        if self.plane != 180 or o in (0, 9):
            return pose
        r = self.comp_radius
        pose = list(pose)
        if o in (2, 6, 1):
            pose[0] -= r
        if o in (3, 8, 4):
            pose[0] += r
        if o in (2, 7, 3):
            pose[2] -= r
        if o in (1, 5, 4):
            pose[2] += r
        return pose

    def comp_base(self) -> list[float]:
        """Where unspecified and incremental axis words start from (LinuxCNC's ``find_ends``)."""
        if not self.comp_side or self.comp_first or self.comp_prog is None:
            return self.pos
        base = list(self.pos)
        base[0] = self.comp_prog[0]
        if self.plane == 170:
            base[1] = self.comp_prog[1]
        else:
            base[2] = self.comp_prog[2]
        return base

    def _tool_end(self) -> tuple[float, ...]:
        """Where the tool is: the end of the last motion appended (else the current point)."""
        for item in reversed(self.items):
            if item.__class__ is Motion:
                return item.end  # type: ignore[union-attr]
        return tuple(self.pos)

    def comp_motion_start(self) -> tuple[float, ...]:
        """Start of a plain motion: after G40 ends compensation, where the tool really is."""
        if self._comp_resume:
            self._comp_resume = False
            return self._tool_end()
        return tuple(self.pos)

    def comp_sync(self) -> None:
        """After a tool change LinuxCNC re-reads the position: where the tool is (after G40)."""
        if self._comp_resume:
            self._comp_resume = False
            self.pos = list(self._tool_end())

    # ---------------------------------------------------------------- the queue
    def _enqueue(self, record: _Queued, feed: float | None) -> None:
        """Append the motion of ``record`` (its index is set here) and queue it."""
        start = self._tool_end()
        end = self._shift(record.end)
        center = None
        normal = None
        turns = 0
        kind = record.kind
        if kind == "arc":
            center = self._center3(record.center, start)
            normal = NORMALS[self.plane, record.turn < 0]
            turns = abs(record.turn) - 1
        record.index = len(self.items)
        self.items.append(Motion(
            self._line(), kind, tuple(start), tuple(end), None if kind == "rapid" else feed,  # type: ignore[arg-type]
            "inch" if self.inch else "mm", center, normal, turns, self.path_control,  # type: ignore[arg-type]
            self.inverse_time and kind != "rapid", tool_offset=self.tool_offset_tuple,
            work_offset=self.work_offset_tuple,
        ))
        assert self._cq is not None
        self._cq.append(record)

    def _center3(self, center: tuple[float, float], start: Sequence[float]) -> tuple[float, float, float]:
        i, j, k = PLANE_AXES[self.plane]
        c = [0.0, 0.0, 0.0]
        c[i], c[j] = center
        c[k] = start[k]
        shifted = self._shift([c[0], c[1], c[2], 0.0, 0.0, 0.0])
        return shifted[0], shifted[1], shifted[2]

    def _rebuild(self) -> None:
        """Rewrite the queued motions after their ends moved (each starts where the last ended)."""
        start: tuple[float, ...] | None = None
        for record in self._cq or ():
            motion = self.items[record.index]
            if start is None:
                start = motion.start  # type: ignore[union-attr]
            end = tuple(self._shift(record.end))
            center = self._center3(record.center, start) if record.kind == "arc" else None
            self.items[record.index] = replace(motion, start=start, end=end, center=center)  # type: ignore[type-var]
            start = end

    def _dequeue(self) -> None:
        self._cq_endpoint = None
        if self._cq:
            self._cq.clear()

    def _move_endpoint_and_flush(self, x: float, y: float) -> None:
        """LinuxCNC's ``move_endpoint_and_flush``: every queued move now ends at (x, y)."""
        queue = self._cq
        if not queue:
            return
        endpoint = self._cq_endpoint
        i, j, _ = PLANE_AXES[self.plane]
        for record in queue:
            if record.kind == "arc":
                c1, c2 = record.center
                r1 = math.hypot(record.end[i] - c1, record.end[j] - c2)
                r2 = math.hypot(x - c1, y - c2)
                if abs(r1 - r2) > 0.01:
                    raise CompError(
                        f"BUG: cutter compensation has generated an invalid arc with mismatched radii r1 {r1:f} r2 {r2:f}")
                if record.sweep != 0.0 and endpoint is not None:
                    swept = find_turn(endpoint[0], endpoint[1], c1, c2, record.turn, x, y)
                    if abs(swept) > abs(record.sweep) + (0.001 if self.inch else 0.0254):
                        raise CompError(_GOUGE_ARC)
            elif endpoint is not None:
                dot = record.dx * (x - endpoint[0]) + record.dy * (y - endpoint[1])
                if dot < 0.0:
                    what = "Straight traverse" if record.kind == "rapid" else "Straight feed"
                    raise CompError(f"{what} in concave corner cannot be reached by the tool without gouging")
            record.end[i] = x
            record.end[j] = y
        self._rebuild()
        self._dequeue()
        self._cq_endpoint = (x, y)

    def comp_flush(self) -> None:
        """Emit the queue as it is (program stops: LinuxCNC's ``convert_stop``)."""
        if self.comp_active and self._cq:
            cx, cy, _ = self._pl(self.pos)
            self._move_endpoint_and_flush(cx, cy)
        self._dequeue()

    def comp_scale(self, factor: float) -> None:
        """A change of units with compensation on (LinuxCNC's ``qc_scale``)."""
        self.comp_radius *= factor
        if self.comp_prog is not None:
            self.comp_prog = [v * factor for v in self.comp_prog]
        if self._cq_endpoint is not None:
            self._cq_endpoint = (self._cq_endpoint[0] * factor, self._cq_endpoint[1] * factor)
        for record in self._cq or ():
            for k in range(3):
                record.end[k] *= factor
            record.center = (record.center[0] * factor, record.center[1] * factor)
            motion = self.items[record.index]
            self.items[record.index] = replace(motion, units="inch" if factor < 1.0 else "mm")  # type: ignore[type-var]
        if self._cq:
            first = self.items[self._cq[0].index]
            start = tuple(v * factor if k < 3 else v for k, v in enumerate(first.start))  # type: ignore[union-attr]
            self.items[self._cq[0].index] = replace(first, start=start)  # type: ignore[type-var]
            self._rebuild()

    # ---------------------------------------------------------------- G40, G41, G42
    def _cutter_comp(self, code: int, block: Block) -> None:
        try:
            if code == 400:
                self._comp_off()
            else:
                self._comp_on(code, block)
        except CompError as error:
            raise self.error(str(error), block.g_where.get(7)) from None

    def _comp_off(self) -> None:
        if self.comp_active and not self.comp_first:
            cx, cy, _ = self._pl(self.pos)
            self._move_endpoint_and_flush(cx, cy)
            self._dequeue()
            assert self.comp_prog is not None
            self.pos[0:3] = self.comp_prog
            self.arc_not_allowed = True
            self._comp_resume = True
        self.comp_side = 0
        self.comp_code = 400
        self.comp_first = True

    def _comp_on(self, code: int, block: Block) -> None:
        words = block.words
        side = COMP_ON[code]
        name = f"G{code // 10}"
        if self.plane not in (170, 180):
            raise CompError("Cutter radius compensation allowed only in XY, XZ planes")
        if self.comp_side:
            raise CompError("Cannot turn cutter radius comp on when on")
        if code in (411, 421):
            if "d" not in words:
                raise CompError(f"{name}.1 with no D word")
            radius = words["d"] / 2.0
            orientation = 0
            if "l" in words:
                if self.plane != 180:
                    raise CompError(f"{name}.1 with L word, but plane is not G18")
                orientation = int(words["l"])
        else:
            if "d" in words:
                d = words["d"]
                tool = int(d + 0.5)
                if abs(tool - d) >= 0.0001:
                    raise CompError(f"{name} requires D word to be a whole number")
                if tool < 0:
                    raise CompError("Negative d word tool radius index used")
                if tool == 0:
                    tool = self.tool
                elif self.tools is not None and tool not in self.tools:
                    raise CompError(f"Requested tool {tool} not found in the tool table")
            else:
                tool = self.tool
            if self.tools is None and tool != 0:
                # never compensate silently with a diameter of 0
                raise CompError(f"{name} needs the diameter of tool {tool}, and there is no tool table "
                                f"(give one, program {name}.1 D<diameter>, or use --frontend rs274)")
            _, diameter, orientation = tool_geometry((self.tools or {}).get(tool))
            radius = (diameter / MM_PER_INCH if self.inch else diameter) / 2.0
            if self.plane != 180 and orientation not in (0, 9):
                raise CompError(f"{name} with lathe tool, but plane is not G18")
        if radius < 0.0:
            radius = -radius
            side = LEFT if side == RIGHT else RIGHT
        self.comp_radius = radius
        self.comp_orientation = orientation
        self.comp_side = side
        self.comp_code = code
        if self._cq is None:
            self._cq = []

    # ---------------------------------------------------------------- checks of other codes
    def comp_check_early(self, block: Block) -> None:
        """Codes LinuxCNC refuses with compensation on, executed before G40 in a block."""
        if not self.comp_side:
            return
        g = block.g
        if 6 in block.m and block.m[6] == 6:
            raise self.error("Cannot change tools with cutter radius compensation on", block.m_where[6])
        if 2 in g:
            code = g[2]
            if code != self.plane or code not in (170, 180):
                message = ("Cutter radius compensation allowed only in XY, XZ planes" if code == 190 and self.plane == 190
                           else "Cannot change planes with cutter radius compensation on")
                raise self.error(message, block.g_where[2])

    def comp_check_late(self, block: Block) -> None:
        """Codes LinuxCNC refuses with compensation on, executed after G40 in a block."""
        if not self.comp_side:
            return
        g = block.g
        where = block.g_where
        if 8 in g:
            raise self.error("Cannot change tool offset with cutter radius compensation on", where[8])
        if 12 in g:
            raise self.error("Cannot change coordinate systems with cutter radius compensation on", where[12])
        if 13 in g:
            raise self.error("Cannot change control mode with cutter radius compensation on", where[13])
        if 10 in g:
            raise self.error("Cannot change retract mode with cutter radius compensation on", where[10])
        group0 = g.get(0)
        motion = g.get(1, self.motion_mode)
        if motion in CYCLES and (1 in g or any(letter in block.words for letter in AXES_AND_POLAR)):
            raise self.error("Cannot use canned cycles with cutter compensation on", where.get(1, 0))
        if group0 in (280, 300):
            raise self.error("Cannot use g28 or g30 with cutter radius comp", where[0])
        if group0 in (281, 301):
            raise self.error("Cannot set reference point with cutter compensation in effect", where[0])
        if group0 in (920, 921, 922, 923):
            raise self.error("Cannot change axis offsets with cutter radius comp", where[0])
        if group0 == 100 and round(block.words.get("l", 0)) in (2, 20):
            p = round(block.words.get("p", 0))
            if p == self.coord_system:
                raise self.error("Cannot change the active coordinate system with cutter radius compensation on",
                                 where[0])

    # ---------------------------------------------------------------- straight moves
    def comp_straight(self, block: Block, target: list[float], rapid: bool, feed: float | None) -> None:
        """A G0/G1 with compensation on (``convert_straight_comp1/2``)."""
        if block.g.get(0) == 530:
            raise self.error("Cannot use g53 with cutter radius comp", block.g_where[0])
        if self.inverse_time and not rapid:
            base = self.comp_base() if not self.comp_first else self.pos
            length = math.dist(base[:3], target[:3]) or math.dist(base[3:], target[3:])
            feed = max(0.1, block.words["f"] * length)
        try:
            if self.comp_first:
                self._straight_comp1(target, rapid, feed)
            else:
                self._straight_comp2(target, rapid, feed)
        except CompError as error:
            raise self.error(str(error), 0) from None

    def _straight_comp1(self, target: list[float], rapid: bool, feed: float | None) -> None:
        radius = self.comp_radius
        cx, cy, _ = self._pl(self.pos)
        px, py, pz = self._pl(target)
        if math.hypot(px - cx, py - cy) <= radius:
            raise CompError("Length of cutter compensation entry move is not greater than the tool radius")
        alpha = math.atan2(py - cy, px - cx) + (HALF_PI if self.comp_side == LEFT else -HALF_PI)
        end_x = px + radius * math.cos(alpha)
        end_y = py + radius * math.sin(alpha)
        self._cq_endpoint = (cx, cy)
        end = self._pose_from(target, end_x, end_y, pz)
        self._enqueue(_Queued(0, "rapid" if rapid else "line", end, math.cos(alpha), math.sin(alpha)), feed)
        self.comp_first = False
        self.pos = end
        self.comp_prog = self._pose_from(target, px, py, pz)[:3]

    def _straight_comp2(self, target: list[float], rapid: bool, feed: float | None) -> None:
        side = self.comp_side
        radius = self.comp_radius
        cx, cy, cz = self._pl(self.pos)
        assert self.comp_prog is not None
        opx, opy, _ = self._pl(self.comp_prog)
        px, py, pz = self._pl(target)
        kind = "rapid" if rapid else "line"
        queue = self._cq or []
        if px == opx and py == opy:
            end = self._pose_from(target, cx, cy, pz)
            self._enqueue(_Queued(0, kind, end, 0.0, 0.0), feed)
        else:
            theta = math.atan2(cy - opy, cx - opx)
            alpha = math.atan2(py - opy, px - opx)
            if side == LEFT:
                if theta < alpha:
                    theta += TWO_PI
                beta = theta - alpha - HALF_PI
                gamma = HALF_PI
            else:
                if alpha < theta:
                    alpha += TWO_PI
                beta = alpha - theta - HALF_PI
                gamma = -HALF_PI
            end_x = px + radius * math.cos(alpha + gamma)
            end_y = py + radius * math.sin(alpha + gamma)
            mid_x = opx + radius * math.cos(alpha + gamma)
            mid_y = opy + radius * math.sin(alpha + gamma)
            front = queue[0] if queue else None
            front_arc = front is not None and front.kind == "arc"
            if beta < -SMALL or beta > math.pi + SMALL:
                concave = True
            elif beta > math.pi - SMALL and front_arc and (
                    (side == RIGHT and front.turn > 0) or (side == LEFT and front.turn < 0)):  # type: ignore[union-attr]
                concave = True  # the "h" shape: stay above and right
            else:
                concave = False
            if not concave and beta > SMALL:
                # convex corner: an arc about the programmed corner (a rapid: a straight move)
                self._move_endpoint_and_flush(cx, cy)
                corner = self._pose_from(target, mid_x, mid_y, cz)
                if rapid:
                    self._enqueue(_Queued(0, "rapid", corner), None)
                else:
                    self._enqueue(_Queued(0, "arc", corner, center=(opx, opy),
                                          turn=-1 if side == LEFT else 1), feed)
                self._dequeue()
                self._cq_endpoint = (mid_x, mid_y)
            elif concave:
                if not front_arc:
                    halfcorner = (beta + math.pi) / 2.0
                    if halfcorner == 0.0:
                        raise CompError("Zero degree inside corner is invalid for cutter compensation")
                    retreat = radius / math.tan(halfcorner)
                    self._move_endpoint_and_flush(cx + retreat * math.cos(theta + gamma),
                                                  cy + retreat * math.sin(theta + gamma))
                else:
                    self._arc_to_line(front, px, py, opx, opy)  # type: ignore[arg-type]
            else:
                self._dequeue()
                self._cq_endpoint = (cx, cy)
            end = self._pose_from(target, end_x, end_y, pz)
            self._enqueue(_Queued(0, kind, end, px - opx, py - opy), feed)
        self.pos = self._pose_from(target, *self._pl(end))
        self.comp_prog = self._pose_from(target, px, py, pz)[:3]

    def _arc_to_line(self, prev: _Queued, px: float, py: float, opx: float, opy: float) -> None:
        """Concave corner from a (compensated, queued) arc into a line: pull the arc's end back."""
        side = self.comp_side
        radius = self.comp_radius
        i, j, _ = PLANE_AXES[self.plane]
        c1, c2 = prev.center
        oldrad = math.hypot(c2 - prev.end[j], c1 - prev.end[i])
        base_dir = math.atan2(py - opy, px - opx)
        theta = base_dir + HALF_PI if prev.turn > 0 else base_dir - HALF_PI
        phi = math.atan2(c2 - opy, c1 - opx)
        inside = inside_arc(side, prev.turn)
        oldrad_uncomp = oldrad + radius if inside else oldrad - radius
        d = oldrad_uncomp * math.cos(theta - phi)
        ratio = (d - radius if inside else d + radius) / oldrad
        if ratio > 1.0 or ratio < -1.0:
            raise CompError("Arc to straight motion makes a corner the compensated tool can't fit in without gouging")
        if inside == (prev.turn > 0):
            angle = -math.acos(ratio) + theta + math.pi
        else:
            angle = math.acos(ratio) + theta + math.pi
        self._move_endpoint_and_flush(c1 + oldrad * math.cos(angle), c2 + oldrad * math.sin(angle))

    # ---------------------------------------------------------------- arcs
    def comp_arc(self, clockwise: bool, words: dict[str, float], target: list[float], turns: int) -> None:
        """A G2/G3 with compensation on (``convert_arc_comp1/2``)."""
        try:
            if self.comp_first:
                self._arc_comp1(clockwise, words, target, turns)
            else:
                self._arc_comp2(clockwise, words, target, turns)
        except (CompError, ArcError) as error:
            raise self.error(str(error), 0) from None

    def _arc_center(self, clockwise: bool, words: dict[str, float], start: tuple[float, float],
                    end: tuple[float, float], check_tool: bool) -> tuple[float, float]:
        """Centre of the programmed arc from ``start`` (LinuxCNC's arc_data_[comp_]r / ijk)."""
        inside_code = (self.comp_side == LEFT and not clockwise) or (self.comp_side == RIGHT and clockwise)
        off1, off2 = {170: ("i", "j"), 180: ("k", "i")}[self.plane]
        if "r" in words:
            if check_tool and abs(words["r"]) <= self.comp_radius and inside_code:
                raise CompError("Tool radius not less than arc radius with comp")
            return center_from_radius(clockwise, start, end, words["r"], self.inch)
        c1 = words.get(off1, 0.0)
        c2 = words.get(off2, 0.0)
        center = (c1, c2) if self.arc_absolute else (start[0] + c1, start[1] + c2)
        center_from_offsets(clockwise, start, end, center, PLANE_LETTERS[self.plane], self.inch)
        if check_tool and math.hypot(center[0] - start[0], center[1] - start[1]) <= self.comp_radius and inside_code:
            raise CompError("Tool radius not less than arc radius with comp")
        return center

    def _arc_feed(self, words: dict[str, float], start: Sequence[float], center: tuple[float, float],
                  turn: int, end: Sequence[float]) -> float:
        if not self.inverse_time:
            return self.feed
        theta = find_turn(start[0], start[1], center[0], center[1], turn, end[0], end[1])
        radius = math.hypot(center[0] - start[0], center[1] - start[1])
        dz = end[2] - start[2]
        length = radius * abs(theta) if dz == 0.0 else math.hypot(radius * theta, dz)
        return max(0.1, words["f"] * length)

    def _arc_comp1(self, clockwise: bool, words: dict[str, float], target: list[float], turns: int) -> None:
        side = self.comp_side
        radius = self.comp_radius
        cx, cy, cz = self._pl(self.pos)
        ex, ey, ez = self._pl(target)
        if math.hypot(ex - cx, ey - cy) <= radius:
            raise CompError("Radius of cutter compensation entry arc is not greater than the tool radius")
        center = self._arc_center(clockwise, words, (cx, cy), (ex, ey), True)
        turn = -turns if clockwise else turns
        feed = self._arc_feed(words, (cx, cy, cz), center, turn, (ex, ey, ez))
        if inside_arc(side, turn):
            gamma = math.atan2(center[1] - ey, center[0] - ex)
        else:
            gamma = math.atan2(ey - center[1], ex - center[0])
        self.comp_first = False
        self.comp_prog = self._pose_from(target, ex, ey, ez)[:3]
        ex += radius * math.cos(gamma)
        ey += radius * math.sin(gamma)
        # the compensated arc: through the current point and the moved end, centre on the
        # line from the moved end towards the programmed centre
        b_len = math.hypot(cy - ey, cx - ex) / 2.0
        ab_ang = math.atan2(center[1] - ey, center[0] - ex)
        a_ang = math.atan2(cy - ey, cx - ex) - ab_ang
        if abs(math.cos(a_ang)) < TOLERANCE_EQUAL:
            raise CompError("Tool radius not less than arc radius with comp")
        c_len = b_len / math.cos(a_ang)
        center = (ex + c_len * math.cos(ab_ang), ey + c_len * math.sin(ab_ang))
        spiral = SPIRAL_INCH if self.inch else SPIRAL_MM
        if abs(math.hypot(center[0] - ex, center[1] - ey) - math.hypot(center[0] - cx, center[1] - cy)) > spiral:
            raise CompError("Bug in tool radius comp")
        if self.comp_orientation not in (0, 9):
            # a lathe tool first moves its origin (the emitted point shifts by the radius)
            self._enqueue(_Queued(0, "line", self._pose_from(target, cx, cy, cz)), feed)
            self._cq_endpoint = (cx, cy)
        end = self._pose_from(target, ex, ey, ez)
        self._enqueue(_Queued(0, "arc", end, center=center, turn=turn,
                              sweep=find_turn(cx, cy, center[0], center[1], turn, ex, ey)), feed)
        self.pos = end

    def _arc_comp2(self, clockwise: bool, words: dict[str, float], target: list[float], turns: int) -> None:
        side = self.comp_side
        radius = self.comp_radius
        assert self.comp_prog is not None
        opx, opy, opz = self._pl(self.comp_prog)
        cx, cy, cz = self._pl(self.pos)
        ex, ey, ez = self._pl(target)
        center = self._arc_center(clockwise, words, (opx, opy), (ex, ey), False)
        turn = -turns if clockwise else turns
        feed = self._arc_feed(words, (opx, opy, opz), center, turn, (ex, ey, ez))
        arc_radius = math.hypot(center[0] - ex, center[1] - ey)
        theta = math.atan2(cy - opy, cx - opx)
        theta = theta - HALF_PI if side == LEFT else theta + HALF_PI
        delta = math.atan2(center[1] - opy, center[0] - opx)
        alpha = delta + HALF_PI if clockwise else delta - HALF_PI
        beta = theta - alpha if side == LEFT else alpha - theta
        if beta > 1.5 * math.pi:
            beta -= TWO_PI
        elif beta < -HALF_PI:
            beta += TWO_PI
        if (side == LEFT and not clockwise) or (side == RIGHT and clockwise):
            gamma = math.atan2(center[1] - ey, center[0] - ex)
            if arc_radius <= radius:
                raise CompError("Tool radius not less than arc radius with comp")
        else:
            gamma = math.atan2(ey - center[1], ex - center[0])
            delta += math.pi
        new_x = ex + radius * math.cos(gamma)
        new_y = ey + radius * math.sin(gamma)
        inside = inside_arc(side, turn)
        queue = self._cq or []
        end = self._pose_from(target, new_x, new_y, ez)
        main = _Queued(0, "arc", end, center=center, turn=turn,
                       sweep=find_turn(opx, opy, center[0], center[1], turn, ex, ey))
        if beta < -SMALL or beta > math.pi + SMALL or (abs(beta - math.pi) < SMALL and not inside):
            front = queue[0] if queue else None
            if front is None or front.kind != "arc":
                # line -> arc, concave
                toward = arc_radius * math.sin(beta - HALF_PI)
                if inside:
                    dist = arc_radius - radius
                    ratio = (toward + radius) / dist
                    if ratio > 1.0 or ratio < -1.0:
                        raise CompError(_GOUGE_ARC)
                    angle = theta + math.asin(ratio) if turn > 0 else theta - math.asin(ratio)
                else:
                    dist = arc_radius + radius
                    ratio = (toward - radius) / dist
                    if ratio > 1.0 or ratio < -1.0:
                        raise CompError(_GOUGE_ARC)
                    angle = theta + math.pi - math.asin(ratio) if turn > 0 else theta + math.pi + math.asin(ratio)
                self._move_endpoint_and_flush(center[0] + dist * math.cos(angle), center[1] + dist * math.sin(angle))
            else:
                # arc -> arc, concave
                i, j, _ = PLANE_AXES[self.plane]
                p1, p2 = front.center
                oldrad = math.hypot(p2 - front.end[j], p1 - front.end[i])
                newrad = arc_radius - radius if inside else arc_radius + radius
                arc_cc = math.hypot(p2 - center[1], p1 - center[0])
                if oldrad == 0.0 or arc_cc == 0.0:
                    raise CompError("Arc to arc motion is invalid because the arcs have the same center")
                a = (oldrad ** 2 + arc_cc ** 2 - newrad ** 2) / (2.0 * oldrad * arc_cc)
                if a > 1.0 or a < -1.0:
                    raise CompError("Arc to arc motion makes a corner the compensated tool can't fit in without gouging")
                pullback = math.acos(a)
                cc_dir = math.atan2(center[1] - p2, center[0] - p1)
                if inside_arc(side, front.turn) == (turn > 0):
                    direction = cc_dir + pullback
                else:
                    direction = cc_dir - pullback
                self._move_endpoint_and_flush(p1 + oldrad * math.cos(direction), p2 + oldrad * math.sin(direction))
            self._enqueue(main, feed)
        elif beta > SMALL:
            # convex: an arc about the programmed corner first
            mid_x = opx + radius * math.cos(delta)
            mid_y = opy + radius * math.sin(delta)
            self._dequeue()
            self._enqueue(_Queued(0, "arc", self._pose_from(target, mid_x, mid_y, cz), center=(opx, opy),
                                  turn=-1 if side == LEFT else 1), feed)
            self._dequeue()
            self._cq_endpoint = (mid_x, mid_y)
            self._enqueue(main, feed)
        else:
            self._dequeue()
            self._cq_endpoint = (cx, cy)
            self._enqueue(main, feed)
        self.comp_prog = self._pose_from(target, ex, ey, ez)[:3]
        self.pos = end
