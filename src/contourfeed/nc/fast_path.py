"""The interpreter's fast path: plain motion lines executed without the general block reader.

Most lines of CAM output are ``G1 X.. Y..`` or arcs with the words in the usual order. They
are executed here from one regular-expression match, with the same checks as the general
path; anything else (another word, a mode that needs more work, an error that must be
reported with its column) returns ``False`` with no state changed and the line goes through
:meth:`Interpreter._general`. Agreement with rs274 is tested on the same probes as the rest.
"""

from __future__ import annotations

import re

from contourfeed.nc.arcs import ArcError, center_from_offsets, center_from_radius
from contourfeed.nc.codes import AXIS_INDEX, NORMALS, PLANE_AXES, PLANE_LETTERS
from contourfeed.nc.program import Motion
from contourfeed.nc.records import MotionFields, new_event, new_motion
from contourfeed.nc.straight_runs import run_in_bulk

_FAST_LINE = re.compile(r"(?:[gxyzabcfijkr][-+]?(?:\d+\.?\d*|\.\d+))+")

_FAST_WORD = re.compile(r"([gxyzabcfijkr])([-+]?(?:\d+\.?\d*|\.\d+))")

_NUM = r"([-+]?[\d.]+)"  # loose on purpose: float() rejects "1.2.3", then the general path reports it

#: A line with its words in the usual CAM order: G0-G3, X Y Z A B C, I J K R, F (each optional).
_CANONICAL_LINE = re.compile(
    r"(?:g0?([0-3])(?:\.0)?)?" + "".join(f"(?:{letter}{_NUM})?" for letter in "xyzabcijkrf")
)

#: A straight move in canonical order: G0/G1 (optional), X Y Z A B C, F (each optional).
#: At least one axis word (the look-ahead: an axis letter after the G word).
_STRAIGHT_LINE = re.compile(r"(?=(?:g0?[01](?:\.0)?)?[xyzabc])(?:g0?([01])(?:\.0)?)?"
                            + "".join(f"(?:{letter}{_NUM})?" for letter in "xyzabcf"))

_FAST_LETTERS = frozenset("xyzabcijkrf")

#: G18, G19: the canonical-order groups of the centre offsets (first, second axis) and of the
#: offset the plane forbids (groups: G, X Y Z A B C, I J K, R, F).
_PLANE_GROUPS = {180: (9, 7, 8), 190: (8, 9, 7)}

_FAST_CODES = frozenset((0, 10, 20, 30))

_NO_ARC_WORDS = (None, None, None, None)

_NO_ARC_NO_FEED = (None, None, None, None, None)

_AXIS_LETTERS = frozenset("xyzabc")

_ARC_LETTERS = frozenset("ijkr")

_FAST_G = {"0": 0, "00": 0, "1": 10, "01": 10, "2": 20, "02": 20, "3": 30, "03": 30,
           "0.0": 0, "1.0": 10, "2.0": 20, "3.0": 30}

class _ZeroIndex(dict):  # type: ignore[type-arg]
    """Word positions of a fast-path block: unknown, reported as column of the line start."""

    def __missing__(self, key: object) -> int:
        return 0

_NO_POSITIONS = _ZeroIndex()



