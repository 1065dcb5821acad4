"""Motion of the interpreter: targets in program coordinates, straight moves and arcs."""

from __future__ import annotations

import math

from contourfeed.nc.arcs import ArcError, center_from_offsets, center_from_radius
from contourfeed.nc.blocks import Block
from contourfeed.nc.codes import AXES, AXIS_INDEX, CYCLES, NORMALS, PLANE_AXES, PLANE_LETTERS, PLANE_OFFSETS
from contourfeed.nc.program import Motion
from contourfeed.nc.records import new_motion


class MotionMixin:
    """Motion of the interpreter: targets in program coordinates, straight moves and arcs (mixed into :class:`~contourfeed.nc.interpreter.Interpreter`)."""

    # ---------------------------------------------------------------- motion
    def _target(self, words: dict[str, float]) -> list[float]:
        pos = self.comp_base()  # the programmed point while compensating
        target = pos[:]
        absolute = self.absolute
        for letter, value in words.items():
            i = AXIS_INDEX.get(letter)
            if i is None:
                continue
            if i == 0 and self.diameter_mode:
                value /= 2.0
            target[i] = value if absolute else pos[i] + value
        if "@" in words or "^" in words:
            # polar coordinates in the XY plane about the origin; G91 adds to the current ones
            if "x" in words or "y" in words:
                raise self.error("Cannot specify X or Y words with polar coordinates", 0)
            radius = math.hypot(pos[0], pos[1])
            theta = math.degrees(math.atan2(pos[1], pos[0]))
            if absolute:
                radius = words.get("@", radius)
                theta = words.get("^", theta)
            else:
                radius += words.get("@", 0.0)
                theta += words.get("^", 0.0)
            target[0] = radius * math.cos(math.radians(theta))
            target[1] = radius * math.sin(math.radians(theta))
        return target

    def _straight(self, block: Block, target: list[float], rapid: bool, feed: float | None = None) -> None:
        if self.comp_active:
            self.comp_straight(block, target, rapid, feed)
            return
        start = self.comp_motion_start()
        self.items.append(
            Motion(
                self._line(),
                "rapid" if rapid else "line",
                start,  # type: ignore[arg-type]
                tuple(target),  # type: ignore[arg-type]
                None if rapid else (self.feed if feed is None else feed),
                "inch" if self.inch else "mm",
                path_control=self.path_control,
                inverse_time=self.inverse_time and not rapid,
                tool_offset=self.tool_offset_tuple,
                work_offset=self.work_offset_tuple,
            )
        )
        self.pos = list(target)

    def _motion(self, motion: int, block: Block, g53: bool) -> None:
        words = block.words
        if motion in (0, 10):
            self.arc_not_allowed = False
            if g53:
                if not self.absolute:
                    raise self.error("Cannot use G53 incremental", block.g_where[0])
                offsets = self._g5x(self.coord_system)
                g92 = self._g92()
                target = list(self.pos)
                for i, letter in enumerate(AXES):
                    if letter in words:
                        target[i] = words[letter] - offsets[i] - g92[i] - self._tlo(i)
            else:
                target = self._target(words)
            if motion == 0:
                self._straight(block, target, rapid=True)
                return
            feed = self._line_feed(block, target)
            self._straight(block, target, rapid=False, feed=feed)
            return
        if g53:
            raise self.error("Must use G0 or G1 with G53", block.g_where[0])
        if motion in (20, 30):
            self._arc(motion == 20, block.words, block.where)
            return
        if motion in CYCLES:
            self._cycle(motion, block)
            return
        if motion in (50, 51):
            self._spline(motion, block)
            return
        if motion in (52, 53):
            self._nurbs(motion, block)
            return
        raise self.unsupported(f"G{motion / 10:g}", block.g_where.get(1))  # pragma: no cover

    def _line_feed(self, block: Block, target: list[float]) -> float:
        if self.inverse_time:
            if "f" not in block.words:
                raise self.error("F word missing with inverse time g1 move", 0)
            length = math.dist(self.pos[:3], target[:3])
            if length == 0.0:
                length = math.dist(self.pos[3:], target[3:])
            return block.words["f"] * length
        if self.feed <= 0.0:
            raise self.error("Cannot do g1 with zero feed rate", 0)
        return self.feed

    def _arc(self, clockwise: bool, words: dict[str, float], where: dict[str, int]) -> None:
        if self.arc_not_allowed:
            raise self.error("The move just after exiting cutter compensation mode must be straight, not an arc", 0)
        plane = self.plane
        first, second, axis = PLANE_AXES[plane]
        off1, off2, forbidden, plane_name = PLANE_OFFSETS[plane]
        if forbidden in words:
            raise self.error(f"{forbidden.upper()} word given for arc in {plane_name} plane", where[forbidden])
        has_r = "r" in words
        has_ij = off1 in words or off2 in words
        if not has_r and not has_ij:
            raise self.error("R i j k words all missing for arc", 0)
        if has_r and has_ij:
            raise self.error("Mixed radius-ijk format for arc", where["r"])
        letters = AXES[first], AXES[second]
        if not (letters[0] in words or letters[1] in words):
            if has_r:
                raise self.error(
                    f"{letters[0].upper()} and {letters[1].upper()} words missing for arc in {plane_name} plane", 0
                )
        turns = 1
        if "p" in words:
            p = words["p"]
            if p != int(p) or p < 1:
                raise self.error("P value not an integer with arc" if p != int(p) else "P value not a positive integer with arc", where["p"])
            turns = int(p)
        if self.inverse_time:
            if "f" not in words:
                raise self.error("F word missing with inverse time arc move", 0)
        elif self.feed <= 0.0:
            raise self.error("Cannot make arc with zero feed rate", 0)
        target = self._target(words)
        if self.comp_active:
            self.comp_arc(clockwise, words, target, turns)
            return
        pos = self.pos
        current = (pos[first], pos[second])
        end = (target[first], target[second])
        try:
            if has_r:
                center = center_from_radius(clockwise, current, end, words["r"], self.inch)
            else:
                c1 = words.get(off1, 0.0)
                c2 = words.get(off2, 0.0)
                if self.arc_absolute:
                    center = (c1, c2)
                else:
                    center = (current[0] + c1, current[1] + c2)
                center_from_offsets(clockwise, current, end, center, PLANE_LETTERS[plane], self.inch)
        except ArcError as error:
            raise self.error(str(error), 0) from None
        center3 = [0.0, 0.0, 0.0]
        center3[first] = center[0]
        center3[second] = center[1]
        center3[axis] = pos[axis]
        if self.inverse_time:
            feed = words["f"] * _arc_length(current, end, center, -turns if clockwise else turns, target[axis] - pos[axis])
        else:
            feed = self.feed
        self.items.append(
            new_motion(
                self._line(), "arc", tuple(pos), tuple(target), feed, "inch" if self.inch else "mm",
                tuple(center3), NORMALS[plane, clockwise], turns - 1,  # type: ignore[arg-type]
                self.path_control, self.inverse_time, self.tool_offset_tuple, self.work_offset_tuple,
            )
        )
        self.pos = target


    _cycle_q: float | None = None


def _arc_length(
    current: tuple[float, float], end: tuple[float, float], center: tuple[float, float], turn: int, dz: float
) -> float:
    """Helical arc length as LinuxCNC's ``find_arc_length`` (turn: signed rotation count)."""
    radius = math.hypot(current[0] - center[0], current[1] - center[1])
    alpha = math.atan2(current[1] - center[1], current[0] - center[0])
    beta = math.atan2(end[1] - center[1], end[0] - center[0])
    if turn > 0:
        if beta <= alpha:
            beta += 2.0 * math.pi
        theta = beta - alpha + (turn - 1) * 2.0 * math.pi
    else:
        if alpha <= beta:
            alpha += 2.0 * math.pi
        theta = beta - alpha + (turn + 1) * 2.0 * math.pi
    if dz == 0.0:
        return radius * abs(theta)
    return math.hypot(radius * theta, dz)

