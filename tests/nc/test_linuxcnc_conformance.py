"""Conformance with LinuxCNC: every example program under /usr/share/linuxcnc/ncfiles.

Both interpreters get one tool table (tools 1-20 with non-zero lengths and diameters: ``-t`` for
rs274, the same values in mm for us). For each program ``rs274 -g`` interprets without error, our motions must equal its
STRAIGHT_TRAVERSE / STRAIGHT_FEED / ARC_FEED sequence (count, order, end points, arc centres,
direction, turns, feed within 1e-4 program units). A program rs274 rejects must be rejected by
us too, on the line rs274 names (when it names one). The exceptions are listed with a reason;
the set of differing programs must equal that list exactly (a fixed exception fails the test
until it is removed from the list).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from contourfeed.errors import ContourfeedError
from contourfeed.nc import interpret_file
from contourfeed.nc.rs274_frontend import parse_canon, rs274_error, run_rs274

from .conformance import NC_SUFFIXES, first_difference, spline_lines
from .tool_tables import TOOLS_1_20_INCH, mm_table, write_tbl

TOOLS_MM = mm_table(TOOLS_1_20_INCH)

EXCEPTIONS: dict[str, str] = {
    "gridprobe.ngc": "G38.2 probing: the end point depends on the probe (rejected)",
    "smartprobe.ngc": "G38.x probing (rejected)",
    "x-trim.ngc": "calls touchoff.ngc, which probes with G38.2 (rejected)",
    "lathe_g7x_face_boring.ngc": "lathe roughing/finishing cycles G70/G72 (rejected)",
    "lathe_g7x_quadrants.ngc": "lathe roughing/finishing cycles G70/G71 (rejected)",
    "lathe_g70_71_demo.ngc": "lathe roughing cycle G71.1 (rejected)",
    "mmount.ngc": "G33.1 rigid tapping (rejected) after its cutter-compensated contours",
    "threading.ngc": "G33 spindle-synchronised motion (rejected)",
}


def _programs(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower() in NC_SUFFIXES)


def _compare(path: Path, tool_table: Path) -> str | None:
    """None when we agree with rs274 on ``path``, else the disagreement (one tool table for both)."""
    status, canon, messages = run_rs274(path, tool_table=tool_table)
    try:
        ours = interpret_file(path, tools=TOOLS_MM)
        our_error: ContourfeedError | None = None
    except ContourfeedError as error:
        ours = None
        our_error = error
    if status != 0:
        reference = rs274_error(messages, str(path))
        if our_error is None:
            return f"rs274 rejects ({reference.format()}), we accept"
        assert our_error.location is not None and our_error.location.line is not None
        if reference.location is not None and reference.location.line is not None:
            if reference.location.line != our_error.location.line:
                return f"both reject, rs274 on line {reference.location.line}, we on line {our_error.location.line}"
        return None
    if our_error is not None:
        return f"we reject: {our_error.format()}"
    try:
        reference_program = parse_canon(canon, str(path), skip_splines=True)
    except ContourfeedError as error:
        return f"rs274 output not importable: {error.message}"
    assert ours is not None
    return first_difference(ours, reference_program, splines=spline_lines(canon))


@pytest.mark.rs274
def test_linuxcnc_example_programs(
    linuxcnc_ncfiles: Path, rs274: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    tool_table = write_tbl(tmp_path / "tools.tbl", TOOLS_1_20_INCH)
    programs = _programs(linuxcnc_ncfiles)
    assert len(programs) > 100
    differing: dict[str, str] = {}
    for path in programs:
        problem = _compare(path, tool_table)
        if problem is not None:
            differing[str(path.relative_to(linuxcnc_ncfiles))] = problem
    identical = len(programs) - len(differing)
    with capsys.disabled():
        print(f"\n{identical} of {len(programs)} programs identical")
        for name, problem in sorted(differing.items()):
            print(f"  {name}: {problem}")
    unexpected = {name: problem for name, problem in differing.items() if name not in EXCEPTIONS}
    assert not unexpected, unexpected
    fixed = sorted(set(EXCEPTIONS) - set(differing))
    assert not fixed, f"now identical, remove from EXCEPTIONS: {fixed}"
