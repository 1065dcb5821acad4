"""Outputs appear whole or not at all, and never replace a file without force."""

from __future__ import annotations

from pathlib import Path

import pytest

from contourfeed.errors import OutputError
from contourfeed.files import atomic_open, check_writable, write_text


def test_write_creates_file_with_content(tmp_path: Path) -> None:
    target = tmp_path / "out.ngc"
    write_text(target, "G0 X1\n")
    assert target.read_text() == "G0 X1\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.ngc"]


def test_existing_file_is_kept_without_force(tmp_path: Path) -> None:
    target = tmp_path / "out.ngc"
    target.write_text("original")
    with pytest.raises(OutputError, match="use --force"):
        write_text(target, "new")
    assert target.read_text() == "original"
    write_text(target, "new", force=True)
    assert target.read_text() == "new"


def test_error_while_writing_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out.ngc"
    with pytest.raises(RuntimeError):
        with atomic_open(target) as stream:
            stream.write("partial")
            raise RuntimeError("failed half-way")
    assert list(tmp_path.iterdir()) == []


def test_input_is_never_overwritten(tmp_path: Path) -> None:
    source = tmp_path / "in.ngc"
    source.write_text("G0 X0\n")
    with pytest.raises(OutputError, match="input file"):
        check_writable(source, force=True, inputs=(source,))


def test_missing_folder_is_reported(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="does not exist"):
        check_writable(tmp_path / "missing" / "out.ngc")


def test_output_gets_the_mode_of_a_plain_open(tmp_path: Path) -> None:
    import os

    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    atomic = write_text(tmp_path / "atomic.txt", "x")
    assert os.stat(atomic).st_mode & 0o777 == os.stat(plain).st_mode & 0o777
