"""Every subcommand explains itself with an example."""

from __future__ import annotations

import subprocess
import sys

import pytest

from contourfeed.cli import COMMANDS, main


def test_top_level_help_has_example(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "Example:" in out


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_subcommand_help_has_example(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([name, "--help"]) == 0
    out = capsys.readouterr().out
    assert "Example" in out, f"`contourfeed {name} --help` shows no example"


def test_module_entry_point_runs() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "contourfeed", "--version"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0
    assert "contourfeed" in done.stdout
