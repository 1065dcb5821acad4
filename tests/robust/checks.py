"""What a correct outcome is, for any input: an error of the hierarchy that says where, or a
result with only finite numbers. Shared by the fuzz tests and ``scripts/fuzz_long.py``."""

from __future__ import annotations

import math

import numpy as np

from contourfeed.errors import ContourfeedError, MachineDefinitionError
from contourfeed.nc import interpret
from contourfeed.nc.program import Motion, Program

#: Small loop bound for fuzzing, so that a mutated loop condition costs milliseconds.
FUZZ_LOOP_BOUND = 200


def check_error(error: ContourfeedError, *, lines: int | None = None, file: str | None = None) -> None:
    """An anticipated error prints as one line that names a place (and a valid one)."""
    text = error.format()
    assert "\n" not in text and "\r" not in text, f"error message spans lines: {text!r}"
    assert error.message.strip(), "empty error message"
    assert "np.float64" not in text and "array(" not in text, f"numpy repr in the message: {text}"
    if isinstance(error, MachineDefinitionError):
        assert error.file and error.key
        return
    if lines is not None:
        location = error.location
        assert location is not None, f"no location: {text}"
        if file is not None:
            assert location.file == file, text
        assert location.line is not None and 1 <= location.line <= lines + 1, f"line out of range: {text}"
        assert location.col is None or location.col >= 1, text


def check_program(program: Program) -> None:
    """Every number of an interpreted program is finite; arcs have a unit normal."""
    for item in program.items:
        if item.__class__ is not Motion:
            continue
        values = [*item.start, *item.end]
        if item.feed is not None:
            values.append(item.feed)
        if item.center is not None:
            values.extend(item.center)
        assert all(math.isfinite(v) for v in values), f"non-finite motion at line {item.line}: {item}"
        if item.kind == "arc":
            assert item.normal is not None
            assert abs(math.fsum(n * n for n in item.normal) - 1.0) < 1e-9, item
        if item.feed is not None:
            assert item.feed >= 0.0, item


def interpret_checked(text: str, name: str = "fuzz.ngc") -> str:
    """Interpret ``text``; return ``"ok"`` or the error class name; raise AssertionError (or the
    unexpected exception itself) on a defect."""
    try:
        program = interpret(text, filename=name, max_loop_iterations=FUZZ_LOOP_BOUND)
    except ContourfeedError as error:
        check_error(error, lines=text.count("\n") + 1, file=name)
        return type(error).__name__
    check_program(program)
    return "ok"


def assert_finite(name: str, *arrays: object) -> None:
    """Every array (or float) is finite."""
    for array in arrays:
        values = np.asarray(array, dtype=float)
        assert np.all(np.isfinite(values)), f"{name}: non-finite values"
