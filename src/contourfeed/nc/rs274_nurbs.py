"""G5.2/G5.3 control points under the rs274 front end.

rs274 2.9 prints a NURBS only as ``NURBS_FEED(n, ...)``: the number of control points, not the
points (saicanon.cc). LinuxCNC's interpreter takes every control point X Y through the same
``find_ends`` as a G1 end point (``convert_nurbs`` in interp_convert.cc), so a second run of
rs274 on a *probe copy* of the program, in which each control-point block is a G1 to the same
X Y (the P and L words taken out), prints the control points as ``STRAIGHT_FEED`` with all
offsets and units applied by rs274 itself. The weights P and the order L are read from the
program text (they must be numbers there); the first control point is the start of the NURBS
(with the weight of a first ``G5.2 P..`` block without X Y, else 1), as in LinuxCNC.

Limits (NCError, never a wrong curve): a G5.2 sequence is recognised in the text of the main
file, from a line with ``G5.2`` to the line with ``G5.3``; P and L must be plain numbers; a
program with G91 is rejected (LinuxCNC takes incremental control points from the start of the
NURBS, a chain of G1 from the previous point).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from contourfeed.errors import NCError, SourceLocation

_G52 = re.compile(r"[gG]\s*0*5\s*\.\s*2(?![\d.])")
_G53 = re.compile(r"[gG]\s*0*5\s*\.\s*3(?![\d.])")
_G91 = re.compile(r"[gG]\s*9\s*1(?![\d.])")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)"
_WORD = {letter: re.compile(rf"{letter}\s*({_NUMBER})?(?![\d.])", re.IGNORECASE) for letter in "PLXY"}
_COMMENT = re.compile(r"\([^)]*\)|;.*$")


@dataclass
class NurbsRun:
    """One G5.2 ... G5.3 sequence of the program text."""

    end_line: int
    first_weight: float = 1.0
    order: int = 3
    weights: dict[int, float] = field(default_factory=dict)  # control-point line -> P


def _sub_code(text: str, pattern: re.Pattern[str]) -> str:
    """``text`` with the first match of ``pattern`` outside comments removed."""
    pieces = re.split(r"(\([^)]*\)|;.*$)", text)
    for i in range(0, len(pieces), 2):
        new = pattern.sub("", pieces[i], count=1)
        if new != pieces[i]:
            pieces[i] = new
            break
    return "".join(pieces)


def _word(code: str, letter: str, line: int, filename: str) -> float | None:
    match = _WORD[letter].search(code)
    if match is None:
        return None
    if match.group(1) is None:
        raise NCError(f"the rs274 front end reads G5.2 {letter} words only as plain numbers",
                      location=SourceLocation(filename, line, match.start() + 1))
    return float(match.group(1))


def probe_copy(numbered: str, filename: str) -> tuple[str, dict[int, NurbsRun]]:
    """The probe copy of a line-numbered program (see the module notes) and its NURBS runs
    (by the line of their G5.3 block)."""
    lines = numbered.splitlines()
    runs: dict[int, NurbsRun] = {}
    current: NurbsRun | None = None
    out = []
    codes = [_COMMENT.sub("", text) for text in lines]
    has_nurbs = any(_G52.search(code) for code in codes)
    for number, text in enumerate(lines, start=1):
        code = codes[number - 1]
        if has_nurbs and _G91.search(code):
            raise NCError("the rs274 front end cannot read G5.2 control points in a program with G91 "
                          "(use --frontend builtin)", location=SourceLocation(filename, number, 1))
        if _G52.search(code):
            current = current or NurbsRun(end_line=0)
        if current is None:
            out.append(text)
            continue
        if _G53.search(code):
            current.end_line = number
            runs[number] = current
            current = None
            out.append(_sub_code(text, _G53))
            continue
        p = _word(code, "P", number, filename)
        order = _word(code, "L", number, filename)
        if order is not None and order > 3:
            current.order = int(order)
        has_xy = _WORD["X"].search(code) is not None or _WORD["Y"].search(code) is not None
        if not has_xy and p is not None and p > 0 and not current.weights:
            current.first_weight = p
        if has_xy:
            current.weights[number] = p if p is not None else -1.0
        stripped = _sub_code(_sub_code(_sub_code(text, _G52), _WORD["P"]), _WORD["L"])
        # every control point as a G1 (a line without X Y stays a G1 without motion)
        match = re.match(r"^(\s*/?\s*N\d+\s*)", stripped)
        head = match.group(1) if match else ""
        out.append(f"{head}G1 {stripped[len(head):]}" if code.strip() else text)
    return "\n".join(out) + "\n", runs


def probe_points(canon: str) -> list[tuple[int, float, float]]:
    """(line, x, y) of every STRAIGHT_FEED of the probe run, in order."""
    found = []
    for match in re.finditer(r"N(\d+)\S*\s+STRAIGHT_FEED\(([^)]*)\)", canon):
        values = [float(v) for v in match.group(2).split(",")]
        found.append((int(match.group(1)), values[0], values[1]))
    return found


class ControlPointSource:
    """Hands each ``NURBS_FEED(n, ...)`` of the main run its control points (in order)."""

    def __init__(self, runs: dict[int, NurbsRun], points: list[tuple[int, float, float]], filename: str) -> None:
        self.runs = runs
        self.filename = filename
        lines = {line for run in runs.values() for line in run.weights}
        self.points = [p for p in points if p[0] in lines]
        self.next = 0

    def take(self, line: int, count: int, start: tuple[float, float]) -> tuple[tuple[tuple[float, float, float], ...], int]:
        """The ``count`` control points (x, y, weight) and the order of the NURBS_FEED at ``line``."""
        run = self.runs.get(line)
        where = SourceLocation(self.filename, line or None, 1)
        if run is None:
            raise NCError("rs274 prints a spline (G5, G5.1) as NURBS_FEED without its control points; "
                          "use the built-in interpreter (--frontend builtin)", location=where)
        chosen = self.points[self.next:self.next + count - 1]
        if len(chosen) != count - 1 or any(p[0] not in run.weights for p in chosen):
            raise NCError("the rs274 front end could not match this NURBS_FEED to G5.2 control points "
                          "(G5.2 ... G5.3 must be in the main file; use --frontend builtin)", location=where)
        self.next += count - 1
        control = [(start[0], start[1], run.first_weight)]
        control += [(x, y, run.weights[number]) for number, x, y in chosen]
        return tuple(control), run.order
