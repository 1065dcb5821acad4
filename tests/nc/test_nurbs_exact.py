"""G5.2/G5.3 as an exact NURBS motion: the curve against LinuxCNC's ``nurbs_point`` formula,
its analytic derivatives against finite differences, the control points of both front ends
against each other (rs274 is the oracle: it applies every offset itself in the probe run), and
LinuxCNC's messages for bad G5.2 input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from contourfeed.errors import NCError
from contourfeed.nc import interpret, interpret_file
from contourfeed.nc.rs274_frontend import interpret_rs274, run_rs274
from contourfeed.nc.splines import knot_vector, nurbs_point
from contourfeed.path import build_path
from tests.conftest import run_cli
from tests.path.test_nurbs import assert_finite_differences

PROGRAMS = {
    "order_4_weights": "G21 F600\nG0 X0 Y0\nG5.2 X0 Y10 P1 L4\nX10 Y10 P2\nX10 Y0 P1\nX20 Y0 P0.5\nG5.3\nG1 X30\nM2",
    "first_weight_order_5": "G21 F600\nG0 X1 Y2 Z3\nG5.2 P2 L5\nX5 Y10 P1\nX15 Y12 P0.25\nX20 Y0 P1\nX30 Y5 P3\n"
                            "X35 Y-5 P1\nG5.3\nG1 X40 Y0\nM2",
    "offsets_g54_g92": "G21 F600\nG10 L2 P1 X1 Y2 Z3\nG54\nG92 X5 Y-4\nG0 X0 Y0\nG5.2 X0 Y10 P1\nX10 Y10 P2\n"
                       "X20 Y0 P1\nG5.3\nG1 X30\nM2",
    "g55_inch_twice": "G20 F20\nG10 L2 P2 X0.5 Y0.25\nG55\nG0 X0 Y0\nG5.2 X0.5 Y1 P1\nX1 Y1 P1.5\nX1.5 Y0 P1\n"
                      "G5.3\nG5.2 X2 Y-1 P1 L4\nX2.5 Y-1 P1\nX3 Y0 P2\nG5.3\nG1 X4\nM2",
}


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.ngc"
    path.write_text(text + "\n", encoding="ascii")
    return path


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_exact_points_are_linuxcncs_nurbs_point(name: str) -> None:
    """The path's NURBS segment runs through LinuxCNC's nurbs_point(u) (mm -> m, origin, and the
    change of the work offset since the program's start, Motion.work_offset)."""
    program = interpret(PROGRAMS[name])
    origin = np.array([0.1, -0.2, 0.3])
    path = build_path(program, origin)
    nurbs = [(m, seg) for seg in path.segments for m in [program.motions[seg.block]] if m.kind == "nurbs"]
    assert nurbs
    for motion, seg in nurbs:
        points, order = motion.control_points, motion.order
        knots = knot_vector(len(points) - 1, order)
        umax = len(points) - order + 1
        # LinuxCNC's order-1 spans are closed at both ends, so its formula double counts at an
        # inner knot: compare away from them, and at both ends
        u = np.concatenate([[0.0, umax], np.linspace(0.013, umax - 0.013, 41)])
        u = u[(np.abs(u - np.round(u)) > 1e-6) | (u == 0.0) | (u == umax)]
        expected = np.array([nurbs_point(float(v), order, points, knots) for v in u])
        x, _, _ = seg.derivatives(u)
        scale = 25.4e-3 if motion.units == "inch" else 1e-3
        shift = np.asarray(motion.path_offset[:2])
        np.testing.assert_allclose((x[:, :2] - origin[:2]) / scale - shift, expected, atol=1e-9)
        assert np.allclose(x[:, 2], origin[2] + (motion.start[2] + motion.path_offset[2]) * scale)


def test_derivatives_match_finite_differences() -> None:
    """The interpreted G5.2 (order 5, a first weight) as build_path makes it: analytic x', x''."""
    path = build_path(interpret(PROGRAMS["first_weight_order_5"]))
    seg = next(s for s in path.segments if s.kind == "nurbs")
    assert_finite_differences(seg, np.linspace(0.05, 0.95, 19) * seg.length, 1e-6 * seg.length)


def test_join_tangents_and_curvature_are_the_curves() -> None:
    """classify_joins reads the segment's own end states: x' is the unit chord direction of
    the first control leg at the start, x'' the analytic value (finite differences)."""
    path = build_path(interpret(PROGRAMS["order_4_weights"]))
    j = next(i for i, s in enumerate(path.segments) if s.kind == "nurbs")
    seg = path.segments[j]
    np.testing.assert_allclose(path.start_tangent[j, :3], [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(path.end_tangent[j, :3], [1.0, 0.0, 0.0], atol=1e-12)
    h = 1e-7 * seg.length
    _, d0, _ = seg.evaluate(np.array([0.0, h]))
    # a one-sided difference: its error is of order h times the third derivative
    np.testing.assert_allclose(path.start_curvature[j], (d0[1] - d0[0]) / h,
                               atol=1e-4 * float(np.abs(path.start_curvature[j]).max()))


def test_biarcs_option_keeps_linuxcncs_task_motions() -> None:
    exact = interpret(PROGRAMS["order_4_weights"]).motions
    biarcs = interpret(PROGRAMS["order_4_weights"], nurbs="biarcs").motions
    assert [m.kind for m in exact] == ["rapid", "nurbs", "line"]
    assert sum(m.line == 7 for m in biarcs) == 2 * 4 * 5  # two arcs per step, four steps per point
    assert biarcs[-2].end == pytest.approx(exact[1].end)


@pytest.mark.rs274
@pytest.mark.parametrize("mode", ["exact", "biarcs"])
@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_control_points_identical_to_rs274(name: str, mode: str, tmp_path: Path, rs274: str) -> None:
    path = _write(tmp_path, name, PROGRAMS[name])
    ours = interpret_file(path, nurbs=mode).motions
    theirs = interpret_rs274(path, nurbs=mode).motions
    assert [m.kind for m in ours] == [m.kind for m in theirs]
    assert [m.line for m in ours] == [m.line for m in theirs]
    for a, b in zip(ours, theirs):
        assert a.order == b.order
        assert a.end == pytest.approx(b.end, abs=0.6e-4)  # rs274 prints 4 decimals
        if a.kind == "nurbs":
            assert len(a.control_points) == len(b.control_points)
            np.testing.assert_allclose(a.control_points, b.control_points, atol=0.6e-4)


BAD = {
    "missing_weight": ("G21 F100\nG5.2 X10 Y10 P1\nX20 Y0\nG5.3\nM2", 3,
                       "Must specify positive weight P for every Control Point"),
    "x_without_y": ("G21 F100\nG5.2 X10 P1\nM2", 2, "You must specify both X and Y coordinates for Control Points"),
    "too_few_points": ("G21 F100\nG5.2 X10 Y10 P1 L4\nX20 Y0 P1\nG5.3\nM2", 4,
                       "You must specify a number of control points at least equal to the order L = 4"),
    "g5_3_alone": ("G21 F100\nG5.3\nM2", 2, "Cannot use G5.3 without G5.2 first"),
    "late_first_weight": ("G21 F100\nG5.2 X10 Y10 P1\nG5.2 P2\nG5.3\nM2", 3,
                          "Can specify P without X and Y only for the first control point"),
    "zero_feed": ("G21\nG5.2 X10 Y10 P1\nM2", 2, "Cannot make a NURBS with 0 feedrate"),
}


@pytest.mark.rs274
@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_g5_2_is_linuxcncs_error(name: str, tmp_path: Path, rs274: str) -> None:
    text, line, message = BAD[name]
    path = _write(tmp_path, name, text)
    status, _, messages = run_rs274(path)
    assert status != 0 and message in messages  # the message is LinuxCNC's
    with pytest.raises(NCError, match=message.replace("(", r"\(")) as error:
        interpret_file(path)
    assert error.value.location.line == line
    for args in (("parse", str(path)), ("optimize", str(path), "-o", str(tmp_path / "out.ngc"))):
        done = run_cli(*args, timeout=120)
        assert done.returncode == 2
        assert done.stderr.startswith(f"{path}:{line}:") and f"error: {message}" in done.stderr
        assert "Traceback" not in done.stderr
    assert not (tmp_path / "out.ngc").exists()  # no partial output


def test_stationary_nurbs_is_a_located_error(tmp_path: Path) -> None:
    """Repeated control points stop the curve (dx/dt = 0): no arc-length parameterisation."""
    path = _write(tmp_path, "stationary", "G21 F100\nG0 X0 Y0\nG5.2 X0 Y0 P1 L4\nX0 Y0 P1\nX10 Y5 P1\n"
                                          "X20 Y0 P1\nG5.3\nM2")
    done = run_cli("optimize", str(path), "-o", str(tmp_path / "out.ngc"), timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith(f"{path}:7:") and "stationary point" in done.stderr and "--nurbs biarcs" in done.stderr
    assert not (tmp_path / "out.ngc").exists()


def test_inverse_time_nurbs_names_the_option() -> None:
    with pytest.raises(NCError, match="--nurbs biarcs"):
        interpret("G21 G93\nG5.2 X10 Y10 P1 F2\nX20 Y0 P1\nG5.3\nM2")
    assert interpret("G21 G93\nG5.2 X10 Y10 P1 F2\nX20 Y0 P1\nG5.3 F2\nM2", nurbs="biarcs").motions


@pytest.mark.rs274
def test_nurbs_outside_g17_is_rejected_by_both_front_ends(tmp_path: Path, rs274: str) -> None:
    """rs274 accepts it, but LinuxCNC's task would run X Y as the plane's axes (Z X in G18)."""
    path = _write(tmp_path, "g18", "G18 G21 F100\nG5.2 X10 Y10 P1\nX20 Y0 P1\nX30 Y10 P1\nG5.3\nM2")
    assert run_rs274(path)[0] == 0
    for front_end in (interpret_file, interpret_rs274):
        with pytest.raises(NCError, match="outside the XY plane") as error:
            front_end(path)
        assert error.value.location.line == 5


@pytest.mark.rs274
def test_rs274_front_end_rejects_what_it_cannot_read(tmp_path: Path, rs274: str) -> None:
    g91 = _write(tmp_path, "g91", "G21 G91 F100\nG5.2 X10 Y10 P1\nX10 Y-10 P1\nG5.3\nG90\nM2")
    with pytest.raises(NCError, match="G91"):
        interpret_rs274(g91)
    spline = _write(tmp_path, "g5", "G21 F100\nG5.1 X10 Y0 I5 J5\nM2")
    with pytest.raises(NCError, match="--frontend builtin"):
        interpret_rs274(spline)
