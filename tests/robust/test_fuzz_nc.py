"""Fuzzing the interpreter: any text gives a Program with finite numbers or one error of the
hierarchy that names a valid place, never another exception.

Seeded (profile "ci" in tests/conftest.py): the same 5 500 cases on every run.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.robust.checks import interpret_checked
from tests.robust.strategies import example_programs, mutated, plausible_programs, token_programs


@settings(max_examples=2000)
@given(token_programs())
def test_token_streams(text: str) -> None:
    interpret_checked(text)


@settings(max_examples=1500)
@given(plausible_programs())
def test_plausible_programs(text: str) -> None:
    interpret_checked(text)


@pytest.fixture(scope="module")
def examples(linuxcnc_ncfiles: Path) -> list[tuple[str, str]]:
    programs = example_programs(linuxcnc_ncfiles)
    assert len(programs) > 100, "LinuxCNC's examples are incomplete"
    return programs


def test_mutated_examples(examples: list[tuple[str, str]]) -> None:
    @settings(max_examples=2000)
    @given(mutated(examples))
    def run(case: tuple[str, str]) -> None:
        name, text = case
        interpret_checked(text, Path(name).name)

    run()


@pytest.mark.parametrize(("strategy", "ok", "errors"), [(token_programs(), 2, 100), (plausible_programs(), 40, 40)],
                         ids=["tokens", "plausible"])
def test_outcomes_are_varied(strategy: st.SearchStrategy[str], ok: int, errors: int) -> None:
    """The generators reach both outcomes, so the properties above test something (of 200
    cases: recorded 3 % of token soups and 25 % of plausible programs are accepted)."""
    outcomes: dict[str, int] = {}

    @settings(max_examples=200)
    @given(strategy)
    def run(text: str) -> None:
        result = interpret_checked(text)
        outcomes[result] = outcomes.get(result, 0) + 1

    run()
    assert outcomes.get("ok", 0) >= ok, outcomes
    assert outcomes.get("NCError", 0) >= errors, outcomes


def test_text_and_file_agree(tmp_path: Path) -> None:
    """The same bytes interpreted as text and read from a file give the same outcome."""
    from contourfeed.errors import ContourfeedError
    from contourfeed.nc import interpret, interpret_file

    def outcome(read) -> str:  # noqa: ANN001
        try:
            return repr(read().items)
        except ContourfeedError as error:
            return error.format()

    @settings(max_examples=500)
    @given(st.one_of(token_programs(), plausible_programs()))
    def run(text: str) -> None:
        path = tmp_path / "same.ngc"
        path.write_bytes(text.encode("utf-8"))
        from_text = outcome(lambda: interpret(text, filename="same.ngc", max_loop_iterations=200))
        from_file = outcome(lambda: interpret_file(path, filename="same.ngc", max_loop_iterations=200))
        assert from_text == from_file

    run()
