"""Work offsets (G10 L2/L20, G54-G59.3, G92 family): the canonical coordinates are relative to
the system in force, as LinuxCNC's; ``Motion.work_offset`` says how far that system is from the
program's start system, and the path adds it. The oracle for the offsets is rs274's own
canonical output (SET_G5X_OFFSET, SET_G92_OFFSET) read by the rs274 front end; the physics is
checked by programs that differ only in their coordinate system."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from contourfeed.nc import interpret
from contourfeed.nc.rs274_frontend import interpret_rs274
from contourfeed.output.emit import optimize_and_emit
from contourfeed.path import build_path
from contourfeed.planning.optimize import optimize_program
from tests.nc.conformance import first_difference

PROGRAMS = {
    "g55_inch": "G20\nG10 L2 P2 X0.5 Y0.25\nG55\nG0 X0 Y0\nG1 X1 Y0 F40\nG1 X1 Y1\nG1 X0 Y1\nM2\n",
    "g92_mid_program": "G21\nG0 X0 Y0\nG92 X10 Y10\nG1 X20 Y10 F1000\nG1 X20 Y20\nG92.1\nG1 X5 Y5\nM2\n",
    "systems_switch": ("G21\nG10 L2 P1 X1 Y2 Z-3\nG10 L2 P3 X40 Y-5 Z2\nG54\nG0 X0 Y0 Z5\nG1 Z0 F800\nG1 X10\n"
                       "G56\nG1 X0 Y0\nG1 X10 Y10\nG10 L20 P3 X0 Y0\nG1 X5\nG20\nG1 Y0.5\nG21\nG92 X1\nG92.2\nG1 X3\nM2\n"),
    "l20_active": "G21\nG0 X5 Y5\nG10 L20 P1 X0 Y0\nG1 X10 F500\nG1 Y10\nM2\n",
}


def _write(tmp_path: Path, name: str) -> Path:
    path = tmp_path / f"{name}.ngc"
    path.write_text(PROGRAMS[name])
    return path


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_work_offsets_equal_rs274s(name: str, tmp_path: Path, rs274: str) -> None:  # noqa: ARG001
    ours = interpret(PROGRAMS[name])
    theirs = interpret_rs274(_write(tmp_path, name))
    assert first_difference(ours, theirs) is None  # ends, feeds, arcs and work offsets
    assert any(any(m.work_offset) for m in ours.motions)


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_the_path_is_continuous(name: str) -> None:
    """A change of system does not move the machine: each motion starts where the last ended."""
    path = build_path(interpret(PROGRAMS[name]), np.zeros(3))
    np.testing.assert_allclose(path.start_pose[1:], path.end_pose[:-1], atol=1e-12)


def test_g55_program_equals_its_g54_twin(tmp_path: Path) -> None:
    """The same physical path written in G55 (offset 0.5, 0.25 in) and in G54: the same optimum,
    and the output of the G55 program is written in the start system (G54 coordinates)."""
    twin = "G20\nG0 X0.5 Y0.25\nG1 X1.5 Y0.25 F40\nG1 X1.5 Y1.25\nG1 X0.5 Y1.25\nM2\n"
    g55 = optimize_program(interpret(PROGRAMS["g55_inch"]), "hexaglide")
    g54 = optimize_program(interpret(twin), "hexaglide")
    assert g55.duration == pytest.approx(g54.duration, rel=1e-9)
    emitted = optimize_and_emit(interpret(PROGRAMS["g55_inch"]), tmp_path / "out.ngc", "hexaglide")
    assert emitted.verification.ok
    written = interpret((tmp_path / "out.ngc").read_text())
    feeds = [m for m in written.motions if m.kind == "line"]
    assert feeds[-1].end[:2] == pytest.approx((0.5, 1.25), abs=1e-9)
    assert not any(any(m.work_offset) for m in written.motions)


def test_rotated_system_is_a_clear_error(tmp_path: Path, rs274: str) -> None:  # noqa: ARG001
    """An XY rotation (G10 L2 R) would leave the path in the rotated frame: refused by both
    front ends, at its line."""
    from contourfeed.errors import NCError

    text = "G21\nG10 L2 P1 X0 Y0 R30\nG54\nG0 X10 Y0\nG1 X20 F500\nM2\n"
    with pytest.raises(NCError, match=r"XY rotation .*not supported") as built_in:
        interpret(text)
    assert built_in.value.location.line == 2
    path = tmp_path / "rotated.ngc"
    path.write_text(text)
    with pytest.raises(NCError, match=r"XY rotation .*not supported") as front_end:
        interpret_rs274(path)
    assert front_end.value.location.line == 2
    interpret(text.replace(" R30", " R0"))  # no rotation: fine


def test_rotation_from_the_parameter_file_is_a_clear_error(tmp_path: Path) -> None:
    from contourfeed.errors import NCError
    from contourfeed.nc.var_file import read_parameter_file

    var = tmp_path / "rotated.var"
    var.write_text("5220\t1\n5250\t15\n")  # G55 rotated by 15 degrees
    parameters = read_parameter_file(var)
    interpret("G21\nG0 X10 Y0\nM2\n", parameters=parameters)  # G54 is not rotated
    with pytest.raises(NCError, match=r"G55: #5250 = 15 degrees") as error:
        interpret("G21\nG0 X10 Y0\nG55\nG0 X1\nM2\n", parameters=parameters)
    assert error.value.location.line == 3