class FastPathMixin:
    """Fast-path methods of :class:`contourfeed.nc.interpreter.Interpreter`."""

    def _fast(self, text: str) -> bool:
        """Execute a plain line (G0-G3, axis, I J K R and F words, no expressions) directly.

        Returns False, with no state changed, when the line needs the general path (any other
        word, an expression, a rare mode, or an error to be reported with its column).
        """
        if self.diameter_mode or self.inverse_time or self.comp_side or self.arc_not_allowed:
            return False
        canonical = _CANONICAL_LINE.fullmatch(text)
        if canonical is not None:
            try:
                groups = canonical.groups()
                g = groups[0]
                if g is None:
                    if groups[7:12] == _NO_ARC_NO_FEED and (self.motion_mode == 10 or self.motion_mode == 0):
                        return self._fast_line(groups, self.motion_mode)  # type: ignore[arg-type]
                elif (g == "1" or g == "0") and groups[7:11] == _NO_ARC_WORDS:
                    return self._fast_line(groups, 0 if g == "0" else 10)
                elif g == "2" or g == "3":
                    plane = self.plane
                    if plane == 170:
                        if groups[9] is None:
                            return self._fast_arc(groups, g == "2")
                    elif self._fast_arc_plane(groups, g == "2", plane):
                        return True
            except ValueError:
                return False  # a malformed number: the general path reports it
        if _FAST_LINE.fullmatch(text) is None:
            return False
        pairs = _FAST_WORD.findall(text)
        words = dict(pairs)
        if len(words) != len(pairs):
            return False  # a repeated word: the general path reports it
        code = None
        if "g" in words:
            code = _FAST_G.get(words.pop("g"))
            if code is None:
                return False
        for letter in words:
            words[letter] = float(words[letter])  # type: ignore[assignment]
        return self._fast_words(words, code)  # type: ignore[arg-type]

    def _fast_run(self, entries: list[object], index: int) -> int:
        """Run the plain G0/G1 lines from ``entries[index]`` on; the index of the first line not run.

        In windows of lines read at once (:func:`~contourfeed.nc.straight_runs.run_in_bulk`);
        a line that does not take that way (an unusual G word, a feed to refuse), or a whole
        window (a malformed number), goes through :meth:`_straight_lines`.
        """
        if self.diameter_mode or self.inverse_time or self.comp_side or self.arc_not_allowed:
            return index
        shapes = self.source.shapes
        while True:
            done = run_in_bulk(self, entries, shapes, index)
            if done is None:
                return self._straight_lines(entries, index, len(entries))
            index = self._straight_lines(entries, done, done + 1)
            if index == done:
                return index

    def _straight_lines(self, entries: list[object], index: int, stop: int) -> int:
        """Run the plain G0/G1 lines from ``entries[index]`` on, one by one, up to ``stop`` at most.

        The same effect, line by line, as :meth:`_fast` on these lines (motions, feed events,
        modes; a line with a G word and the straight moves of canonical order share the start
        tuple with the previous end as :meth:`_fast_line` does, a line without G but with F
        makes its own as :meth:`_fast_words` does), with the state in local variables: a run
        of CAM lines costs half the per-line work. Any other line (an arc, another word, an
        error to report) ends the run with nothing of it done.
        """
        count = min(stop, len(entries))
        if index >= count:
            return index
        entry = entries[index]
        if entry.__class__ is not str:
            return index
        match = _STRAIGHT_LINE.fullmatch
        found = match(entry)  # type: ignore[arg-type]
        if found is None:  # before any set-up: after an arc, the next line is often one too
            return index
        if self.diameter_mode or self.inverse_time or self.comp_side or self.arc_not_allowed:
            return index
        append = self.items.append
        pos = self.pos
        shared = self._pos_tuple if self._pos_tuple_of is pos else None
        x, y, z, a, b, c = pos
        absolute = self.absolute
        mode = self.motion_mode
        previous = self.previous_motion
        feed = self.feed
        units = "inch" if self.inch else "mm"
        path_control = self.path_control
        tool_offset = self.tool_offset_tuple
        work_offset = self.work_offset_tuple
        call_line = None if self.source is self.main_source else self.call_line
        new_mode = False
        first = index
        fields = MotionFields
        motion_class = Motion
        while True:
            g, tx, ty, tz, ta, tb, tc, tf = found.groups()
            if g is None:
                if mode != 10 and mode != 0:
                    break
                motion = mode
            else:
                motion = 0 if g == "0" else 10
            try:
                if absolute:
                    nx = x if tx is None else float(tx)
                    ny = y if ty is None else float(ty)
                    nz = z if tz is None else float(tz)
                    na = a if ta is None else float(ta)
                    nb = b if tb is None else float(tb)
                    nc = c if tc is None else float(tc)
                else:
                    nx = x if tx is None else x + float(tx)
                    ny = y if ty is None else y + float(ty)
                    nz = z if tz is None else z + float(tz)
                    na = a if ta is None else a + float(ta)
                    nb = b if tb is None else b + float(tb)
                    nc = c if tc is None else c + float(tc)
                given = None if tf is None else float(tf)
            except ValueError:
                break  # a malformed number: the general path reports it
            if given is not None:
                if given < 0.0:
                    break
                if motion == 10 and given <= 0.0:
                    break
            elif motion == 10 and feed <= 0.0:
                break
            line = index + 1 if call_line is None else call_line
            if given is not None:
                feed = given
                append(new_event(line, "feed_change", 0.0, f"F{given:g}"))
            if g is not None:
                previous = mode
                if motion != mode:
                    new_mode = True
                mode = motion
            else:
                previous = motion
            end = (nx, ny, nz, na, nb, nc)
            if shared is None or (g is None and given is not None):
                start = (x, y, z, a, b, c)
            else:
                start = shared
            if motion == 0:
                record = fields(line, "rapid", start, end, None, units, None, None, 0, path_control, False,
                                tool_offset, work_offset)
            else:
                record = fields(line, "line", start, end, feed, units, None, None, 0, path_control, False,
                                tool_offset, work_offset)
            record.__class__ = motion_class
            append(record)
            shared = None if g is None and given is not None else end
            x, y, z, a, b, c = end
            index += 1
            if index >= count:
                break
            entry = entries[index]
            if entry.__class__ is not str:
                break
            found = match(entry)  # type: ignore[arg-type]
            if found is None:
                break  # also an empty line, an o-word, a line without axis words
        if index == first:
            return index
        self.line_index = index - 1
        self.feed = feed
        self.motion_mode = mode
        self.previous_motion = previous
        if new_mode:
            self.cycle_initial = None
        target = [x, y, z, a, b, c]
        self.pos = target
        if shared is not None:
            self._pos_tuple = shared
            self._pos_tuple_of = target
        return index

    def _fast_words(self, words: dict[str, float], code: int | None) -> bool:
        """The fast path for read words (letters among G X Y Z A B C I J K R F only)."""
        motion = self.motion_mode if code is None else code
        has_axis = not _AXIS_LETTERS.isdisjoint(words)
        feed = words.get("f")
        if feed is not None and feed < 0.0:  # type: ignore[operator]
            return False
        if motion == 10 or motion == 0:
            if not _ARC_LETTERS.isdisjoint(words):
                return False
            if not has_axis and code is None:
                if feed is None or len(words) > 1:
                    return False
            elif motion == 10 and (self.feed if feed is None else feed) <= 0.0:  # type: ignore[operator]
                return False
        elif motion == 20 or motion == 30:
            if not has_axis and code is None:
                return False
        else:
            return False
        line = self.line_index + 1 if self.source is self.main_source else self.call_line
        if feed is not None:
            self.feed = feed  # type: ignore[assignment]
            self.items.append(new_event(line, "feed_change", 0.0, f"F{feed:g}"))
        if code is not None:
            self.previous_motion = self.motion_mode
            if code != self.motion_mode:
                self.cycle_initial = None
            self.motion_mode = code
        else:
            self.previous_motion = motion
        if not has_axis and code is None:
            return True
        if motion >= 20:
            self._arc(motion == 20, words, _NO_POSITIONS)  # type: ignore[arg-type]
            return True
        pos = self.pos
        target = pos[:]
        if self.absolute:
            for letter, value in words.items():
                i = AXIS_INDEX.get(letter)
                if i is not None:
                    target[i] = value  # type: ignore[assignment]
        else:
            for letter, value in words.items():
                i = AXIS_INDEX.get(letter)
                if i is not None:
                    target[i] = pos[i] + value  # type: ignore[operator]
        rapid = motion == 0
        self.items.append(
            new_motion(line, "rapid" if rapid else "line", tuple(pos), tuple(target),
                       None if rapid else self.feed, "inch" if self.inch else "mm", None, None, 0,
                       self.path_control, False, self.tool_offset_tuple, self.work_offset_tuple)
        )
        self.pos = target
        return True

    def _fast_arc(self, groups: tuple[str | None, ...], clockwise: bool) -> bool:
        """G2/G3 in G17 from the words of a line in canonical order; False to use the general path."""
        x, y, i, j, r, f = groups[1], groups[2], groups[7], groups[8], groups[10], groups[11]
        if x is None and y is None:
            return False
        feed = self.feed if f is None else float(f)
        if feed <= 0.0:
            return False
        pos = self.pos
        target = pos[:]
        absolute = self.absolute
        for axis in range(6):
            value = groups[axis + 1]
            if value is not None:
                target[axis] = float(value) if absolute else pos[axis] + float(value)
        current = (pos[0], pos[1])
        end = (target[0], target[1])
        try:
            if r is not None:
                if i is not None or j is not None:
                    return False
                center = center_from_radius(clockwise, current, end, float(r), self.inch)
            elif i is None and j is None:
                return False
            else:
                c1 = 0.0 if i is None else float(i)
                c2 = 0.0 if j is None else float(j)
                center = (c1, c2) if self.arc_absolute else (current[0] + c1, current[1] + c2)
                center_from_offsets(clockwise, current, end, center, ("X", "Y"), self.inch)
        except ArcError:
            return False  # the general path reports it with LinuxCNC's message
        line = self.line_index + 1 if self.source is self.main_source else self.call_line
        if f is not None:
            self.feed = feed
            self.items.append(new_event(line, "feed_change", 0.0, f"F{feed:g}"))
        code = 20 if clockwise else 30
        self.previous_motion = self.motion_mode
        if code != self.motion_mode:
            self.cycle_initial = None
        self.motion_mode = code
        end = tuple(target)
        self.items.append(
            new_motion(line, "arc", self._pos_tuple if self._pos_tuple_of is pos else tuple(pos), end, feed,
                       "inch" if self.inch else "mm", (center[0], center[1], pos[2]), NORMALS[170, clockwise], 0,
                       self.path_control, False, self.tool_offset_tuple, self.work_offset_tuple)
        )
        self.pos = target
        self._pos_tuple = end
        self._pos_tuple_of = target
        return True

    def _fast_arc_plane(self, groups: tuple[str | None, ...], clockwise: bool, plane: int) -> bool:
        """G2/G3 in G18 or G19 from the words of a line in canonical order, as the word path
        (:meth:`_fast_words`, then :meth:`_arc`) runs it; False, with nothing changed, leaves the
        line to that path (which reports the errors)."""
        off1, off2, forbidden = _PLANE_GROUPS[plane]
        if groups[forbidden] is not None:
            return False
        first, second, axis = PLANE_AXES[plane]
        if groups[1 + first] is None and groups[1 + second] is None:
            return False
        r, f, i1, i2 = groups[10], groups[11], groups[off1], groups[off2]
        feed = self.feed if f is None else float(f)  # type: ignore[arg-type]
        if feed <= 0.0:
            return False
        pos = self.pos
        target = pos[:]
        absolute = self.absolute
        for k in range(6):
            value = groups[k + 1]
            if value is not None:
                target[k] = float(value) if absolute else pos[k] + float(value)
        current = (pos[first], pos[second])
        end = (target[first], target[second])
        try:
            if r is not None:
                if i1 is not None or i2 is not None:
                    return False
                center = center_from_radius(clockwise, current, end, float(r), self.inch)
            elif i1 is None and i2 is None:
                return False
            else:
                c1 = 0.0 if i1 is None else float(i1)
                c2 = 0.0 if i2 is None else float(i2)
                center = (c1, c2) if self.arc_absolute else (current[0] + c1, current[1] + c2)
                center_from_offsets(clockwise, current, end, center, PLANE_LETTERS[plane], self.inch)
        except ArcError:
            return False
        line = self.line_index + 1 if self.source is self.main_source else self.call_line
        if f is not None:
            self.feed = feed
            self.items.append(new_event(line, "feed_change", 0.0, f"F{feed:g}"))
        code = 20 if clockwise else 30
        self.previous_motion = self.motion_mode
        if code != self.motion_mode:
            self.cycle_initial = None
        self.motion_mode = code
        center3 = [0.0, 0.0, 0.0]
        center3[first] = center[0]
        center3[second] = center[1]
        center3[axis] = pos[axis]
        self.items.append(
            new_motion(line, "arc", tuple(pos), tuple(target), feed, "inch" if self.inch else "mm",
                       tuple(center3), NORMALS[plane, clockwise], 0, self.path_control, False,  # type: ignore[arg-type]
                       self.tool_offset_tuple, self.work_offset_tuple)
        )
        self.pos = target
        return True

    def _fast_line(self, groups: tuple[str | None, ...], motion: int) -> bool:
        """G0/G1 from the words of a line in canonical order (G X Y Z A B C ... F)."""
        feed_text = groups[11]
        pos = self.pos
        target = pos[:]
        _, x, y, z, a, b, c = groups[:7]
        has_axis = x is not None or y is not None or z is not None or a is not None or b is not None \
            or c is not None
        if has_axis:
            if self.absolute:
                if x is not None:
                    target[0] = float(x)
                if y is not None:
                    target[1] = float(y)
                if z is not None:
                    target[2] = float(z)
                if a is not None:
                    target[3] = float(a)
                if b is not None:
                    target[4] = float(b)
                if c is not None:
                    target[5] = float(c)
            else:
                for i, value in enumerate((x, y, z, a, b, c)):
                    if value is not None:
                        target[i] = pos[i] + float(value)
        if feed_text is not None:
            feed = float(feed_text)
            if feed < 0.0:
                return False
        else:
            feed = None
        if not has_axis and groups[0] is None:
            if feed is None:
                return False
        elif motion == 10 and (self.feed if feed is None else feed) <= 0.0:
            return False
        line = self.line_index + 1 if self.source is self.main_source else self.call_line
        if feed is not None:
            self.feed = feed
            self.items.append(new_event(line, "feed_change", 0.0, f"F{feed:g}"))
        if groups[0] is not None:
            self.previous_motion = self.motion_mode
            if motion != self.motion_mode:
                self.cycle_initial = None
            self.motion_mode = motion
        else:
            self.previous_motion = motion
        if not has_axis and groups[0] is None:
            return True
        rapid = motion == 0
        end = tuple(target)
        self.items.append(
            new_motion(line, "rapid" if rapid else "line",
                       self._pos_tuple if self._pos_tuple_of is pos else tuple(pos), end,
                       None if rapid else self.feed, "inch" if self.inch else "mm", None, None, 0,
                       self.path_control, False, self.tool_offset_tuple, self.work_offset_tuple)
        )
        self.pos = target
        self._pos_tuple = end
        self._pos_tuple_of = target
        return True
