"""Tools and tool length offsets: T, M6, M61, G43 [H], G43.1, G43.2, G49, G10 L1/L10/L11.

LinuxCNC 2.9 semantics (``convert_tool_length_offset``, ``convert_setup_tool``,
``convert_tool_change``, checked against ``rs274 -t``):

- the tool table is kept in memory and changed by G10 L1 (values), L10 (the current position
  becomes the given one in the active system), L11 (the same in G59.3);
- ``G43`` uses the tool in the spindle (the last M6; M61 changes the tool number, not the
  spindle's offsets, as in ``rs274``), ``G43 Hn`` tool n (``H0``: the spindle's tool);
- ``G43.1 X.. Z..`` sets the offset of the named axes, ``G43.2 Hn`` adds tool n's offsets
  (LinuxCNC 2.9 rejects ``G43.2`` without H: it looks up tool -1), ``G49`` cancels;
- a change of the offset does not move the machine: the program position moves by the old
  offset minus the new one (motions keep LinuxCNC's canonical coordinates, which exclude the
  offset; each :class:`~contourfeed.nc.program.Motion` carries the offset in force as
  ``tool_offset`` so that the path is the controlled point's);
- M6 re-reads the position from the canonical interface, which has not seen an offset change
  since the last motion: an offset change between the last motion and an M6 is undone in the
  program position (rs274 prints the same Z before and after ``G43 H2 / T2 M6``).

Offsets are in the program's units (X Y Z) and degrees (A B C); the table in mm.
"""

from __future__ import annotations

from dataclasses import replace

from contourfeed.nc.blocks import Block
from contourfeed.nc.codes import AXES, MM_PER_INCH
from contourfeed.nc.program import Motion
from contourfeed.nc.tool_table import ToolEntry, ToolTable

ZERO6 = (0.0,) * 6


