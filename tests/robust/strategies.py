"""Hypothesis strategies for NC programs: token soup, plausible programs, mutated real programs.

Shared by the fuzz tests (CI-sized) and ``scripts/fuzz_long.py`` (the long run). Each strategy
yields program *text*; the checkers in :mod:`tests.robust.checks` decide what a correct outcome
is (an error of the hierarchy with a location, or a result with only finite numbers).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hypothesis import strategies as st

# ----------------------------------------------------------------------------- token soup
#: Pieces of RS274/NGC and things that are not: words, o-word syntax, expressions, comments,
#: parameters and characters a careless generator or a corrupted file might contain.
TOKENS: tuple[str, ...] = (
    "G0", "G1", "G2", "G3", "G4", "G17", "G18", "G19", "G20", "G21", "G28", "G30", "G33", "G38.2",
    "G40", "G41", "G43", "G43.1", "G49", "G53", "G54", "G59.3", "G61", "G61.1", "G64", "G73", "G80",
    "G81", "G82", "G83", "G90", "G91", "G90.1", "G91.1", "G92", "G92.1", "G93", "G94", "G95", "G98",
    "G99", "G5.1", "G10", "L2", "L20", "M0", "M2", "M3", "M5", "M6", "M30", "M62", "M99", "M100",
    "X", "Y", "Z", "A", "B", "C", "U", "I", "J", "K", "R", "P", "Q", "F", "S", "T", "H", "D", "L",
    "N10", "E", "@", "^", "X1", "Y-2.5", "Z.5", "F100", "F0", "R-1", "I1", "J-1", "P2", "Q0.01",
    "0", "1", "-1", "0.0001", "1.", ".", "-", "+", "1e3", "99999999999", "360", "-0",
    "[", "]", "[1+2]", "**", "*", "/", "+", "-", "MOD", "EQ", "NE", "GT", "LT", "AND", "OR", "XOR",
    "SIN[", "COS[", "TAN[", "ATAN[1]/[", "SQRT[", "EXP[", "LN[", "ABS[", "FIX[", "FUP[", "ROUND[",
    "ACOS[", "ASIN[", "EXISTS[#<a>]", "#", "#1", "#5220", "#5602", "#0", "#<a>", "#<_g>", "#<>",
    "=", "#1=", "#<a>=", "##1", "#[1+1]",
    "o100", "o<s>", "sub", "endsub", "call", "if", "elseif", "else", "endif", "while", "endwhile",
    "do", "repeat", "endrepeat", "break", "continue", "return", "o100 sub", "o100 endsub",
    "o100 call", "o101 while [#1 LT 3]", "o101 endwhile", "o102 repeat [2]", "o102 endrepeat",
    "o103 if [1]", "o103 endif", "#1=[#1+1]",
    "(", ")", "(comment)", "(print,x)", "(debug,#1)", "(msg,hi)", ";", "; tail", "/", "%",
    " ", "\t", "\r", "\x00", "\x7f", "é", "\u2028", "(((", "))",
)

numbers = st.one_of(
    st.integers(-10**6, 10**6).map(str),
    st.floats(-1e6, 1e6, allow_nan=False).map(lambda v: f"{v:.4f}"),
    st.sampled_from(["0", "-0", ".5", "5.", "1e5", "-.", "00001", "9" * 40, "1.2.3", "360.0001", "1e-300"]),
)

token = st.one_of(st.sampled_from(TOKENS), numbers)


@st.composite
def token_programs(draw: st.DrawFn) -> str:
    """A program of random token lines, usually (not always) with a program end."""
    lines = draw(st.lists(st.lists(token, max_size=10), max_size=14))
    separators = draw(st.sampled_from(["", " "]))
    text = "\n".join(separators.join(line) for line in lines)
    ending = draw(st.sampled_from(["\nM2\n", "\nM30", "\n%", "", "\n%\n"]))
    if ending.startswith("\n%"):
        text = "%\n" + text
    return text + ending


# ----------------------------------------------------------------------------- plausible programs
coordinate = st.one_of(
    st.floats(-500.0, 500.0, allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, 1e-9, -1e-9, 1e-4, 1000.0, 1e6]),
)


def _num(value: float) -> str:
    return f"{value:.6f}"


@st.composite
def motion_block(draw: st.DrawFn) -> str:
    """One motion or modal block with plausible words."""
    kind = draw(st.sampled_from(["G0", "G1", "G1", "G1", "G2", "G3", "modal"]))
    if kind == "modal":
        return draw(st.sampled_from([
            "G90", "G91", "G20", "G21", "G17", "G18", "G19", "G61", "G61.1", "G64", "G64 P0.01",
            "G64 P0.05 Q0.01", "G64 P1", "G93", "G94", "G90.1", "G91.1", "G92 X1 Y1", "G92.1",
            "G54", "G55", "G10 L2 P2 X10 Y-5", "G4 P0.1", "F50", "F3000", "M3 S1000", "M5",
            "G43.1 Z5", "G49",
        ]))
    axes = draw(st.lists(st.sampled_from("XYZABC"), min_size=0, max_size=4, unique=True))
    words = [f"{axis}{_num(draw(coordinate))}" for axis in axes]
    if kind in ("G2", "G3"):
        if draw(st.booleans()):
            words.append(f"R{_num(draw(coordinate))}")
        else:
            for offset in draw(st.lists(st.sampled_from("IJK"), min_size=1, max_size=2, unique=True)):
                words.append(f"{offset}{_num(draw(coordinate))}")
        if draw(st.integers(0, 5)) == 0:
            words.append(f"P{draw(st.integers(1, 3))}")
    if kind != "G0" and draw(st.booleans()):
        words.append(f"F{_num(draw(st.floats(0.0, 5000.0)))}")
    return " ".join([kind, *words])


@st.composite
def plausible_programs(draw: st.DrawFn) -> str:
    """A program LinuxCNC might well accept: motions, modal codes, sometimes a loop or a sub."""
    body = draw(st.lists(motion_block(), min_size=1, max_size=12))
    shape = draw(st.integers(0, 3))
    if shape == 1:
        count = draw(st.integers(0, 3))
        body = [f"o7 repeat [{count}]", *body, "o7 endrepeat"]
    elif shape == 2:
        body = ["o<part> sub", *body, "o<part> endsub", "G1 X0 Y0 F100", "o<part> call"]
    elif shape == 3:
        body = ["#1=0", "o8 while [#1 LT 2]", *body, "#1=[#1+1]", "o8 endwhile"]
    prefix = draw(st.sampled_from(["", "G21 G90 G17 F1000", "G20 F10", "G17 G64 P0.02 F600"]))
    return "\n".join([prefix, *body, "M2", ""])


# ----------------------------------------------------------------------------- mutated real programs
def example_programs(folder: Path, max_bytes: int = 20_000) -> list[tuple[str, str]]:
    """(name, text) of LinuxCNC's example programs that are small enough to fuzz quickly."""
    programs = []
    for path in sorted(folder.rglob("*.ngc")):
        if path.stat().st_size <= max_bytes and path.name != "flowsnake.ngc":  # deep recursion: slow
            programs.append((str(path.relative_to(folder)), path.read_text(encoding="utf-8", errors="replace")))
    return programs


