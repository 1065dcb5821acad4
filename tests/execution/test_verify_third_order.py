"""verify's tool jerk and actuator force rate of the executed profile.

References: closed forms of hand-written CFPOLY programs on the Cartesian machine (a line
with a known squared feed; a line and a tangent arc at constant feed, whose join is an
acceleration step v^2/r), and a finite difference in time of the verified force along the
executed profile on the Hexaglide.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from contourfeed.errors import NCError
from contourfeed.execution.cfpoly import format_cfpoly, to_program_units
from contourfeed.execution.limits_header import (
    format_third_order_header,
    read_third_order_header,
)
from contourfeed.execution.rates import (
    STEP_TIME,
    feed_derivatives,
    force_rate,
    tool_jerk,
)
from contourfeed.execution.verify import TOLERANCE, verify_program
from tests.conftest import REPO, run_cli

J = 500.0  # m/s^3
R = 3e5  # N/s
LINE_P = np.array([0.01, 0.02, -0.01, 0.005, 0.0, 0.0])  # (m/s)^2 over sigma of the 0.1 m line


def _poly(c_si: np.ndarray) -> str:
    return format_cfpoly(to_program_units(c_si, "mm"))


def _line_program(header: str = "") -> str:
    return f"(CFORIGIN 0 0 0)\n{header}G21 G90 G17 G61\nG1 X100 Y0 F100000 {_poly(LINE_P)}\nM2\n"


def _line_arc_program(v: float) -> str:
    """A 100 mm line along +X, then a tangent quarter circle of radius 20 mm (G3), feed v (m/s)."""
    p = _poly(np.array([v * v, 0, 0, 0, 0, 0]))
    return (f"(CFORIGIN 0 0 0)\nG21 G90 G17 G61\nG1 X100 Y0 F100000 {p}\n"
            f"G3 X120 Y20 I0 J20 F100000 {p}\nM2\n")


def test_line_jerk_and_steps_equal_the_closed_form() -> None:
    """On a line x''' = x'' = 0: jerk_x = sqrt(P) P''/2 inside; from and to rest the
    acceleration steps by P'/2 at both ends."""
    v = verify_program("line.ngc", "cartesian", text=_line_program(), jerk=J)
    length = 0.1
    sigma = np.linspace(0.0, 1.0, 100001)
    p = np.polynomial.Polynomial(LINE_P)
    inside = np.max(np.abs(np.sqrt(p(sigma)) * p.deriv(2)(sigma) / length**2 / 2)) / J
    by_place = v.third_order.by_place
    assert by_place["inside"]["tool_jerk"].value == pytest.approx(inside, rel=1e-9)
    assert by_place["inside"]["tool_jerk"].actuator == "X"
    assert by_place["start"]["tool_jerk"].value == pytest.approx(p.deriv()(0.0) / length / 2 / (J * STEP_TIME), rel=1e-12)
    assert by_place["end"]["tool_jerk"].value == pytest.approx(p.deriv()(1.0) / length / 2 / (J * STEP_TIME), rel=1e-12)
    peak = v.peaks["tool_jerk"]
    assert (peak.place, peak.line, peak.s) == ("start", 3, 0.0)
    assert peak.value > TOLERANCE and not v.ok  # a start at 0.1 m/s with an acceleration: a step
    assert "actuator_force_rate" not in v.peaks and v.third_order.coulomb is None


def test_line_then_tangent_arc_steps_by_the_centripetal_acceleration() -> None:
    """At constant feed v the acceleration jumps from 0 to v^2/r (+Y) at the join; inside the
    arc the jerk is v^3/r^2; at its end the acceleration v^2/r (-X) drops to rest."""
    speed, radius = 0.1, 0.02
    v = verify_program("line_arc.ngc", "cartesian", text=_line_arc_program(speed), jerk=J)
    by_place = v.third_order.by_place
    join = by_place["join"]["tool_jerk"]
    assert join.value == pytest.approx(speed**2 / radius / (J * STEP_TIME), rel=1e-9)
    assert (join.actuator, join.line, join.place) == ("Y", 4, "join")
    assert join.s == pytest.approx(0.1, abs=1e-12)
    assert by_place["end"]["tool_jerk"].value == pytest.approx(speed**2 / radius / (J * STEP_TIME), rel=1e-9)
    assert by_place["end"]["tool_jerk"].actuator == "X"
    assert by_place["start"]["tool_jerk"].value == pytest.approx(0.0, abs=1e-12)  # a line at constant feed
    assert by_place["inside"]["tool_jerk"].value == pytest.approx(speed**3 / radius**2 / J, rel=1e-6)
    assert v.peaks["tool_jerk"].is_step and not v.ok
    # the step is independent of the servo period
    fine = verify_program("line_arc.ngc", "cartesian", text=_line_arc_program(speed), jerk=J, period=1e-4)
    assert fine.third_order.by_place["join"]["tool_jerk"].value == pytest.approx(join.value, rel=1e-12)


def _hexaglide_program() -> str:
    """A line and a quarter circle of 100 mm radius on the Hexaglide, a smooth squared feed (> 0)."""
    c = np.array([0.04, 0.03, -0.02, 0.01, -0.004, 0.001])
    d = np.array([c.sum(), -0.03, 0.01, 0.0, 0.0, 0.0])  # continuous at the join
    return f"(CFORIGIN 0 0 -1000)\nG21 G90 G17 G61\nG1 X0 Y100 Z0 F1000000 {_poly(c)}\n" \
           f"G3 X-100 Y0 I0 J-100 F1000000 {_poly(d)}\nM2\n"


def test_force_rate_matches_a_difference_of_the_verified_force() -> None:
    """Inside the pieces the analytic d tau/dt equals the central difference in time of the
    force without Coulomb friction, ID(x, xd, xdd) + viscous q_dot, along the executed steps."""
    from contourfeed.execution.feedpoly import PiecewiseFeed
    from contourfeed.execution.interpolator import execute
    from contourfeed.execution.verify import build_verified_path
    from contourfeed.machines import load_machine
    from contourfeed.nc import interpret

    text = _hexaglide_program()
    machine = load_machine("hexaglide")
    period = 2e-5
    rate_limit = 1000.0  # N/s: utilisations of order 0.1 to 1
    v = verify_program("arc.ngc", machine, text=text, force_rate=rate_limit, period=period)
    peak = v.third_order.by_place["inside"]["actuator_force_rate"]
    # the reference: the verified force along the executed profile, differenced in time
    path, pieces, _ = build_verified_path(interpret(text), text, np.array([0.0, 0.0, -1.0]))
    feed = PiecewiseFeed(np.array([p.s0 for p in pieces] + [pieces[-1].s1]), np.array([p.coefficients for p in pieces]))
    run = execute(feed, period=period)
    segment = np.array([p.segment for p in pieces])[np.minimum(run.part, len(pieces) - 1)]
    x, dx, ddx = path.evaluate(run.s, segment)
    xd, xdd = dx * run.sd[:, None], ddx * run.sd[:, None] ** 2 + dx * run.sdd[:, None]
    _, qd, _ = machine.actuator_motion(x, xd, xdd)
    tau = machine.inverse_dynamics(x, xd, xdd, friction=False) + machine.friction.viscous * qd
    inner = np.arange(1, run.t.size - 1)  # central differences of full periods inside one piece
    inner = inner[(run.part[inner - 1] == run.part[inner + 1])
                  & np.isclose(run.t[inner + 1] - run.t[inner - 1], 2 * period, rtol=1e-9, atol=0.0)]
    rate = (tau[inner + 1] - tau[inner - 1]) / (run.t[inner + 1] - run.t[inner - 1])[:, None]
    utilisation = np.abs(rate) / rate_limit
    k, j = np.unravel_index(int(np.argmax(utilisation)), utilisation.shape)
    assert peak.value == pytest.approx(float(utilisation[k, j]), rel=2e-3)
    parts = np.minimum(run.part[inner], len(pieces) - 1)
    analytic, _ = force_rate(machine, path, run.s[inner], segment[inner], *feed_derivatives(feed, parts, run.s[inner]))
    assert np.abs(analytic - rate).max() <= 1e-5 * np.abs(rate).max()
    assert peak.actuator == machine.actuator_names[j]
    assert 0.1 < peak.value
    # the Coulomb steps are counted apart: every actuator starts and stops, reversals between
    coulomb = v.third_order.coulomb
    assert coulomb.count >= 2 * len(machine.actuator_names)
    assert coulomb.largest == pytest.approx(2 * max(machine.friction.coulomb), rel=1e-12) or \
        coulomb.largest == pytest.approx(max(machine.friction.coulomb), rel=1e-12)


def test_no_third_order_limit_leaves_the_output_as_before() -> None:
    v = verify_program("line.ngc", "cartesian", text=_line_program())
    assert set(v.peaks) == {"tool_feed", "actuator_speed", "actuator_force"}
    assert v.third_order is None
    data = v.to_json_dict()
    assert "third_order" not in data and all("place" not in p for p in data["peaks"].values())


def test_header_round_trip_and_the_option_overrides() -> None:
    lines = format_third_order_header([J, J, J, np.inf, np.inf, np.inf], [R, R, 2 * R])
    assert lines == ("CFJERK 500.0 500.0 500.0 inf inf inf", "CFFORCERATE 300000.0 300000.0 600000.0")
    assert format_third_order_header(None, [np.inf] * 3) == ()
    header = "".join(f"({line})\n" for line in lines)
    jerk, rate = read_third_order_header(header, 3)
    assert jerk.tolist() == [J, J, J, np.inf, np.inf, np.inf] and rate.tolist() == [R, R, 2 * R]
    text = _line_arc_program(0.1).replace("(CFORIGIN 0 0 0)\n", "(CFORIGIN 0 0 0)\n" + header)
    from_header = verify_program("h.ngc", "cartesian", text=text)
    assert from_header.third_order.sources == {"jerk": "header", "force_rate": "header"}
    assert from_header.third_order.limits.force_rate.tolist() == [R, R, 2 * R]
    step = from_header.third_order.by_place["join"]["tool_jerk"].value
    given = verify_program("h.ngc", "cartesian", text=text, jerk=2 * J)
    assert given.third_order.sources == {"jerk": "option", "force_rate": "header"}
    assert given.third_order.by_place["join"]["tool_jerk"].value == pytest.approx(step / 2, rel=1e-12)


def test_the_machine_limits_are_the_last_default(tmp_path: Path) -> None:
    definition = (REPO / "tests" / "data" / "cartesian_frictionless.toml").read_text()
    machine = tmp_path / "jerky.toml"
    machine.write_text(definition.replace('name = "cartesian_frictionless"', 'name = "jerky"')
                       + "\n[limits]\njerk = 1000.0\n")
    v = verify_program("l.ngc", str(machine), text=_line_arc_program(0.1))
    assert v.third_order.sources == {"jerk": "machine"}
    assert v.third_order.by_place["join"]["tool_jerk"].value == pytest.approx(0.5 / (1000.0 * STEP_TIME), rel=1e-9)


@pytest.mark.parametrize("comment, message", [
    ("(CFJERK 500 500)", r":2:1: error: CFJERK needs 6 values \(X Y Z A B C\), found 2"),
    ("(CFJERK 500 500 x 1 1 1)", r":2:17: error: CFJERK value 2 is not a positive number or inf: 'x'"),
    ("(CFJERK 500 500 -1 1 1 1)", r":2:17: error: CFJERK value 2 is not a positive number or inf: '-1'"),
    ("(CFFORCERATE 1e5 1e5)", r":2:1: error: CFFORCERATE needs 3 values \(one per actuator\), found 2"),
    ("(CFJERK 500 500 500 inf inf inf", r":2:1: error: unterminated CFJERK comment"),
])
def test_a_malformed_header_names_the_line(tmp_path: Path, comment: str, message: str) -> None:
    program = tmp_path / "bad.ngc"
    program.write_text(_line_program(comment + "\n"))
    run = run_cli("verify", str(program), "--machine", "cartesian")
    assert run.returncode == 2, run.stdout + run.stderr
    assert re.search(re.escape(str(program)) + message, run.stderr), run.stderr
    assert "Traceback" not in run.stderr
    with pytest.raises(NCError):
        read_third_order_header(program.read_text(), 3, str(program))


def test_cli_lists_the_steps_and_fails(tmp_path: Path) -> None:
    program = tmp_path / "line_arc.ngc"
    program.write_text(_line_arc_program(0.1))
    run = run_cli("verify", str(program), "--machine", "cartesian", "--jerk", "500", "--force-rate", "3e5")
    assert run.returncode == 1, run.stdout + run.stderr
    # v^2/r / (J STEP_TIME) = 100 at the join (+Y) and at the end (-X, to rest)
    assert re.search(r"tool_jerk\s+(100\.0000|99\.9999)\d*\s+\(line 4, s = 0\.1\d+ m, t = [0-9.]+ s, [XY], (join|end)\)"
                     r"  EXCEEDED", run.stdout), run.stdout
    assert re.search(r"largest step \(join\): tool_jerk 100 \(line 4, s = 0\.100000 m, Y\)", run.stdout), run.stdout
    assert "actuator_force_rate" in run.stdout and "Coulomb steps (excluded from the force rate): 4" in run.stdout
    assert "jerk limit (option): X 500, Y 500, Z 500" in run.stdout
    data = json.loads(run_cli("verify", str(program), "--machine", "cartesian", "--jerk", "500", "--json").stdout)
    assert data["peaks"]["tool_jerk"]["place"] in ("join", "end")
    assert data["third_order"]["peaks_by_place"]["join"]["tool_jerk"]["actuator"] == "Y"
    assert data["ok"] is False
    bad = run_cli("verify", str(program), "--machine", "cartesian", "--jerk", "1,2")
    assert bad.returncode == 2 and "--jerk '1,2': expected 1 or 3 or 6 positive" in bad.stderr


def test_the_writer_records_the_limits_it_was_optimised_under() -> None:
    from contourfeed.output.emit import _header

    result = SimpleNamespace(path=SimpleNamespace(origin=np.zeros(3)), program=SimpleNamespace(source="p.ngc"),
                             machine=SimpleNamespace(name="hexaglide"), duration=1.0,
                             third_order={"jerk_limit": [500.0, 500.0, 500.0, None, None, None],
                                          "force_rate_limit": None})
    header = _header(result)
    assert header[-1] == "CFJERK 500.0 500.0 500.0 inf inf inf"
    assert read_third_order_header("".join(f"({h})\n" for h in header), 6)[0].tolist()[:3] == [J, J, J]
    result.third_order = None
    assert not any(h.startswith(("CFJERK", "CFFORCERATE")) for h in _header(result))


def test_an_output_optimised_under_a_jerk_limit_reads_back(tmp_path: Path) -> None:
    """optimize -o under --jerk writes CFJERK (no CFFORCERATE: none was active) and a
    third-order verdict line that is a valid comment; verify takes the limit from the header."""
    from contourfeed.output.emit import optimize_and_emit

    source, out = tmp_path / "in.ngc", tmp_path / "out.ngc"
    source.write_text("G21 G90 G17 G61\nG1 X50 Y0 F60000\nG1 X80 Y0\nM2\n")
    emitted = optimize_and_emit(source, out, "cartesian", force=True, jerk=500.0)
    text = out.read_text()
    assert "(CFJERK 500.0 500.0 500.0 inf inf inf)" in text.splitlines()[:8] and "CFFORCERATE" not in text
    assert re.search(r"^\(third-order verification: (ok|FAILED); max utilisation tool_jerk [^()]*\)$", text, re.MULTILINE)
    assert emitted.refinements == 0  # only the jerk fails: no grid halving
    again = verify_program(out, "cartesian")
    assert again.third_order.sources == {"jerk": "header"}
    assert again.peaks["tool_jerk"].value == pytest.approx(emitted.verification.peaks["tool_jerk"].value, rel=1e-12)
    run = run_cli("verify", str(out), "--machine", "cartesian", "--jerk", "1000", "--json")
    assert run.returncode in (0, 1), run.stderr
    data = json.loads(run.stdout)
    assert data["third_order"]["sources"] == {"jerk": "option"}
    assert data["peaks"]["tool_jerk"]["value"] == pytest.approx(again.peaks["tool_jerk"].value / 2, rel=1e-9)


def test_a_boundary_of_parts_is_a_piece_step() -> None:
    """Two collinear lines (P' jumps: an acceleration step (P'_2 - P'_1)/2, place ``piece``)
    and an arc written as two sub-arcs at constant feed (x'' continuous: no step, ``piece``)."""
    first, second = np.array([0.01, 0.004, 0, 0, 0, 0]), np.array([0.014, -0.002, 0, 0, 0, 0])
    text = (f"(CFORIGIN 0 0 0)\nG21 G90 G17 G61\nG1 X50 Y0 F100000 {_poly(first)}\n"
            f"G1 X100 Y0 F100000 {_poly(second)}\nM2\n")
    v = verify_program("lines.ngc", "cartesian", text=text, jerk=J)
    piece = v.third_order.by_place["piece"]["tool_jerk"]
    assert piece.value == pytest.approx(abs(-0.002 / 0.05 - 0.004 / 0.05) / 2 / (J * STEP_TIME), rel=1e-9)
    assert (piece.line, piece.actuator, "join" in v.third_order.by_place) == (4, "X", False)
    p = _poly(np.array([0.01, 0, 0, 0, 0, 0]))
    arcs = (f"(CFORIGIN 0 0 0)\nG21 G90 G17 G61\nG1 X100 Y0 F100000 {p}\n"
            f"G3 X114.1421356237 Y5.8578643763 I0 J20 F100000 {p}\n"
            f"G3 X120 Y20 I-14.1421356237 J14.1421356237 F100000 {p}\nM2\n")
    w = verify_program("arcs.ngc", "cartesian", text=arcs, jerk=J)
    assert w.third_order.by_place["piece"]["tool_jerk"].value <= 1e-4
    assert w.third_order.by_place["join"]["tool_jerk"].value == pytest.approx(0.01 / 0.02 / (J * STEP_TIME), rel=1e-9)


def test_measure_execution_adds_the_third_order_peaks() -> None:
    """measure_execution (the comparison's measurement) gives verify's third-order peaks."""
    from contourfeed.dynamics.third_order import resolve_limits
    from contourfeed.execution.feedpoly import PiecewiseFeed
    from contourfeed.execution.interpolator import execute
    from contourfeed.execution.verify import build_verified_path, measure_execution
    from contourfeed.machines import load_machine
    from contourfeed.nc import interpret

    text = _line_arc_program(0.1)
    machine = load_machine("cartesian")
    path, pieces, feeds = build_verified_path(interpret(text), text, np.zeros(3))
    feed = PiecewiseFeed(np.array([p.s0 for p in pieces] + [pieces[-1].s1]), np.array([p.coefficients for p in pieces]))
    segment, line = np.array([p.segment for p in pieces]), np.array([p.line for p in pieces])
    run = execute(feed)
    limits = resolve_limits(machine, J, R)
    peaks = measure_execution(machine, path, run, segment, line, np.asarray(feeds), feed=feed, third_order=limits)
    verified = verify_program("line_arc.ngc", machine, text=text, jerk=J, force_rate=R)
    for name in ("tool_jerk", "actuator_force_rate"):
        assert peaks[name] == verified.peaks[name]
    assert set(measure_execution(machine, path, run, segment, line, np.asarray(feeds))) == {
        "tool_feed", "actuator_speed", "actuator_force"}


def test_tool_jerk_matches_a_difference_of_the_executed_acceleration() -> None:
    """All three terms of x' sddd + 3 x'' sd sdd + x''' sd^3 (an arc with a varying feed):
    the analytic jerk inside the pieces equals the central difference in time of the tool
    acceleration x' sdd + x'' sd^2 along the executed steps."""
    from contourfeed.execution.feedpoly import PiecewiseFeed
    from contourfeed.execution.interpolator import execute
    from contourfeed.execution.verify import build_verified_path
    from contourfeed.nc import interpret

    c = np.array([0.01, 0.03, -0.02, 0.01, 0.0, 0.0])
    d = np.array([c.sum(), -0.02, 0.005, 0.0, 0.0, 0.0])
    text = (f"(CFORIGIN 0 0 0)\nG21 G90 G17 G61\nG1 X100 Y0 F100000 {_poly(c)}\n"
            f"G3 X120 Y20 I0 J20 F100000 {_poly(d)}\nM2\n")
    period = 2e-5
    v = verify_program("arc.ngc", "cartesian", text=text, jerk=1.0, period=period)
    peak = v.third_order.by_place["inside"]["tool_jerk"]
    path, pieces, _ = build_verified_path(interpret(text), text, np.zeros(3))
    feed = PiecewiseFeed(np.array([p.s0 for p in pieces] + [pieces[-1].s1]), np.array([p.coefficients for p in pieces]))
    run = execute(feed, period=period)
    segment = np.array([p.segment for p in pieces])[np.minimum(run.part, len(pieces) - 1)]
    _, dx, ddx = path.evaluate(run.s, segment)
    acceleration = ddx * run.sd[:, None] ** 2 + dx * run.sdd[:, None]
    inner = np.arange(1, run.t.size - 1)
    inner = inner[(run.part[inner - 1] == run.part[inner + 1])
                  & np.isclose(run.t[inner + 1] - run.t[inner - 1], 2 * period, rtol=1e-9, atol=0.0)]
    jerk = (acceleration[inner + 1] - acceleration[inner - 1]) / (2 * period)
    # at every step: the analytic jerk of the executed polynomials
    k = np.minimum(run.part[inner], len(pieces) - 1)
    analytic = tool_jerk(path, run.s[inner], segment[inner], *feed_derivatives(feed, k, run.s[inner]))
    assert np.abs(analytic - jerk).max() <= 1e-4 * np.abs(jerk).max()
    on_arc = segment[inner] == 1
    assert np.abs(jerk[on_arc, 1]).max() > 0.1 * np.abs(jerk).max()  # the arc's terms matter
    # and verify's peak is the largest of them (its dense samples include the piece ends)
    assert peak.value == pytest.approx(float(np.abs(jerk[:, :2]).max()), rel=2e-3)


