"""``optimize -o --report``: the output stages' times in the report's timing."""

from __future__ import annotations

import json
from pathlib import Path

from contourfeed.cli import main

PROGRAM = "G21 G90 G64 P0.01 F3000\nG1 X20 Y0\nG1 X20 Y20\nG1 X0 Y20\nM2\n"


def test_report_timing_has_the_output_stages(tmp_path: Path) -> None:
    program = tmp_path / "part.ngc"
    program.write_text(PROGRAM)
    report = tmp_path / "r.json"
    assert main(["optimize", "-q", str(program), "-o", str(tmp_path / "out.ngc"), "--report", str(report)]) == 0
    timing = json.loads(report.read_text())["timing"]
    assert {"total_s", "solve_s", "fit_s", "write_s", "verify_s"} <= set(timing)
    assert all(timing[k] >= 0 for k in ("fit_s", "write_s", "verify_s"))



def _raster(passes: int = 4, points: int = 40) -> str:
    lines = ["G21 G90 G64 P0.01", "G0 X-20 Y-5 Z2", "G1 Z-1 F3000"]
    for k in range(passes):
        xs = [-20 + 0.4 * i for i in range(points)]
        for x in xs[::-1] if k % 2 else xs:
            lines.append(f"G1 X{x:.3f} Y{-5 + 0.3 * k:.3f} Z{-1 - 0.05 * ((x * 7) % 3):.4f} F6000")
    return "\n".join(lines + ["G0 Z2", "M2"]) + "\n"


def test_jobs_change_nothing_in_the_output(tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    """``--jobs``: the fit's chunks on 1 or 2 processes, the output file the same byte for byte
    (chunks made small so that this program has several)."""
    from contourfeed.output.fit import _Fitter

    monkeypatch.setattr(_Fitter, "CHUNK_INTERVALS", 60)
    program = tmp_path / "raster.ngc"
    program.write_text(_raster())
    outputs = []
    for jobs in ("1", "2"):
        out = tmp_path / f"out{jobs}.ngc"
        assert main(["optimize", "-q", str(program), "-o", str(out), "--jobs", jobs]) == 0
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]
    assert b"verification: ok" in outputs[0]


def test_writer_on_both_cores_writes_the_same_text(tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    """The writer's chord search and chord text in worker processes (chunks made small so that
    this program has many): the output the same byte for byte with 1 and 2 jobs, and the same
    as with the default chunk sizes (each chord is a function of its own piece alone)."""
    from contourfeed.output import chords, writer

    program = tmp_path / "raster.ngc"
    program.write_text(_raster())

    def output(name: str, jobs: str) -> bytes:
        out = tmp_path / f"{name}.ngc"
        assert main(["optimize", "-q", str(program), "-o", str(out), "--jobs", jobs]) == 0
        return out.read_bytes()

    default = output("default", "1")
    monkeypatch.setattr(chords, "CHUNK_PIECES", 4)
    monkeypatch.setattr(chords, "MIN_FORK_CHUNKS", 2)
    monkeypatch.setattr(writer, "TEXT_CHUNK", 16)
    forked = []
    real_fork_map = writer.fork_map

    def counting(function, count, jobs):  # noqa: ANN001, ANN202
        forked.append((count, jobs))
        return real_fork_map(function, count, jobs)

    monkeypatch.setattr(writer, "fork_map", counting)
    serial = output("serial", "1")
    parallel = output("parallel", "2")
    assert forked[-1][0] > 2 and forked[-1][1] == 2  # the last run formatted its chords in chunks on 2 jobs
    assert serial == default
    assert parallel == default
    assert default.count(b"(CFBLEND") > 100


def test_jobs_must_be_positive(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    program = tmp_path / "part.ngc"
    program.write_text(PROGRAM)
    assert main(["optimize", "-q", str(program), "-o", str(tmp_path / "out.ngc"), "--jobs", "0"]) == 2
    assert "--jobs 0: must be at least 1" in capsys.readouterr().err
    assert not (tmp_path / "out.ngc").exists()
