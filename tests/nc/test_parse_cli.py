"""``contourfeed parse``: the JSON contract, the table, the rs274 front end, the help."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

PROGRAM = "G21 G90 G17\nG0 X1 Y0 Z2\nG1 Z0 F200\nG3 X0 Y1 I-1 J0\nG2 X1 Y0 Z-1 R1\nG1 A45 F300\nM2\n"
KEYS = ["line", "kind", "start", "end", "feed", "units"]
ARC_KEYS = KEYS + ["center", "normal", "turns"]


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    return subprocess.run(
        [sys.executable, "-m", "contourfeed", "parse", *args],
        capture_output=True, text=True, env=env, cwd=cwd, check=False, timeout=120,
    )


def test_json_contract(tmp_path: Path) -> None:
    (tmp_path / "p.ngc").write_text(PROGRAM)
    done = run_cli("p.ngc", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    records = [json.loads(line) for line in done.stdout.splitlines()]
    assert [r["kind"] for r in records] == ["rapid", "line", "arc", "arc", "line"]
    for record in records:
        assert list(record) == (ARC_KEYS if record["kind"] == "arc" else KEYS)
        assert record["units"] == "mm"
    rapid, plunge, ccw, cw, rotary = records
    assert rapid == {"line": 2, "kind": "rapid", "start": [0.0] * 6, "end": [1.0, 0.0, 2.0, 0.0, 0.0, 0.0],
                     "feed": None, "units": "mm"}
    assert plunge["feed"] == 200.0 and plunge["line"] == 3
    assert ccw["center"] == [0.0, 0.0, 0.0] and ccw["normal"] == [0.0, 0.0, 1.0] and ccw["turns"] == 0
    assert cw["normal"] == [0.0, 0.0, -1.0]
    assert cw["center"] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)  # R1 from (0,1) to (1,0), clockwise
    assert cw["end"][2] == -1.0  # helical
    assert rotary["end"][3] == 45.0 and rotary["feed"] == 300.0


def test_table_output(tmp_path: Path) -> None:
    (tmp_path / "p.ngc").write_text(PROGRAM)
    done = run_cli("p.ngc", cwd=tmp_path)
    assert done.returncode == 0
    assert done.stdout.splitlines()[-1] == "5 motions"
    assert "arc" in done.stdout and "normal" in done.stdout


@pytest.mark.rs274
def test_rs274_frontend_gives_the_same_records(tmp_path: Path, rs274: str) -> None:
    (tmp_path / "p.ngc").write_text(PROGRAM)
    ours = [json.loads(line) for line in run_cli("p.ngc", "--json", cwd=tmp_path).stdout.splitlines()]
    done = run_cli("p.ngc", "--json", "--frontend", "rs274", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    theirs = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(ours) == len(theirs)
    for a, b in zip(ours, theirs, strict=True):
        assert a["line"] == b["line"] and a["kind"] == b["kind"] and list(a) == list(b)
        for key in ("start", "end", "center"):
            if key in a:
                assert a[key] == pytest.approx(b[key], abs=1e-4)


@pytest.mark.rs274
def test_rs274_frontend_error_names_the_line(tmp_path: Path, rs274: str) -> None:
    (tmp_path / "bad.ngc").write_text("G0 X0\nG0 X1\nG2 X2 Y2 R0.1 F10\nM2\n")
    done = run_cli("bad.ngc", "--frontend", "rs274", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip() == "bad.ngc:3:1: error: rs274: Arc radius too small to reach end point"


def test_rs274_missing_is_a_configuration_error(tmp_path: Path) -> None:
    (tmp_path / "p.ngc").write_text(PROGRAM)
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"), PATH=str(tmp_path))
    done = subprocess.run(
        [sys.executable, "-m", "contourfeed", "parse", "p.ngc", "--frontend", "rs274"],
        capture_output=True, text=True, env=env, cwd=tmp_path, check=False, timeout=120,
    )
    assert done.returncode == 2
    assert "rs274 was not found" in done.stderr and "Traceback" not in done.stderr


def test_missing_file(tmp_path: Path) -> None:
    done = run_cli("nowhere.ngc", cwd=tmp_path)
    assert done.returncode == 2
    assert "no such file" in done.stderr


def test_help_ends_with_example(tmp_path: Path) -> None:
    done = run_cli("--help", cwd=tmp_path)
    assert done.returncode == 0
    assert done.stdout.strip().splitlines()[-1].strip().startswith("Example:")