def test_check_execution_measures_third_order_when_asked() -> None:
    """The comparison's check_execution passes the limits on (none by default)."""
    from contourfeed.dynamics.third_order import resolve_limits
    from contourfeed.execution.check import check_execution
    from contourfeed.execution.feedpoly import PiecewiseFeed
    from contourfeed.execution.verify import build_verified_path
    from contourfeed.machines import load_machine
    from contourfeed.nc import interpret

    text = _line_arc_program(0.1)
    machine = load_machine("cartesian")
    path, pieces, feeds = build_verified_path(interpret(text), text, np.zeros(3))
    feed = PiecewiseFeed(np.array([p.s0 for p in pieces] + [pieces[-1].s1]), np.array([p.coefficients for p in pieces]))
    segment = np.array([p.segment for p in pieces])
    plain = check_execution(machine, path, feed, segment, tool_feed=np.asarray(feeds))
    assert "tool_jerk" not in plain.peaks
    limited = check_execution(machine, path, feed, segment, tool_feed=np.asarray(feeds),
                              third_order=resolve_limits(machine, J, None))
    assert limited.peaks["tool_jerk"].value == pytest.approx(0.01 / 0.02 / (J * STEP_TIME), rel=1e-9)


def test_measurement_on_workers_is_the_one_pass(monkeypatch) -> None:  # noqa: ANN001
    """measure_execution's chunks of servo steps on 1 or 2 processes (chunks made small): the
    same peaks, place and time included (the first of equal peaks wins), as one pass."""
    from contourfeed.execution import verify as verify_module
    from contourfeed.execution.feedpoly import PiecewiseFeed
    from contourfeed.execution.interpolator import execute
    from contourfeed.machines import load_machine
    from contourfeed.nc import interpret

    text = _line_arc_program(0.1)
    machine = load_machine("cartesian")
    path, pieces, feeds = verify_module.build_verified_path(interpret(text), text, np.zeros(3))
    feed = PiecewiseFeed(np.array([p.s0 for p in pieces] + [pieces[-1].s1]), np.array([p.coefficients for p in pieces]))
    segment, line = np.array([p.segment for p in pieces]), np.array([p.line for p in pieces])
    run = execute(feed, period=1e-4)
    args = (machine, path, run, segment, line, np.asarray(feeds))
    whole = verify_module.measure_execution(*args, jobs=1)
    monkeypatch.setattr(verify_module, "CHUNK", 97)
    assert run.s.size > 5 * 97
    for jobs in (1, 2):
        assert verify_module.measure_execution(*args, jobs=jobs) == whole
