"""Tool tables for the rs274 comparisons: one LinuxCNC ``.tbl`` (inch, as rs274 reads it) and the
same table in mm for the built-in interpreter (``tools`` = tool -> (Z length, diameter[, orientation]))."""

from __future__ import annotations

from pathlib import Path

from contourfeed.nc.codes import RS274_INCH_PER_MM

#: tools 1-20: non-zero lengths and diameters (inch), orientation 0 (mill tools)
TOOLS_1_20_INCH: dict[int, tuple[float, float, int]] = {
    tool: (round(0.05 * tool, 4), round(0.02 * tool, 4), 0) for tool in range(1, 21)
}


def write_tbl(path: Path, table: dict[int, tuple[float, float, int]]) -> Path:
    """Write ``table`` (tool -> (z, diameter, orientation), inch) as a LinuxCNC tool table."""
    lines = [f"T{tool} P{tool} Z{z:+.6f} D{d:.6f}" + (f" Q{q}" if q else "") + f" ;tool {tool}"
             for tool, (z, d, q) in sorted(table.items())]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return path


def mm_table(table: dict[int, tuple[float, float, int]]) -> dict[int, tuple[float, float, int]]:
    """The built-in interpreter's table for ``table``, converted to mm as rs274 converts it."""
    return {tool: (z / RS274_INCH_PER_MM, d / RS274_INCH_PER_MM, q) for tool, (z, d, q) in table.items()}
