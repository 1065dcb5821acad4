"""``contourfeed parse``'s table formatted for all motions at once: the same text as row by row."""

from __future__ import annotations

import math
import random

import pytest

from contourfeed.cli import listing
from contourfeed.nc import interpret
from contourfeed.nc.program import Motion, PathControl

#: Values where ``%10.4f`` is easy to get wrong: ties at the 5th decimal (exact in binary or
#: not), the widths' limits, signed zeros, rounding up into the next digit, huge and tiny, infinities, NaN.
AWKWARD = [0.0, -0.0, 0.03125, -0.03125, 0.00005, 1.00005, 2.5e-5, -2.5e-5, 0.00015, 0.99995, 9.99995,
           9999.99995, -9999.99995, 99999.99995, 99999.9999, -9999.9999, 9999.9999, 1e4, -1e4, 1e5, -1e5,
           123456.7, 1e300, -1e-300, 5e-324, 1234.56785, -1234.56785, 0.123449999999, 0.12345,
           math.inf, -math.inf, math.nan]


def _value(rng: random.Random) -> float:
    draw = rng.random()
    if draw < 0.1:
        return rng.choice([0.0, -0.0])
    if draw < 0.25:
        return rng.choice(AWKWARD)
    if draw < 0.4:  # near a tie at the 5th decimal, either side
        tie = (rng.randint(-10**8, 10**8) + 0.5) / 1e4
        return rng.choice([tie, math.nextafter(tie, math.inf), math.nextafter(tie, -math.inf)])
    if draw < 0.6:
        return round(rng.uniform(-500, 500), rng.randint(0, 6))
    if draw < 0.8:
        return rng.uniform(-2e5, 2e5)
    return rng.uniform(-10, 10)


def _motions(count: int, seed: int, zero_feed: bool = True) -> list[Motion]:
    rng = random.Random(seed)
    motions = []
    for index in range(count):
        kind = rng.choice(["rapid", "line", "arc", "arc", "nurbs"])
        end = tuple(_value(rng) for _ in range(6))
        feed = None if kind == "rapid" else rng.choice([_value(rng), 999.0, 1e7, 0.0])
        if not zero_feed and feed == 0.0:
            feed = 0.5
        arc = kind == "arc"
        center = tuple(_value(rng) for _ in range(3)) if arc else None
        normal = rng.choice([(0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (-0.0, 0.0, -1.0)]) if arc else None
        turns = rng.choice([0, 0, 1, 9, 10, 123]) if arc else 0
        line = rng.choice([index + 1, 999_999, 1_000_000, 1_234_567])
        motions.append(Motion(line, kind, end, end, feed, rng.choice(["mm", "inch"]), center, normal, turns,  # type: ignore[arg-type]
                              PathControl()))
    return motions


def _rows(motions: list[Motion]) -> str:
    return "".join(listing.row_text(motion) + "\n" for motion in motions)


@pytest.mark.parametrize("zero_feed", [False, True])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_joined_rows_are_the_rows(seed: int, zero_feed: bool) -> None:
    """Signed zeros and awkward values in the coordinates; zero feeds, which take the row by
    row formatting, in half of the cases."""
    motions = _motions(4000, seed, zero_feed)
    assert listing.table_text(motions) == listing.HEADER + "\n" + _rows(motions)
    # in pieces of a few rows, the caches shared: some pieces without a -0.0 (keyed by value)
    pieces = list(listing.table_pieces(motions, rows=7))
    assert len(pieces) == 1 + math.ceil(len(motions) / 7) and "".join(pieces) == listing.HEADER + "\n" + _rows(motions)


def test_plain_program_table() -> None:
    lines = ["G20 G17 G90", "G0 X0 Y0 Z0.1", "G1 Z-0.05 F12.5"]
    lines += [f"X{k * 0.0137:.4f} Y{math.sin(k / 50.0):.4f}" for k in range(3000)]
    lines += ["G1 X1 Y0", "G2 X-1 Y0 I-1 J0", "G18 G3 X1 Z-0.05 I1 K0", "M2"]
    motions = interpret("\n".join(lines) + "\n").motions
    text = listing.table_text(motions)
    assert text == listing.HEADER + "\n" + _rows(list(motions))


def test_console_script_ends_parse_without_teardown(tmp_path, monkeypatch, capsys) -> None:  # noqa: ANN001
    """``run()``: after ``parse`` the streams are flushed and the process ends by ``os._exit``
    with the status; another command (and any command under a tracer) ends by ``sys.exit``."""
    import contourfeed.cli as cli

    program = tmp_path / "p.ngc"
    program.write_text("G21 G0 X1\nG1 Y2 F100\nM2\n")
    exits: list[int] = []
    monkeypatch.setattr(cli.os, "_exit", exits.append)
    monkeypatch.setattr(cli.sys, "gettrace", lambda: None)
    monkeypatch.setattr(cli.sys, "getprofile", lambda: None)
    monkeypatch.setattr(cli, "quick_exit", False)
    monkeypatch.setattr(cli.sys, "argv", ["contourfeed", "parse", str(program)])
    with pytest.raises(SystemExit):  # the stand-in for os._exit returns, then sys.exit follows
        cli.run()
    assert exits == [0]
    assert capsys.readouterr().out.splitlines()[-1] == "2 motions"
    monkeypatch.setattr(cli, "quick_exit", False)
    monkeypatch.setattr(cli.sys, "argv", ["contourfeed", "parse", str(tmp_path / "missing.ngc")])
    with pytest.raises(SystemExit) as done:
        cli.run()
    assert done.value.code == 2 and exits == [0]
