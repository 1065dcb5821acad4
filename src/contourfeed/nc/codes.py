"""Tables of LinuxCNC's codes and planes shared by the interpreter's modules."""

from __future__ import annotations

MM_PER_INCH = 25.4

AXES = "xyzabc"

AXES_AND_POLAR = "xyzabc@^"

#: The tool table rs274 uses without a ``-t`` file: tool -> Z length offset in mm (it holds
#: 0.511, 0.1 and 1.273 inch; any other tool is "not found in the tool table").
RS274_DEFAULT_TOOLS_MM: dict[int, float] = {1: 0.511 * 25.4, 2: 0.1 * 25.4, 3: 1.273 * 25.4}

#: rs274's external length unit: its tool table holds inches, read as value / this (mm).
RS274_INCH_PER_MM = 0.03937007874016

#: The same default table with the diameters (tool -> (Z length, diameter) in mm), converted as
#: rs274 converts its inch table (``/usr/share/doc/linuxcnc/examples/sample-configs/common/tool.tbl``).
RS274_DEFAULT_TOOL_TABLE_MM: dict[int, tuple[float, float]] = {
    tool: (z / RS274_INCH_PER_MM, d / RS274_INCH_PER_MM)
    for tool, (z, d) in {1: (0.511, 0.125), 2: (0.1, 0.0625), 3: (1.273, 0.201), 99999: (0.1, 0.0)}.items()
}

#: plane G code -> (first, second, helix axis) indices, LinuxCNC's order.
PLANE_AXES = {170: (0, 1, 2), 180: (2, 0, 1), 190: (1, 2, 0)}

#: plane -> centre-offset letters for (first, second) and the forbidden one.
PLANE_OFFSETS = {170: ("i", "j", "k", "xy"), 180: ("k", "i", "j", "xz"), 190: ("j", "k", "i", "yz")}

#: plane -> upper-case letters of its first and second axis (messages).
PLANE_LETTERS = {170: ("X", "Y"), 180: ("Z", "X"), 190: ("Y", "Z")}

#: (plane, clockwise) -> unit normal about which the arc turns counter-clockwise.
NORMALS = {
    (170, False): (0.0, 0.0, 1.0), (170, True): (0.0, 0.0, -1.0),
    (180, False): (0.0, 1.0, 0.0), (180, True): (0.0, -1.0, 0.0),
    (190, False): (1.0, 0.0, 0.0), (190, True): (-1.0, 0.0, 0.0),
}

COORD_SYSTEMS = {540: 1, 550: 2, 560: 3, 570: 4, 580: 5, 590: 6, 591: 7, 592: 8, 593: 9}

REJECTED_G = {
    330: "G33 spindle-synchronised motion (rs274 needs the spindle on, M3/M4)", 331: "G33.1 rigid tapping (rs274 needs the spindle on, M3/M4)",
    382: "G38.2 probing", 383: "G38.3 probing", 384: "G38.4 probing", 385: "G38.5 probing",
    760: "G76 threading cycle (rs274 needs the spindle on, M3/M4)", 700: "G70 lathe finishing cycle", 710: "G71 lathe roughing cycle",
    720: "G72 lathe roughing cycle", 711: "G71.1 lathe roughing cycle", 712: "G71.2 lathe roughing cycle",
    721: "G72.1 lathe roughing cycle", 722: "G72.2 lathe roughing cycle", 740: "G74 tapping cycle", 840: "G84 tapping cycle",
    860: "G86 boring cycle (spindle stop)", 870: "G87 back boring cycle", 880: "G88 boring cycle (manual)",
    950: "G95 feed per revolution", 520: "G52 local offset",
    171: "G17.1 plane", 181: "G18.1 plane", 191: "G19.1 plane",
}

#: G38.2-G38.5: the probing moves (no front end can plan them: they end where the probe trips).
PROBING = frozenset((382, 383, 384, 385))

CYCLES = (730, 810, 820, 830, 850, 890)

AXIS_INDEX = {letter: i for i, letter in enumerate("xyzabc")}