class ToolLengthMixin:
    """Tool table in memory and tool length offsets (mixed into the interpreter)."""

    def _init_tools(self, table: ToolTable | None) -> None:
        self.tool_table = table
        # without a table every tool exists with zero offsets (G10 L1 gives it some)
        self._any_tool = table is None
        self.tool_entries: dict[int, list[float]] = (
            {} if table is None else {n: list(e.offset[:6]) for n, e in table.tools.items()})
        # the spindle's entry (index 0 of LinuxCNC's table: what G43 and H0 use, set by M6 and by
        # G10 L1/L10/L11 of the tool in the current pocket) and the current pocket's tool (rs274
        # starts with pocket 1, the table's first line; M6 and M61 set it)
        self.spindle_entry = [0.0] * 6
        self.pocket_tool = next(iter(table.tools)) if table is not None and table.tools else None
        self.tool_offset = [0.0] * 6  # in force, program units / degrees
        self.tool_offset_tuple = ZERO6
        self._unsynced = [0.0] * 6  # offset changes not yet seen by a motion
        self._unsynced_mark = 0
        # (item index, shift undone) where an M6 undid offset changes in the program position
        self._resync_marks: list[tuple[int, tuple[float, ...]]] = []

    # ---------------------------------------------------------------- table
    def _known_tool(self, tool: int) -> bool:
        return self._any_tool or tool == 0 or tool in self.tool_entries

    def _tool_values(self, tool: int, where: int | None) -> list[float]:
        """Offsets of a tool in program units (find_tool_index; tool 0: the spindle's entry)."""
        if tool == 0:
            entry = self.spindle_entry
        else:
            found = self.tool_entries.get(tool)
            if found is None:
                if not self._any_tool:
                    raise self.error(f"Requested tool {tool} not found in the tool table", where)
                found = [0.0] * 6
            entry = found
        scale = 1.0 / MM_PER_INCH if self.inch else 1.0
        return [v * scale if i < 3 else v for i, v in enumerate(entry)]

    def _h_number(self, block: Block) -> int | None:
        if "h" not in block.words:
            return None
        value = block.words["h"]
        if abs(value - round(value)) > 1e-4:
            raise self.error("Non-integer value for integer", block.where["h"])
        if value < -1:
            raise self.error("Negative H word used", block.where["h"])
        return round(value)

    # ---------------------------------------------------------------- G43 / G49
    def _tool_length(self, code: int, block: Block) -> None:
        words = block.words
        old = self.tool_offset
        if code == 490:
            new = [0.0] * 6
        elif code == 430:
            h = self._h_number(block)
            new = self._tool_values(0 if h is None else h, block.where.get("h"))
        elif code == 431:
            new = list(old)
            for i, letter in enumerate(AXES):
                if letter in words:
                    new[i] = words[letter]
        else:  # 432
            h = self._h_number(block)
            has_axes = any(letter in words for letter in AXES)
            if h is not None and has_axes:
                raise self.error("G43.2: Can not have both H and axis words", block.g_where[8])
            if h is None and not has_axes:
                raise self.error("G43.2: No axes specified and H word missing", block.g_where[8])
            if h is None:
                # LinuxCNC 2.9 looks up tool -1 before it reads the axis words
                raise self.error("Requested tool -1 not found in the tool table", block.g_where[8])
            add = self._tool_values(h, block.where.get("h"))
            new = [a + b for a, b in zip(old, add, strict=True)]
        self._set_tool_offset(new)

    def _set_tool_offset(self, new: list[float]) -> None:
        old = self.tool_offset
        if new == old:
            return
        items = self.items
        if any(item.__class__ is Motion for item in items[self._unsynced_mark:]):
            self._unsynced = [0.0] * 6
        self._unsynced_mark = len(items)
        for i in range(6):
            shift = old[i] - new[i]
            self.pos[i] += shift
            self._unsynced[i] += shift
        self.tool_offset = list(new)
        self.tool_offset_tuple = tuple(new) if any(new) else ZERO6
        self._pos_tuple_of = None

    def _change_tool(self, tool: int) -> None:
        """M6: the selected tool goes into the spindle."""
        if tool in self.tool_entries:
            self.spindle_entry = list(self.tool_entries[tool])
        else:
            self.spindle_entry = [0.0] * 6
        self.pocket_tool = tool

    def _resync_after_tool_change(self) -> None:
        """After an M6 block: the position as the canonical interface has it (LinuxCNC re-reads
        it at the next block; offset changes since the last motion are undone)."""
        if any(item.__class__ is Motion for item in self.items[self._unsynced_mark:]):
            self._unsynced = [0.0] * 6
        if any(self._unsynced):
            for i in range(6):
                self.pos[i] -= self._unsynced[i]
            self._resync_marks.append((len(self.items), tuple(self._unsynced)))
        self._unsynced = [0.0] * 6
        self._unsynced_mark = len(self.items)
        self._pos_tuple_of = None

    def _fix_resync_starts(self) -> None:
        """The first straight motion after an undone offset change starts where the machine is
        (the re-read position plus the shift undone), not where the re-read position says:
        canonical commands carry only end points."""
        items = self.items
        for mark, undone in self._resync_marks:
            after = next((k for k in range(mark, len(items)) if items[k].__class__ is Motion), None)
            if after is None or items[after].kind in ("arc", "nurbs"):
                continue
            motion = items[after]
            items[after] = replace(motion, start=tuple(a + b for a, b in zip(motion.start, undone, strict=True)))

    def _tlo(self, axis: int) -> float:
        """Tool length offset in force along one axis, program units."""
        return self.tool_offset[axis]

    # ---------------------------------------------------------------- G10 L1 / L10 / L11
    def _set_tool_entry(self, level: int, block: Block) -> None:
        words = block.words
        where = block.where
        if "p" not in words:
            raise self.error(f"P word missing with G10 L{level}", block.g_where[0])
        tool = round(words["p"])
        if not self._known_tool(tool):
            raise self.error(f"Requested tool {tool} not found in the tool table", where["p"])
        if not any(letter in words for letter in "xyzabcrqij"):
            raise self.error("G10 L1 without offsets has no effect", block.g_where[0])
        entry = self.spindle_entry if tool == 0 else self.tool_entries.setdefault(tool, [0.0] * 6)
        scale = MM_PER_INCH if self.inch else 1.0
        if level == 1:
            for i, letter in enumerate(AXES):
                if letter in words:
                    entry[i] = words[letter] * (scale if i < 3 else 1.0)
        else:
            system = 9 if level == 11 else self.coord_system
            active = self._g5x(self.coord_system)
            target = self._g5x(system)
            g92 = self._g92()
            for i, letter in enumerate(AXES):
                if letter not in words:
                    continue
                machine = self.pos[i] + active[i] + g92[i] + self.tool_offset[i]
                here = machine - target[i] - (0.0 if level == 11 else g92[i])
                entry[i] = (here - words[letter]) * (scale if i < 3 else 1.0)
        if "q" in words:
            q = words["q"]
            if abs(q - round(q)) > 1e-4:
                raise self.error("Q number in G10 is not an integer", where["q"])
            if q > 9:
                raise self.error("Invalid tool orientation", where["q"])
        if tool != 0 and tool == self.pocket_tool:
            self.spindle_entry = list(entry)  # the tool in the spindle: copied to index 0

    def tool_table_now(self) -> dict[int, ToolEntry]:
        """The tool table as it is now (after G10 L1/L10/L11), mm."""
        return {n: ToolEntry(n, None, tuple(v) + (0.0, 0.0, 0.0)) for n, v in self.tool_entries.items()}
