"""LinuxCNC tool tables (``.tbl``): reading, checking and writing a copy for ``rs274``.

One tool per line, words separated by blanks, anything after ``;`` a comment (LinuxCNC's
``tooldata_read_entry``)::

    T1 P1 Z0.511 D0.125 ;first tool

``T`` tool number, ``P`` pocket, ``X Y Z A B C U V W`` the tool offsets, ``D`` diameter,
``I``/``J`` front and back angle (lathe), ``Q`` orientation (lathe). A line starting with ``;``
and an empty line are skipped. LinuxCNC silently ignores a line it cannot read; here a
malformed line, an unknown letter or a tool listed twice is an error at ``file:line:col``.

Units: the table holds lengths in the machine's units. LinuxCNC 2.9's ``rs274`` reads the table
in inches whatever its ``-i`` INI file says (its length unit is fixed at 1/25.4 per mm); a
machine is what its INI ``[TRAJ]LINEAR_UNITS`` says. :class:`ToolTable` keeps lengths in mm
(``units`` records the file's units); :meth:`ToolTable.rs274_text` writes a copy in inches,
so that ``--frontend rs274`` reads the same values as the built-in interpreter.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from contourfeed.errors import NCError, SourceLocation
from contourfeed.nc.source import read_setup_text

MM_PER_INCH = 25.4
UNITS = ("inch", "mm")
#: The nine offset letters in LinuxCNC's order; X Y Z U V W are lengths, A B C angles.
OFFSET_LETTERS = "xyzabcuvw"
_LENGTH = (True, True, True, False, False, False, True, True, True)
_INTEGER = "tpq"
_REAL = frozenset("xyzabcuvwdij")


@dataclass(frozen=True, slots=True)
class ToolEntry:
    """One tool: offsets (9,) X Y Z A B C U V W (lengths in mm, angles in degrees), diameter
    in mm, lathe angles in degrees and orientation, pocket, the comment, its line."""

    number: int
    pocket: int | None = None
    offset: tuple[float, ...] = (0.0,) * 9
    diameter: float = 0.0
    front_angle: float = 0.0
    back_angle: float = 0.0
    orientation: int = 0
    comment: str = ""
    line: int | None = None

    @property
    def length(self) -> float:
        """Z length offset in mm (G43)."""
        return self.offset[2]


@dataclass(frozen=True)
class ToolTable:
    """Tools by number (lengths in mm), read from ``source`` in ``units``."""

    tools: Mapping[int, ToolEntry] = field(default_factory=dict)
    source: str | None = None
    units: str = "inch"

    def __contains__(self, number: object) -> bool:
        return number in self.tools

    def __len__(self) -> int:
        return len(self.tools)

    def get(self, number: int) -> ToolEntry | None:
        return self.tools.get(number)

    def offset_mm(self, number: int) -> tuple[float, ...]:
        """The nine offsets of a tool (mm, degrees); zeros for tool 0 or an unknown tool."""
        entry = self.tools.get(number)
        return entry.offset if entry is not None else (0.0,) * 9

    @classmethod
    def from_lengths(cls, lengths: Mapping[int, float | Sequence[float]], source: str | None = None) -> ToolTable:
        """A table from the short ``tools=`` forms: tool -> Z length in mm, or tool -> (Z length,
        diameter[, lathe orientation]) in mm."""
        tools = {}
        for n, value in lengths.items():
            values = [float(value)] if isinstance(value, (int, float)) else [float(v) for v in value]
            z, diameter = values[0], (values[1] if len(values) > 1 else 0.0)
            orientation = int(values[2]) if len(values) > 2 else 0
            tools[int(n)] = ToolEntry(int(n), int(n), (0.0, 0.0, z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
                                      diameter=diameter, orientation=orientation)
        return cls(tools, source, "mm")

    def rs274_text(self) -> str:
        """The table in inches, for ``rs274 -t`` (which reads its table in inches)."""
        lines = []
        for pocket, number in enumerate(self.tools, start=1):  # file order: rs274 numbers its slots so
            entry = self.tools[number]
            words = [f"T{number}", f"P{entry.pocket if entry.pocket is not None else pocket}"]
            for letter, value, length in zip(OFFSET_LETTERS, entry.offset, _LENGTH, strict=True):
                if value:
                    words.append(f"{letter.upper()}{value / MM_PER_INCH if length else value:.17g}")
            if entry.diameter:
                words.append(f"D{entry.diameter / MM_PER_INCH:.17g}")
            if entry.front_angle:
                words.append(f"I{entry.front_angle:.17g}")
            if entry.back_angle:
                words.append(f"J{entry.back_angle:.17g}")
            if entry.orientation:
                words.append(f"Q{entry.orientation}")
            lines.append(" ".join(words))
        return "\n".join(lines) + "\n"

    def with_entry(self, entry: ToolEntry) -> ToolTable:
        tools = dict(self.tools)
        tools[entry.number] = entry
        return ToolTable(tools, self.source, self.units)


def _error(message: str, source: str, line: int, col: int) -> NCError:
    return NCError(message, location=SourceLocation(source, line, col))


def parse_tool_table(text: str, source: str = "<tool table>", units: str = "inch") -> ToolTable:
    """Read the text of a ``.tbl`` file (see module docstring); lengths in ``units``."""
    if units not in UNITS:
        raise NCError(f"tool table units must be 'inch' or 'mm', not {units!r}", location=SourceLocation(source))
    scale = MM_PER_INCH if units == "inch" else 1.0
    tools: dict[int, ToolEntry] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        body, _, comment = raw.partition(";")
        if not body.strip():
            continue
        values: dict[str, float] = {}
        col = 0
        for token in body.split():
            col = raw.index(token, col) + 1
            letter = token[0].lower()
            if letter not in _REAL and letter not in _INTEGER:
                raise _error(f"unknown word {token!r} in the tool table (expected T P X Y Z A B C U V W D I J Q)",
                             source, number, col)
            if letter in values:
                raise _error(f"{letter.upper()} given twice on one tool line", source, number, col)
            try:
                value = float(token[1:])
            except ValueError:
                raise _error(f"bad number in {token!r}", source, number, col) from None
            if not math.isfinite(value):
                raise _error(f"value out of range in {token!r}", source, number, col)
            if letter in _INTEGER and value != int(value):
                raise _error(f"{letter.upper()} must be an integer, not {token[1:]}", source, number, col)
            values[letter] = value
            col += len(token) - 1
        if "t" not in values:
            raise _error("tool line without a T word (tool number)", source, number, 1)
        tool = int(values["t"])
        if tool < 0:
            raise _error(f"negative tool number T{tool}", source, number, raw.lower().index("t") + 1)
        if tool in tools:
            raise _error(f"tool T{tool} listed twice (first on line {tools[tool].line})", source, number, 1)
        if "d" in values and values["d"] < 0.0:
            raise _error("negative tool diameter", source, number, raw.lower().index("d") + 1)
        offset = tuple(values.get(letter, 0.0) * (scale if length else 1.0)
                       for letter, length in zip(OFFSET_LETTERS, _LENGTH, strict=True))
        tools[tool] = ToolEntry(
            tool, int(values["p"]) if "p" in values else None, offset, values.get("d", 0.0) * scale,
            values.get("i", 0.0), values.get("j", 0.0), int(values.get("q", 0.0)), comment.strip(), number,
        )
    return ToolTable(tools, source, units)


def read_tool_table(path: str | Path, units: str = "inch") -> ToolTable:
    """Read a LinuxCNC ``.tbl`` file (lengths in ``units``, default inch as ``rs274``)."""
    text = read_setup_text(path, "tool table")
    return parse_tool_table(text, str(path), units)


def as_tool_table(tools: ToolTable | Mapping[int, float | Sequence[float]] | None) -> ToolTable | None:
    """A :class:`ToolTable` from either form the interpreter accepts (None stays None)."""
    if tools is None or isinstance(tools, ToolTable):
        return tools
    return ToolTable.from_lengths(tools)


def rs274_default_table() -> ToolTable:
    """The table ``rs274`` uses without ``-t`` (tools 1-3, Z 0.511, 0.1, 1.273 inch)."""
    return parse_tool_table("T1 P1 Z0.511 D0.1\nT2 P2 Z0.1 D0.0\nT3 P3 Z1.273 D0.0\n", "<rs274 default>")
