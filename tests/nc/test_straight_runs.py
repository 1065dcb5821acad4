"""Runs of plain straight moves read together (``nc.straight_runs``): the same program, events
and errors as line by line."""

from __future__ import annotations

import random

import pytest

from contourfeed.errors import NCError
from contourfeed.nc import fast_path, interpret, interpret_file, straight_runs


def _line_by_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs no window at once: every straight line through the line-by-line loop."""
    monkeypatch.setattr(fast_path, "run_in_bulk", lambda interp, entries, shapes, index: None)


def _both(text: str, monkeypatch: pytest.MonkeyPatch):  # noqa: ANN202 - (Program | str, Program | str)
    """The program (or the error's text) read with windows, then line by line."""
    results = []
    for bulk in (True, False):
        with monkeypatch.context() as patch:
            if not bulk:
                _line_by_line(patch)
            try:
                results.append(interpret(text))
            except NCError as error:
                results.append(error.format())
    return results


#: Lines that stop or leave a window: G words the regular expression does not take as G0/G1,
#: a zero feed on a rapid, incremental mode, a modal arc, canned cycles (a G1 between two: a new
#: initial level for the second), an o-word subroutine
#: (its motions carry the calling line), numbers with a sign or without digits after the point.
ODD = ["G1.00 X1", "G0.00 X3", "G01.0 X2", "G00.0 Y1", "G0 Z5\nG81 R1 Z-1\nX2 Y2\nG1 X0 Z3\nG98 G81 R1 Z-2\nX1\nG80 G0 Z5", "G0 X1 F0\nF50", "F100", "G91", "G90", "G2 X1 Y1 R5\nG0 X0",
       "G81 R1 Z-1\nX2 Y2\nG80 G1 X0", "X+.5", "X5.", "F200", "G0 X1 Y2 Z3 A4 B5 C6", "X1 Z2", "G1 Z1 C1 F50",
       "o100 call", "G20", "G21", "M5", "G1 F100"]


def _program(rng: random.Random, lines: int) -> str:
    body = ["G21 G90 G17 F100 G0", "o100 sub", "G1 X9 Y9", "X8", "G0 Z1", "o100 endsub"]
    for _ in range(lines):
        draw = rng.random()
        if draw < 0.1:
            body.append(rng.choice(ODD))
        else:
            words = [f"{letter}{rng.choice([0, -0.0, 1.5, -2.25, 3, 0.0001, 10])}" for letter in "xyzabc"
                     if rng.random() < 0.4] or ["x1"]
            head = rng.choice(["", "", "", "G1 ", "G0 ", "G01", "G00 "])
            tail = rng.choice(["", "", "", " F250", " F99.5"])
            body.append(head + " ".join(words) + tail)
    return "\n".join(body + ["M2"]) + "\n"


@pytest.mark.parametrize("seed", range(12))
def test_windows_give_what_line_by_line_gives(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    rng = random.Random(seed)
    text = _program(rng, rng.choice([30, 300, 3000]))
    bulk, single = _both(text, monkeypatch)
    assert bulk == single


def test_long_runs_grow_the_window(monkeypatch: pytest.MonkeyPatch) -> None:
    """10 000 plain lines with G, F and plain coordinates: windows up to 4096 lines."""
    lines = ["G20 G0 X0 Y0", "G1 F10"]
    lines += [f"X{k / 7:.4f} Y{k % 13 * 0.5:.4f}" if k % 500 else f"G0 X{k} F{k}" for k in range(1, 10_000)]
    text = "\n".join(lines + ["M2"]) + "\n"
    bulk, single = _both(text, monkeypatch)
    assert bulk == single and len(bulk.motions) == 10_001  # type: ignore[union-attr] - "G1 F10" is one too


def test_errors_keep_their_place(monkeypatch: pytest.MonkeyPatch) -> None:
    for bad in ["X1 Y2\nX1.2.3 Y4\n", "G1 X1 F10\nX2\nXZ5\n", "G0 X1\nG1 X2\n", "G1 F9\nX1\nX2 F-5\n",
                "G1 F9\nX1\nX2 F-0\n", "G1 F9\nX1\nX-\n", "G1 F9\nX1\nX\n", "G1 F9\nX1\nY1E2\n",
                "G1 F9\nX1\nG2 X1 Y1 R5\nX3 Y0\n", "G1 F9\nG93\nX1\n"]:
        bulk, single = _both("G21 G90\n" + bad + "M2\n", monkeypatch)
        assert isinstance(bulk, str) and bulk == single


def test_file_with_crlf_and_comments(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:  # noqa: ANN001
    """Shapes of lines read one by one (CRLF), comments and line numbers between plain lines."""
    lines = ["G21 G90 G1 F100"] + [f"X{k} Y{k % 3}" if k % 7 else f"N{k} X{k} (c)" for k in range(200)] + ["M2"]
    path = tmp_path / "p.ngc"
    path.write_bytes(("\r\n".join(lines) + "\r\n").encode())
    with monkeypatch.context() as patch:
        _line_by_line(patch)
        single = interpret_file(path)
    assert interpret_file(path) == single


@pytest.mark.parametrize("bound", ["full", "direct"])
def test_numbers_start_afresh_when_full(bound: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The cache of numbers emptied when full; converted without it (for a while) where a
    window's numbers were mostly new."""
    if bound == "full":
        monkeypatch.setattr(straight_runs, "_MAX_NUMBERS", 10)
    else:
        monkeypatch.setattr(straight_runs, "_WARM_NUMBERS", 0)
        monkeypatch.setattr(straight_runs, "_DIRECT_NUMBERS", 100)
    text = "G21 G1 F100\n" + "".join(f"X{k} Y{k / 3:.5f}\n" for k in range(500)) + "M2\n"
    bulk, single = _both(text, monkeypatch)
    assert bulk == single


def _end_state(text: str) -> tuple[object, ...]:
    """The interpreter's state where the text ends (without M2: the run stops with an error)."""
    from contourfeed.nc.interpreter import Interpreter
    from contourfeed.nc.source import LineSource

    interp = Interpreter(LineSource.from_text(text))
    with pytest.raises(NCError):
        interp.run()
    return (interp.items, interp.pos, interp.feed, interp.motion_mode, interp.previous_motion, interp.cycle_initial,
            interp.line_index)


@pytest.mark.parametrize("seed", range(40))
def test_the_state_after_a_window_is_the_line_by_lines(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Programs cut after a run of straight lines: motion mode, the mode before the last line
    (a single G1 between arcs), a canned cycle's initial level, the position and the feed."""
    rng = random.Random(seed)
    lines = ["G21 G90 G17 F100 G0 X0 Y0 Z5", rng.choice(["G81 R1 Z-1 X1 Y1", "G2 X1 Y1 R5", "G0 X1", "G93", "G94"])]
    lines += _program(rng, rng.randint(1, 40)).splitlines()[6:-1]
    text = "\n".join(lines) + "\n"
    bulk = _end_state(text)
    with monkeypatch.context() as patch:
        _line_by_line(patch)
        single = _end_state(text)
    assert bulk == single
