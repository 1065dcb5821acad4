"""Acceptance 1 and 2 on a real Dask cluster: results identical to the serial optimisation, a
worker killed mid-batch, a batch interrupted and re-run."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.batch.conftest import Cluster, env, run_cli

pytestmark = pytest.mark.slow


def _rows(out: Path) -> dict[str, dict[str, str]]:
    with open(out / "results.csv", newline="") as stream:
        return {Path(r["program"]).name: r for r in csv.DictReader(stream)}


def _serial_duration(program: str) -> float:
    """The serial optimisation of one program, as ``optimize -o`` does it, placed like ``--fit``."""
    from contourfeed import load_machine
    from contourfeed.batch import pipeline

    machine = load_machine("hexaglide")
    placed, origin, _ = pipeline.fit_program(pipeline.read_program(program, filename=program, frontend="builtin"),
                                             machine.working_volume)
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        emitted = pipeline.optimize_and_emit(placed, Path(folder) / "out.ngc", machine, origin=origin)
    return emitted.result.duration


def test_scheduler_results_equal_serial(cluster: Cluster, examples: list[str], tmp_path: Path) -> None:
    out = tmp_path / "batch"
    done = run_cli("batch", *examples, "--machine", "hexaglide", "--fit", "--methods", "none",
                   "--scheduler", cluster.address, "--out", str(out))
    assert done.returncode == 0, done.stderr
    rows = _rows(out)
    assert len(rows) == len(examples)
    for program in examples:
        row = rows[Path(program).name]
        assert row["status"] == "ok" and row["verification"] == "ok", row
        serial = _serial_duration(program)
        assert abs(float(row["duration_s"]) - serial) <= 1e-9, (program, row["duration_s"], serial)
        stem = Path(program).stem
        assert (out / f"{stem}_cf.ngc").read_text().count("(CFPOLY") > 0
        report = json.loads((out / f"{stem}.json").read_text())
        assert report["duration_s"] == pytest.approx(float(row["duration_s"]), abs=1e-12)
    assert "done 3, failed 0" in done.stderr  # the progress counts
    assert (out / "summary.html").is_file()


def _popen_batch(examples: list[str], out: Path, address: str, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "contourfeed", "batch", *examples, "--machine", "hexaglide",
                             "--fit", "--scheduler", address, "--out", str(out), *extra], env=env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_line(process: subprocess.Popen, text: str, timeout: float = 300) -> list[str]:
    lines = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = process.stderr.readline()
        if not line and process.poll() is not None:
            break
        lines.append(line)
        if text in line:
            return lines
    raise AssertionError(f"no {text!r} in {lines}")


def test_worker_killed_mid_batch(cluster: Cluster, examples: list[str], tmp_path: Path) -> None:
    out = tmp_path / "killed"
    batch = _popen_batch(examples, out, cluster.address, "--methods", "conventional_tool")
    try:
        _wait_for_line(batch, "[1/3]")  # tasks are running on both workers
        victim = cluster.workers[0]
        os.kill(victim.pid, signal.SIGKILL)  # by its process id
        victim.wait(timeout=30)
        _, err = batch.communicate(timeout=600)
    finally:
        if batch.poll() is None:
            batch.kill()
            batch.communicate()
    cluster.add_worker()  # back to two workers for the next test
    assert batch.returncode == 0, err
    rows = _rows(out)
    assert sorted(rows) == sorted(Path(p).name for p in examples)
    assert all(r["status"] == "ok" for r in rows.values()), rows
    assert all(float(r["speedup_conventional_tool"]) > 1.0 for r in rows.values())


def test_interrupted_batch_recomputes_only_the_missing(cluster: Cluster, examples: list[str], tmp_path: Path) -> None:
    cluster.wait_for_workers(2)
    out = tmp_path / "interrupted"
    batch = _popen_batch(examples, out, cluster.address, "--methods", "none")
    try:
        _wait_for_line(batch, "[1/3]")
        os.kill(batch.pid, signal.SIGKILL)  # the client dies mid-batch
        batch.communicate(timeout=30)
    finally:
        if batch.poll() is None:
            batch.kill()
            batch.communicate()
    # only complete files: every report present parses, no temporary file is left
    reports = sorted(out.glob("*.json"))
    assert 1 <= len(reports) < 3
    finished = {p.stem for p in reports}
    for report in reports:
        assert json.loads(report.read_text())["batch"]["key"]
        assert (out / f"{report.stem}_cf.ngc").is_file()
    for output in out.glob("*_cf.ngc"):  # an output without its report is complete too
        assert output.read_text().rstrip().endswith("M2"), output
    before = {p.name: p.stat().st_mtime_ns for p in reports}
    done = run_cli("batch", *examples, "--machine", "hexaglide", "--fit", "--methods", "none",
                   "--scheduler", cluster.address, "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert f"{3 - len(finished)} computed, {len(finished)} up to date" in done.stdout
    for name, stamp in before.items():
        assert (out / name).stat().st_mtime_ns == stamp  # not recomputed
    assert len(_rows(out)) == 3
    assert not list(out.glob(".*.tmp"))  # a killed run's temporaries are cleared


def test_key_changes_with_program_machine_and_options(examples: list[str]) -> None:
    from dataclasses import replace

    from contourfeed.batch.jobs import Options, job_key
    from contourfeed.batch.run import machine_design

    design = machine_design("hexaglide")
    text = Path(examples[0]).read_bytes()
    key = job_key(text, design, Options())
    assert key == job_key(text, machine_design("hexaglide"), Options())  # deterministic
    assert key != job_key(text + b"\n", design, Options())
    assert key != job_key(text, replace(design, text=design.text.replace("1500.0", "1501.0")), Options())
    assert key != job_key(text, design, Options(grid_spacing=1.5e-3))
    assert key != job_key(text, design, Options(methods=()))
