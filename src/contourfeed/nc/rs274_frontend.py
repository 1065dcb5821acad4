"""LinuxCNC's own interpreter as a front end: run ``rs274 -g`` and import its canonical output.

``rs274 -g PROGRAM OUT`` prints one canonical command per line (``STRAIGHT_TRAVERSE(x, y, z,
a, b, c)``, ``STRAIGHT_FEED(...)``, ``ARC_FEED(first_end, second_end, first_axis, second_axis,
rotation, axis_end, a, b, c)``, ``SET_FEED_RATE(f)``, ``USE_LENGTH_UNITS(...)``,
``SELECT_PLANE(...)``, ``SET_G5X_OFFSET``, ``SET_G92_OFFSET``, ``DWELL(s)``,
``SET_MOTION_CONTROL_MODE(...)``, ...), with 4 decimals, in the program's units.

Source lines: rs274 prints no line numbers, only the block's N word (``N.....`` when there is
none). We therefore run it on a copy of the program in which every line of the main file
carries ``N<its line number>`` (an existing N word is replaced; N words have no meaning in
LinuxCNC). Lines beyond 99999 (LinuxCNC's largest N) keep no number: their motions get the
last known line. Motions from canned cycles carry the cycle block's line, motions of a
subroutine the line inside the subroutine (same file).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

from contourfeed.errors import ConfigurationError, NCError, SourceLocation
from contourfeed.nc.program import Event, Motion, PathControl, Program
from contourfeed.nc.rs274_nurbs import ControlPointSource, probe_copy, probe_points
from contourfeed.nc.splines import NURBS_PLANE_MESSAGE
from contourfeed.nc.tool_table import ToolTable, as_tool_table
from contourfeed.nc.var_file import ParameterFile

MAX_N = 99999
MAX_LINE_LENGTH = 252  # rs274 2.9: longer lines are "Command too long"
_CANON = re.compile(r"^\s*\d+\s+N(\S*)\s+([A-Z_0-9]+)\((.*)\)\s*$")
_LEADING_N = re.compile(r"^(\s*/?\s*)[nN]\s*\d+(?:\.\d*)?")
_MM_PER_INCH = 25.4


def find_rs274() -> str:
    """Path of ``rs274``; ConfigurationError when LinuxCNC is not installed."""
    path = shutil.which("rs274")
    if path is None:
        raise ConfigurationError(
            "--frontend rs274: LinuxCNC's rs274 was not found on PATH "
            "(install the Debian package linuxcnc-uspace, or use --frontend builtin)"
        )
    return path


def numbered_copy(text: str) -> str:
    """The program with ``N<line>`` at the start of every line (see module docstring)."""
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.lstrip()
        if number > MAX_N or not stripped or stripped.startswith("%"):
            out.append(line)
            continue
        match = _LEADING_N.match(line)
        if match:
            line = line[: match.start()] + match.group(1) + line[match.end() :]
        lead = re.match(r"^\s*/?", line).group()  # type: ignore[union-attr]
        numbered = f"{lead}N{number} {line[len(lead):]}"
        # never push a line over rs274's length limit
        out.append(numbered if len(numbered) <= MAX_LINE_LENGTH else line)
    return "\n".join(out) + "\n"


def run_rs274(
    path: str | Path, *, timeout: float = 120.0, tools: ToolTable | None = None,
    parameters: ParameterFile | None = None, tool_table: str | Path | None = None,
    transform: Callable[[str], str] | None = None,
) -> tuple[int, str, str]:
    """Run ``rs274 -g`` on a line-numbered copy of ``path``.

    rs274 runs in the program's directory, where it looks for subroutine files
    (``o<name> call`` of a subroutine not in the program opens ``name.ngc`` there). A tool
    table and a parameter file are passed as temporary copies in inches (``-t``, ``-v``):
    rs274 2.9 reads both in inches and writes the parameters back into its ``-v`` file. Without
    a tool table rs274 uses its built-in one (tools 1-3). ``tool_table``: a LinuxCNC ``.tbl``
    file passed to ``-t`` as it is (values in inch for rs274), instead of ``tools``.

    rs274 2.9 keeps its tool table in ``$HOME/.tool.mmap``, a file shared (``MAP_SHARED``) by
    every rs274 running as the same user: two concurrent runs would read each other's tools.
    Each run therefore gets its own ``HOME`` (the temporary directory). ``transform``: applied
    to the line-numbered copy before rs274 reads it (the G5.2 probe, :mod:`contourfeed.nc.rs274_nurbs`).

    Returns
    -------
    (int, str, str)
        Exit status, canonical output text, rs274's messages (stdout and stderr).
    """
    rs274 = find_rs274()
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    with tempfile.TemporaryDirectory(prefix="contourfeed-rs274-") as tmp:
        program = Path(tmp) / (Path(path).stem + ".ngc")
        output = Path(tmp) / "canon.txt"
        numbered = numbered_copy(text)
        program.write_text(transform(numbered) if transform else numbered, encoding="utf-8")
        command = [rs274]
        if tools is not None and tool_table is not None:
            raise ValueError("run_rs274: give either tools or tool_table")
        if tool_table is not None:
            command += ["-t", str(Path(tool_table).resolve())]
        if tools is not None:
            table = Path(tmp) / "tools.tbl"
            table.write_text(tools.rs274_text(), encoding="utf-8")
            command += ["-t", str(table)]
        if parameters is not None:
            var = Path(tmp) / "parameters.var"
            var.write_text(parameters.rs274_text(), encoding="utf-8")
            command += ["-v", str(var)]
        try:
            done = subprocess.run(
                [*command, "-g", str(program), str(output)],
                stdin=subprocess.DEVNULL, capture_output=True, text=True, errors="replace",
                timeout=timeout, check=False, cwd=Path(path).resolve().parent, env={**os.environ, "HOME": tmp},
            )
        except subprocess.TimeoutExpired:
            raise NCError(f"rs274 did not finish within {timeout:g} s", location=SourceLocation(str(path))) from None
        canon = output.read_text(errors="replace") if output.exists() else ""
    return done.returncode, canon, done.stdout + done.stderr


def _work_offset(g5x: list[float], g92: list[float], start: dict[str, list[float]],
                 unit: float) -> tuple[float, ...]:
    """The work offset in force less the one at the start (program units; see the interpreter's
    ``_update_work_offset``: exactly zero while unchanged)."""
    delta = []
    for i in range(6):
        now = (g5x[i] + g92[i]) * (unit if i < 3 else 1.0)
        was = start["SET_G5X_OFFSET"][i] + start["SET_G92_OFFSET"][i]
        delta.append(0.0 if abs(now - was) <= 1e-12 * (1.0 + abs(was)) else (now - was) / (unit if i < 3 else 1.0))
    return tuple(delta) if any(delta) else (0.0,) * 6


def _floats(args: str) -> list[float]:
    return [float(item) for item in args.replace(" ", "").split(",") if item]


def parse_canon(canon: str, filename: str, *, skip_splines: bool = False,
                nurbs: ControlPointSource | None = None) -> Program:
    """Turn rs274's canonical output into a :class:`Program`.

    Parameters
    ----------
    canon : str
        Text written by ``rs274 -g``.
    filename : str
        Program name for the result.
    skip_splines : bool
        rs274 prints a spline (G5, G5.1, G5.2/G5.3) as ``NURBS_FEED(n, ...)`` without its control
        points, so its motion cannot be imported: an NCError at that line unless this is True
        (then the spline is left out; the conformance tests compare the rest).
    nurbs : ControlPointSource, optional
        The control points of every ``NURBS_FEED`` (from the probe run): each becomes one
        exact motion of kind ``"nurbs"`` at the line of its G5.3 block.
    """
    items: list[Motion | Event] = []
    pos = [0.0] * 6  # program coordinates
    g5x = [0.0] * 6
    g92 = [0.0] * 6
    tool = [0.0] * 6  # tool length offset (x, y, z, a, b, c)
    tool_tuple = tuple(tool)
    last_tool = tool_tuple  # the offset of the last motion: the machine is at pos + last_tool
    # the work offset (G5x + G92) at the start, in mm (rs274 prints it at its initialisation),
    # and how far the one in force is from it (Motion.work_offset)
    start_offset: dict[str, list[float]] = {}
    work: tuple[float, ...] = (0.0,) * 6
    inch = False
    feed = 0.0
    plane = "XY"
    control = PathControl("G64", None, None)
    naive: float | None = None
    line = 0
    for text in canon.splitlines():
        match = _CANON.match(text)
        if match is None:
            continue
        number, name, args = match.groups()
        if number and number[0].isdigit():
            line = int(re.match(r"\d+", number).group())  # type: ignore[union-attr]
        if name in ("STRAIGHT_TRAVERSE", "STRAIGHT_FEED"):
            values = _floats(args)[:6]
            rapid = name == "STRAIGHT_TRAVERSE"
            start = tuple(p + a - b for p, a, b in zip(pos, last_tool, tool_tuple, strict=True))
            items.append(Motion(line, "rapid" if rapid else "line", start, tuple(values),  # type: ignore[arg-type]
                                None if rapid else feed, "inch" if inch else "mm", path_control=control,
                                tool_offset=tool_tuple, work_offset=work))  # type: ignore[arg-type]
            pos = values
            last_tool = tool_tuple
        elif name == "ARC_FEED":
            v = _floats(args)
            first_end, second_end, first_c, second_c, rotation, axis_end = v[:6]
            abc = v[6:9]
            first, second, axis = {"XY": (0, 1, 2), "XZ": (2, 0, 1), "YZ": (1, 2, 0)}[plane]
            end = list(pos)
            end[first], end[second], end[axis] = first_end, second_end, axis_end
            end[3:6] = abc
            center = [0.0, 0.0, 0.0]
            center[first], center[second], center[axis] = first_c, second_c, pos[axis]
            normal = [0.0, 0.0, 0.0]
            normal[axis] = 1.0 if rotation > 0 else -1.0
            turns = int(abs(round(rotation))) - 1
            start = tuple(p + a - b for p, a, b in zip(pos, last_tool, tool_tuple, strict=True))
            items.append(Motion(line, "arc", start, tuple(end), feed, "inch" if inch else "mm",  # type: ignore[arg-type]
                                center=tuple(center), normal=tuple(normal), turns=turns, path_control=control,  # type: ignore[arg-type]
                                tool_offset=tool_tuple, work_offset=work))  # type: ignore[arg-type]
            pos = end
            last_tool = tool_tuple
        elif name == "SET_FEED_RATE":
            feed = _floats(args)[0]
            items.append(Event(line, "feed_change", text=f"F{feed:g}"))
        elif name == "USE_LENGTH_UNITS":
            new_inch = "INCH" in args
            if new_inch != inch:
                factor = 1.0 / _MM_PER_INCH if new_inch else _MM_PER_INCH
                for vec in (pos, g5x, g92):
                    for i in range(3):
                        vec[i] *= factor
                # rs274's canonical interface keeps the offset as given (not converted)
                inch = new_inch
                if len(start_offset) == 2:
                    work = _work_offset(g5x, g92, start_offset, _MM_PER_INCH if inch else 1.0)
        elif name == "SELECT_PLANE":
            plane = args.replace("CANON_PLANE_", "").strip()
        elif name in ("SET_G5X_OFFSET", "SET_G92_OFFSET"):
            values = _floats(args)
            new = values[1:7] if name == "SET_G5X_OFFSET" else values[:6]
            old = g5x if name == "SET_G5X_OFFSET" else g92
            for i in range(6):
                pos[i] += old[i] - new[i]
                old[i] = new[i]
            unit = _MM_PER_INCH if inch else 1.0
            start_offset.setdefault(name, [v * (unit if i < 3 else 1.0) for i, v in enumerate(new)])
            if len(start_offset) == 2:
                work = _work_offset(g5x, g92, start_offset, unit)
        elif name == "SET_XY_ROTATION":
            if _floats(args)[0] != 0.0:
                raise NCError("an XY rotation of a coordinate system (G10 L2 R) is not supported",
                              location=SourceLocation(filename, line or None))
        elif name == "USE_TOOL_LENGTH_OFFSET":
            # canonical positions exclude the offset; rs274 prints the next end point as its
            # interpreter has it, the start is where the machine is (pos with the last offset)
            tool = [float(item) for item in args.replace(",", " ").split()][:6]
            tool_tuple = tuple(tool)
        elif name == "SET_MOTION_CONTROL_MODE":
            parts = [item.strip() for item in args.split(",")]
            if "EXACT_STOP" in parts[0]:
                control = PathControl("G61.1", None, None)
            elif "EXACT_PATH" in parts[0]:
                control = PathControl("G61", None, None)
            else:
                tolerance = float(parts[1]) if len(parts) > 1 else 0.0
                control = PathControl("G64", tolerance or None, naive)
        elif name == "SET_NAIVECAM_TOLERANCE":
            naive = _floats(args)[0] or None
            control = PathControl(control.mode, control.tolerance, naive)
        elif name == "DWELL":
            items.append(Event(line, "dwell", seconds=_floats(args)[0], text="G4"))
        elif name == "CHANGE_TOOL":
            items.append(Event(line, "tool_change", text=f"M6 T{args}"))
        elif name in ("PROGRAM_STOP", "OPTIONAL_PROGRAM_STOP"):
            items.append(Event(line, "stop", text=name))
        elif name == "PROGRAM_END":
            items.append(Event(line, "end", text="M2"))
        elif name.startswith(("START_SPINDLE", "STOP_SPINDLE", "SET_SPINDLE_SPEED")):
            items.append(Event(line, "spindle", text=name))
        elif name.startswith(("FLOOD", "MIST")):
            items.append(Event(line, "coolant", text=name))
        elif name == "COMMENT":
            items.append(Event(line, "comment", text=args.strip('"')))
        elif name == "NURBS_FEED" and nurbs is not None:
            if plane != "XY":
                raise NCError(NURBS_PLANE_MESSAGE, location=SourceLocation(filename, line or None, 1))
            count = int(args.split(",")[0])
            points, order = nurbs.take(line, count, (pos[0], pos[1]))
            start = tuple(p + a - b for p, a, b in zip(pos, last_tool, tool_tuple, strict=True))
            end = (points[-1][0], points[-1][1], *pos[2:])
            items.append(Motion(line, "nurbs", start, end, feed, "inch" if inch else "mm",  # type: ignore[arg-type]
                                normal=(0.0, 0.0, 1.0), path_control=control, tool_offset=tool_tuple,  # type: ignore[arg-type]
                                work_offset=work, control_points=points, order=order))
            pos = list(end)
            last_tool = tool_tuple
        elif name == "NURBS_FEED" and not skip_splines:
            raise NCError("rs274 prints a spline (G5, G5.1, G5.2) as NURBS_FEED without its control points; "
                          "use the built-in interpreter (--frontend builtin)",
                          location=SourceLocation(filename, line or None, 1))
        elif name == "STRAIGHT_PROBE":
            raise NCError("rs274 commanded a probing move (G38.x): its end point depends on the probe",
                          location=SourceLocation(filename, line or None, 1))
    return Program(filename, tuple(items))


def rs274_error(messages: str, filename: str) -> NCError:
    """The NCError for a program rs274 rejected: its message, located by our N numbers."""
    lines = [item for item in messages.splitlines() if item.strip() and item.strip() != "executing"]
    message = lines[0].strip() if lines else "rs274 rejected the program"
    line: int | None = None
    for item in reversed(lines[1:]):
        found = re.match(r"^\s*/?\s*[nN](\d+)", item)
        if found:
            line = int(found.group(1))
            break
    return NCError(f"rs274: {message}", location=SourceLocation(filename, line, 1 if line else None))


def interpret_rs274(
    path: str | Path, *, filename: str | None = None, tools: ToolTable | None = None,
    parameters: ParameterFile | None = None, nurbs: str = "exact",
) -> Program:
    """Interpret a program file with LinuxCNC's ``rs274`` (see module docstring), with a tool
    table and a parameter file when given (see :func:`run_rs274`). G5.2/G5.3: the control
    points of a probe run (:mod:`contourfeed.nc.rs274_nurbs`), as the exact curve or, with
    ``nurbs="biarcs"``, as the biarcs of LinuxCNC's task. G5 and G5.1 (also ``NURBS_FEED``)
    are rejected: their control points come from I J P Q, which the probe cannot print.

    Raises
    ------
    ConfigurationError
        rs274 is not installed.
    NCError
        rs274 rejected the program (its message, with the line).
    """
    name = filename or str(path)
    status, canon, messages = run_rs274(path, tools=as_tool_table(tools), parameters=parameters)
    if status != 0:
        raise rs274_error(messages, name)
    source = None
    if re.search(r"\sNURBS_FEED\(", canon):
        # rs274 prints no control points: a probe run prints them (contourfeed.nc.rs274_nurbs)
        runs: dict = {}

        def probe(numbered: str) -> str:
            text, found = probe_copy(numbered, name)
            runs.update(found)
            return text

        status, probe_canon, messages = run_rs274(path, tools=as_tool_table(tools), parameters=parameters,
                                                  transform=probe)
        if status != 0:
            raise rs274_error(messages, name)
        source = ControlPointSource(runs, probe_points(probe_canon), name)
    program = parse_canon(canon, name, nurbs=source)
    if nurbs == "biarcs":
        from contourfeed.nc.splines import as_biarcs

        program = as_biarcs(program)
    return program
