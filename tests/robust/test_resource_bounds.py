"""Every documented resource bound (docs/robustness.md) holds exactly at its value and, when
hit, is a ResourceLimitError that names the place and the bound."""

from __future__ import annotations

import itertools
import tracemalloc
from collections.abc import Iterator
from pathlib import Path

import pytest

from contourfeed.errors import NCError, ResourceLimitError
from contourfeed.nc import control_flow, cycles, expressions, interpret, interpret_file, source
from contourfeed.nc.interpreter import Interpreter
from contourfeed.nc.source import CHUNK, LineSource


def nested(depth: int) -> str:
    return f"G1 X{'[' * depth}1{']' * depth} F1\nM2\n"


def test_expression_depth_bound_is_exact() -> None:
    assert interpret(nested(expressions.MAX_DEPTH)).motions[0].end[0] == 1.0
    with pytest.raises(ResourceLimitError, match=f"nested deeper than {expressions.MAX_DEPTH} levels") as caught:
        interpret(nested(expressions.MAX_DEPTH + 1), filename="deep.ngc")
    assert (caught.value.location.file, caught.value.location.line) == ("deep.ngc", 1)
    # parameter indirection counts as nesting too
    with pytest.raises(ResourceLimitError, match="nested deeper"):
        interpret("G1 X" + "#" * 80 + "1 F1\nM2\n")


@pytest.mark.parametrize(
    ("loop", "line"),
    [
        ("o1 while [1]\nG1 X1\no1 endwhile\n", 2),
        ("o1 do\nG1 X1\no1 while [1]\n", 2),
        ("o1 repeat [1000]\nG1 X1\no1 endrepeat\n", 2),
    ],
)
def test_loop_bound_is_exact_and_names_the_loop(loop: str, line: int) -> None:
    text = f"G21 F100\n{loop}M2\n"
    with pytest.raises(ResourceLimitError, match="loop ran more than 50 iterations") as caught:
        interpret(text, filename="loop.ngc", max_loop_iterations=50)
    assert caught.value.location.line == line
    counted = "G21 F100\no1 repeat [50]\nG1 X1\nG1 X0\no1 endrepeat\nM2\n"
    assert len(interpret(counted, max_loop_iterations=50).motions) == 100


def test_default_loop_bound() -> None:
    assert control_flow.DEFAULT_MAX_ITERATIONS == 1_000_000


def test_call_depth_bound() -> None:
    text = "o<r> sub\no<r> call\no<r> endsub\no<r> call\nM2\n"
    with pytest.raises(ResourceLimitError, match=f"nested deeper than {control_flow.MAX_CALL_DEPTH}"):
        interpret(text)


def test_total_work_bound_stops_nested_loops(monkeypatch: pytest.MonkeyPatch) -> None:
    # each loop keeps its own bound, but 1000 x 1000 x 1000 empty passes would take hours
    monkeypatch.setattr(control_flow, "MAX_TOTAL_PASSES", 5000)
    text = "o1 repeat [100]\no2 repeat [100]\no2 endrepeat\no1 endrepeat\nM2\n"
    with pytest.raises(ResourceLimitError, match="more than 5000 loop passes and subroutine calls") as caught:
        interpret(text, filename="nest.ngc")
    assert caught.value.location.file == "nest.ngc" and caught.value.location.line in (2, 3)
    assert interpret("o1 repeat [40]\no2 repeat [100]\no2 endrepeat\no1 endrepeat\nM2\n").motions == ()


def test_total_work_bound_stops_a_recursive_call_tree(monkeypatch: pytest.MonkeyPatch) -> None:
    # depth 30 only, but 2^30 calls: the depth bound alone does not end it
    monkeypatch.setattr(control_flow, "MAX_TOTAL_PASSES", 10_000)
    text = (
        "o<t> sub\no1 if [#1 GT 0]\no<t> call [#1-1]\no<t> call [#1-1]\no1 endif\no<t> endsub\n"
        "o<t> call [30]\nM2\n"
    )
    with pytest.raises(ResourceLimitError, match="more than 10000 loop passes and subroutine calls"):
        interpret(text)


def test_size_bound_on_motions_from_loops_and_cycles(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(control_flow, "MAX_ITEMS", 1000)
    monkeypatch.setattr(cycles, "MAX_ITEMS", 1000)
    loop = "G21 F100\no1 repeat [10000]\nG1 X1\nG1 X0\no1 endrepeat\nM2\n"
    with pytest.raises(ResourceLimitError, match="more than 1000 motions and events"):
        interpret(loop)
    cycle = "G21 G91 F100\nG81 X1 Y1 Z-1 R1 L1000000000\nM2\n"
    with pytest.raises(ResourceLimitError, match="canned cycle L1000000000 would make more than 1000") as caught:
        interpret(cycle)
    assert (caught.value.location.line, caught.value.location.col) == (2, 18)


def endless_program() -> Iterator[str]:
    """An infinite program: a line source must stop it at its bound, not exhaust memory."""
    yield "G21 F100"
    for k in itertools.count():
        yield f"G1 X{k % 100}"


def test_line_bound_stops_an_endless_stream(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(source, "MAX_LINES", 10_000)
    stream = endless_program()
    consumed = itertools.count()
    counted = (line for line, _ in zip(stream, consumed))
    with pytest.raises(ResourceLimitError, match="longer than 10000 lines") as caught:
        Interpreter(LineSource(counted, "endless.ngc")).run()
    assert (caught.value.location.file, caught.value.location.line) == ("endless.ngc", 10_001)
    assert next(consumed) <= 10_000 + CHUNK + 1  # read no further than one chunk past the bound


def write_program(path: Path, lines: int) -> Path:
    with path.open("w") as stream:
        stream.write("G21 G90 F1000\n")
        for k in range(lines):
            stream.write(f"G1 X{k % 1000 * 0.01:.3f} Y{k % 777 * 0.013:.3f} Z{-(k % 13) * 0.1:.2f}\n")
        stream.write("M2\n")
    return path


def test_a_file_is_read_in_chunks(tmp_path: Path) -> None:
    path = write_program(tmp_path / "long.ngc", 50_000)
    lines, handle = LineSource.from_path(path)
    with handle:
        assert lines.get(2) is not None
        assert lines.line_count == CHUNK  # one chunk read, not the file
    # an error early in a long file is reported after reading one chunk
    broken = tmp_path / "broken.ngc"
    broken.write_text("G21 F100\nG1 X[\n" + path.read_text())
    with pytest.raises(NCError, match="bad number format") as caught:
        interpret_file(broken)
    assert caught.value.location.line == 2


def test_memory_grows_linearly_with_the_program(tmp_path: Path) -> None:
    """Memory is the line cache plus the motions, about 0.6 kB per line (recorded: 577 B per
    line of 24 bytes), never a copy of the whole file at once; MAX_LINES bounds it."""
    n = 20_000
    path = write_program(tmp_path / "mem.ngc", n)
    tracemalloc.start()
    try:
        program = interpret_file(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(program.motions) == n
    assert peak / n < 1000, f"{peak / n:.0f} B per line"
