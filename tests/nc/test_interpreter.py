"""The interpreter's output model: arcs in every plane, units, offsets, bounds (hand-computed)."""

from __future__ import annotations

import math

import pytest

from contourfeed.errors import NCError, ResourceLimitError
from contourfeed.nc import interpret
from contourfeed.nc.program import Motion, PathControl
from contourfeed.nc.records import new_motion


def motions(text: str) -> tuple[Motion, ...]:
    return interpret(text + "\nM2\n").motions


def test_g17_arc_record() -> None:
    (_, arc) = motions("G0 X1 Y0\nG3 X0 Y1 I-1 J0 F100")
    assert arc.kind == "arc"
    assert arc.start == (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert arc.end == (0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    assert arc.center == (0.0, 0.0, 0.0)
    assert arc.normal == (0.0, 0.0, 1.0)
    assert arc.turns == 0
    assert arc.feed == 100.0
    assert arc.to_json_dict() == {
        "line": 2, "kind": "arc", "start": [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], "end": [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        "feed": 100.0, "units": "mm", "center": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "turns": 0,
    }


@pytest.mark.parametrize(
    ("plane", "words", "center", "normal"),
    [
        ("G17", "G2 X2 Y0 I1 J0", (1.0, 0.0, 5.0), (0.0, 0.0, -1.0)),
        ("G18", "G2 X2 Z5 I1 K0", (1.0, 0.0, 5.0), (0.0, -1.0, 0.0)),
        ("G18", "G3 X2 Z5 I1 K0", (1.0, 0.0, 5.0), (0.0, 1.0, 0.0)),
        ("G19", "G3 Y2 Z5 J1 K0", (0.0, 1.0, 5.0), (1.0, 0.0, 0.0)),
    ],
)
def test_arc_planes(plane: str, words: str, center: tuple[float, ...], normal: tuple[float, ...]) -> None:
    arc = motions(f"G0 X0 Y0 Z5\n{plane} {words} F10")[-1]
    assert arc.center == pytest.approx(center)
    assert arc.normal == normal


def test_full_circle_helix_with_turns() -> None:
    arc = motions("G0 X1 Y0 Z0\nG2 X1 Y0 Z-2 I-1 J0 P3 F50")[-1]
    assert arc.turns == 2
    assert arc.end == (1.0, 0.0, -2.0, 0.0, 0.0, 0.0)
    assert arc.center == (0.0, 0.0, 0.0)


def test_units_switch_converts_position_not_feed() -> None:
    first, second = motions("G21 G1 X25.4 F100\nG20 G1 Y1")
    assert second.start[0] == pytest.approx(1.0)
    assert second.units == "inch" and first.units == "mm"
    assert second.feed == 100.0  # LinuxCNC keeps the number


def test_inverse_time_feed_is_converted() -> None:
    (line,) = motions("G93 G1 X30 Y40 F2")
    assert line.feed == pytest.approx(100.0)  # 50 mm in 1/2 min
    assert line.inverse_time


def test_path_control_recorded() -> None:
    a, b = motions("G64 P0.02 Q0.01 G1 X1 F5\nG61 G1 X2")
    assert a.path_control == PathControl("G64", 0.02, 0.01)
    assert b.path_control == PathControl("G61", None, None)


def test_offsets_and_g53() -> None:
    moves = motions("G10 L2 P2 X10\nG55 G0 X1\nG53 G0 X0\nG54 G0 X0")
    assert [m.end[0] for m in moves] == [1.0, -10.0, 0.0]


def test_events_for_dwell_stop_tool_and_end() -> None:
    program = interpret("G4 P1.5\nT2 M6\nM0\nM2\n")
    kinds = [(item.kind, getattr(item, "seconds", 0.0)) for item in program.items]
    assert ("dwell", 1.5) in kinds
    assert any(kind == "tool_change" for kind, _ in kinds)
    assert any(kind == "stop" for kind, _ in kinds)
    assert kinds[-1][0] == "end"


def test_runaway_loop_is_bounded() -> None:
    with pytest.raises(ResourceLimitError) as caught:
        interpret("o1 while [1]\no1 endwhile\nM2\n", max_loop_iterations=1000)
    assert caught.value.location.line == 1
    assert "1000 iterations" in caught.value.message


def test_unknown_word_column() -> None:
    with pytest.raises(NCError) as caught:
        interpret("G0 X1  $2\nM2\n", filename="p.ngc")
    assert caught.value.format() == "p.ngc:1:8: error: Bad character '$' used"


def test_fast_motion_constructor_equals_dataclass() -> None:
    pc = PathControl("G64", 0.1, None)
    args = (3, "arc", (0.0,) * 6, (1.0,) * 6, 12.0, "inch", (0.5, 0.0, 0.0), (0.0, 0.0, -1.0), 2, pc, True,
            (0.0, 0.0, 1.5, 0.0, 0.0, 0.0))
    work = (0.5, 0.25, 0.0, 0.0, 0.0, 0.0)
    assert new_motion(*args, work) == Motion(*args, work_offset=work)
    assert hash(new_motion(*args, work)) == hash(Motion(*args, work_offset=work))
    assert new_motion(*args, work) != Motion(*args)


def test_polar_coordinates() -> None:
    (move,) = motions("G0 @2 ^30")
    assert move.end[:2] == pytest.approx((2 * math.cos(math.radians(30)), 1.0))


def test_crlf_and_line_numbers(tmp_path) -> None:  # noqa: ANN001
    from contourfeed.nc import interpret_file

    path = tmp_path / "crlf.ngc"
    path.write_bytes(b"N10 G21 G90\r\nN20 G0 X1\r\nG1 Y2 F10\r\nN30 (note)\r\nM2\r\n")
    moves = interpret_file(path).motions
    assert [(m.line, m.end[:2]) for m in moves] == [(2, (1.0, 0.0)), (3, (1.0, 2.0))]


def test_program_size_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    from contourfeed.nc import source

    monkeypatch.setattr(source, "MAX_LINES", 10)
    with pytest.raises(ResourceLimitError, match="longer than 10 lines"):
        interpret("G0 X1\n" * 20 + "M2\n")