_MUTATION_TEXT = st.one_of(token, st.sampled_from(["[", "]", "(", ")", "#", "o", "\n", "", "-", "9" * 20]))


@st.composite
def mutated(draw: st.DrawFn, programs: list[tuple[str, str]]) -> tuple[str, str]:
    """A real program with 1 to 4 random edits: lines dropped, repeated, swapped, characters
    replaced, tokens inserted, the text truncated."""
    name, text = draw(st.sampled_from(programs))
    lines = text.split("\n")
    for _ in range(draw(st.integers(1, 4))):
        if not lines:
            break
        op = draw(st.sampled_from(["drop", "repeat", "swap", "char", "insert", "truncate", "number"]))
        i = draw(st.integers(0, len(lines) - 1))
        if op == "drop":
            del lines[i]
        elif op == "repeat":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "truncate":
            lines = lines[: i + 1]
        else:
            line = lines[i]
            k = draw(st.integers(0, len(line)))
            if op == "char":
                lines[i] = line[:k] + draw(_MUTATION_TEXT) + line[k + 1 :]
            elif op == "insert":
                lines[i] = line[:k] + draw(_MUTATION_TEXT) + line[k:]
            else:  # replace the digits at k by another number
                digits = [p for p, ch in enumerate(line) if ch.isdigit()]
                if digits:
                    p = digits[draw(st.integers(0, len(digits) - 1))]
                    lines[i] = line[:p] + draw(numbers) + line[p + 1 :]
    return name, "\n".join(lines)


# ----------------------------------------------------------------------------- valid contours
@st.composite
def contour_programs(draw: st.DrawFn, max_blocks: int = 12, size_mm: float = 100.0) -> str:
    """A program LinuxCNC accepts: a contour of lines and exact XY arcs (end on the circle),
    helices, short and collinear moves, with random path control, units and feeds."""
    x = y = z = 0.0
    unit = draw(st.sampled_from(["G21", "G21", "G20"]))
    scale = 1.0 if unit == "G21" else 1.0 / 25.4
    control = draw(st.sampled_from(["G61", "G61.1", "G64", "G64 P0.01", "G64 P0.05 Q0.01", "G64 P0.5", "G64 P0"]))
    feed = draw(st.sampled_from([10.0, 300.0, 1000.0, 6000.0])) * scale
    lines = [f"{unit} G90 G17 {control} F{feed:.4f}"]
    length = st.floats(-size_mm, size_mm, allow_nan=False).map(lambda v: v * scale)
    for _ in range(draw(st.integers(1, max_blocks))):
        kind = draw(st.sampled_from(["G1", "G1", "G1", "G0", "G2", "G3", "tiny", "collinear"]))
        if kind in ("G1", "G0"):
            x, y = draw(length), draw(length)
            if draw(st.integers(0, 3)) == 0:
                z = draw(length) / 10.0
            lines.append(f"{kind} X{x:.6f} Y{y:.6f} Z{z:.6f}")
        elif kind == "tiny":
            x += draw(st.sampled_from([1e-6, 1e-4, 1e-3])) * scale
            lines.append(f"G1 X{x:.6f}")
        elif kind == "collinear":
            x, y = 1.5 * x + 0.1 * scale, 1.5 * y
            lines.append(f"G1 X{x:.6f} Y{y:.6f}")
        else:
            i, j = draw(length) / 4.0, draw(length) / 4.0
            radius = float(np.hypot(i, j))
            if radius < 1e-3 * scale:
                continue
            cx, cy = x + i, y + j
            angle = draw(st.floats(-np.pi, np.pi))
            x, y = cx + radius * np.cos(angle), cy + radius * np.sin(angle)
            words = f"{kind} X{x:.6f} Y{y:.6f} I{i:.6f} J{j:.6f}"
            if draw(st.integers(0, 3)) == 0:
                z += draw(length) / 20.0
                words += f" Z{z:.6f}"
            if draw(st.integers(0, 5)) == 0:
                words += f" P{draw(st.integers(2, 3))}"
            lines.append(words)
        if draw(st.integers(0, 6)) == 0:
            feed = draw(st.sampled_from([5.0, 500.0, 3000.0])) * scale
            lines.append(f"F{feed:.4f}")
    lines.append("M2")
    return "\n".join(lines) + "\n"
