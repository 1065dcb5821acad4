"""Outputs across the command line: the input is never modified, nothing is overwritten without
--force, an output that fails verification is written only with --force (and says so), writes
are atomic (no partial or temporary file is ever left), and every write goes through
contourfeed.files."""

from __future__ import annotations

import dataclasses
import errno
import os
import re
from pathlib import Path

import pytest

import contourfeed.output.emit
import contourfeed.files
from contourfeed.cli import main
from tests.conftest import REPO

PROGRAM = "G21 G90 G64 P0.01 F3000\nG1 X20 Y0\nG1 X20 Y20\nG1 X0 Y20\nM2\n"


@pytest.fixture
def program(tmp_path: Path) -> Path:
    path = tmp_path / "part.ngc"
    path.write_text(PROGRAM)
    return path


def snapshot(path: Path) -> tuple[bytes, int, int]:
    info = path.stat()
    return path.read_bytes(), info.st_mtime_ns, info.st_ino


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def optimize(*args: str) -> int:
    return main(["optimize", "-q", *args])


def test_the_input_is_never_modified(program: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = snapshot(program)
    assert optimize(str(program), "-o", str(tmp_path / "out.ngc"), "--report", str(tmp_path / "r.json")) == 0
    assert optimize(str(program), "-o", str(tmp_path / "seg.ngc"), "--format", "segments") == 0
    # the input named as output, by itself, by another spelling, through a symbolic link: refused
    link = tmp_path / "link.ngc"
    link.symlink_to(program)
    for target in (program, tmp_path / "." / "part.ngc", link):
        assert optimize(str(program), "-o", str(target), "--force") == 2
        assert "refusing to overwrite the input file" in capsys.readouterr().err
    assert optimize(str(program), "--report", str(program), "--force") == 2
    # a hard link is another name of the same file: the atomic rename replaces the name, not the file
    hard = tmp_path / "hard.ngc"
    os.link(program, hard)
    assert optimize(str(program), "-o", str(hard), "--force") == 0
    assert snapshot(program) == before
    assert hard.read_text().startswith("(contourfeed:")


def test_nothing_is_overwritten_without_force(program: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, report = tmp_path / "out.ngc", tmp_path / "r.json"
    out.write_text("keep me\n")
    report.write_text("{}\n")
    assert optimize(str(program), "-o", str(out)) == 2
    assert capsys.readouterr().err == f"error: {out}: file exists (use --force to replace it)\n"
    assert optimize(str(program), "-o", str(tmp_path / "new.ngc"), "--report", str(report)) == 2
    assert out.read_text() == "keep me\n" and report.read_text() == "{}\n"
    assert not (tmp_path / "new.ngc").exists()  # refused before any work, nothing half-done
    assert optimize(str(program), "-o", str(out), "--report", str(report), "--force") == 0
    assert out.read_text().startswith("(contourfeed:") and report.read_text().startswith("{\n")


@pytest.fixture
def failing_verification(monkeypatch: pytest.MonkeyPatch) -> None:
    """The real verification, with the force peak raised to 5 % over its limit."""
    real = contourfeed.output.emit.verify_program

    def failing(*args: object, **kwargs: object):  # noqa: ANN202
        verification = real(*args, **kwargs)
        peaks = dict(verification.peaks)
        peaks["actuator_force"] = dataclasses.replace(peaks["actuator_force"], value=1.05)
        return dataclasses.replace(verification, peaks=peaks)

    monkeypatch.setattr(contourfeed.output.emit, "verify_program", failing)


@pytest.mark.usefixtures("failing_verification")
@pytest.mark.parametrize("fmt", ["annotated", "segments", "setpoints"])
def test_a_failing_output_is_written_only_with_force(
    fmt: str, program: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / ("out.csv" if fmt == "setpoints" else "out.ngc")
    files = listing(tmp_path)
    assert optimize(str(program), "-o", str(out), "--format", fmt) == 2
    err = capsys.readouterr().err
    assert re.fullmatch(rf"error: {re.escape(str(out))}: not written, the output fails verification: "
                        r"utilisation 1\.050000 > 1\.001 at line \d+ \(use --force to write it anyway\)\n", err), err
    assert listing(tmp_path) == files  # no output, no companion, no temporary file
    assert optimize(str(program), "-o", str(out), "--format", fmt, "--force") == 0
    head = "".join(out.read_text().splitlines(keepends=True)[:6])
    assert "FAILED" in head and "do not run" in head, head


def test_a_write_that_fails_leaves_nothing_and_is_an_anticipated_error(
    program: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    def full_disk(source: str, target: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(contourfeed.files.os, "replace", full_disk)
    files = listing(tmp_path)
    out = tmp_path / "out.ngc"
    assert optimize(str(program), "-o", str(out)) == 2
    assert capsys.readouterr().err == f"error: {out}: cannot write: No space left on device\n"
    assert listing(tmp_path) == files


def test_an_unwritable_folder_is_an_anticipated_error(
    program: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    def read_only(*args: object, **kwargs: object) -> None:
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr(contourfeed.files.tempfile, "mkstemp", read_only)
    assert optimize(str(program), "--report", str(tmp_path / "r.json")) == 2
    assert capsys.readouterr().err == f"error: {tmp_path / 'r.json'}: cannot write: Permission denied\n"


#: Writing calls that bypass contourfeed.files (a partial file on a crash, no --force check).
DIRECT_WRITE = re.compile(r"""(?<!\w)open\([^)]*["'](?:w|a|x)b?\+?["']|\.write_text\(|\.write_bytes\(|"""
                          r"""savefig\((?!stream|buffer)|np\.save(?:z|z_compressed|txt)?\(\s*(?!stream|buffer)""")
#: (file, reason) of the writes that are allowed: the helpers themselves, a private temporary folder.
ALLOWED = {"files.py": "the atomic writer", "rs274_frontend.py": "numbered copy in a TemporaryDirectory",
           "jobs.py": "a worker's copy of the program in its TemporaryDirectory"}


def test_every_write_goes_through_outputs() -> None:
    offenders = []
    for path in sorted((REPO / "src" / "contourfeed").rglob("*.py")):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if DIRECT_WRITE.search(line) and path.name not in ALLOWED and not line.lstrip().startswith("#"):
                offenders.append(f"{path.relative_to(REPO)}:{number}: {line.strip()}")
    assert offenders == []
