"""A batch starts its costliest jobs first: estimated on the workers by the program's motions,
not by its text (a loop is short text and many motions)."""

from __future__ import annotations

from pathlib import Path

from contourfeed.batch import Options, engine
from contourfeed.batch.jobs import estimate_cost
from contourfeed.batch.run import build_jobs, machine_design

#: name -> (program text, its motions): the text lengths are in the opposite order.
PROGRAMS = {
    "loop.ngc": ("G21 G90 G0 X0 Y0 Z0\nG91\no100 repeat [24]\nG1 X0.5 F1200\no100 endrepeat\nG90\nM2\n", 25),
    "plain.ngc": ("G21 G90 G0 X0 Y0 Z0\n" + "".join(f"G1 X{i} Y{i % 2} F1500\n" for i in range(1, 9)) + "M2\n", 9),
    "comments.ngc": ("G21 G90 G0 X0 Y0 Z0\n" + "(a long comment that makes this text the longest)\n" * 40
                     + "G1 X3 F1000\nG1 Y3\nM2\n", 3),
}


def _jobs(tmp_path: Path) -> list:
    paths = []
    for name, (text, _) in PROGRAMS.items():
        path = tmp_path / name
        path.write_text(text)
        paths.append(str(path))
    return build_jobs(paths, [machine_design("hexaglide")], Options(fit=True, fmt=None, methods=()))


def test_estimate_is_the_motions(tmp_path: Path) -> None:
    jobs = _jobs(tmp_path)
    assert [estimate_cost(job) for job in jobs] == [motions for _, motions in PROGRAMS.values()]
    (tmp_path / "bad.ngc").write_text("G1 X1 Q\nM2\n")
    bad = build_jobs([str(tmp_path / "bad.ngc")], [machine_design("hexaglide")], Options())[0]
    assert estimate_cost(bad) == 0


def test_one_worker_runs_the_costliest_first(tmp_path: Path) -> None:
    jobs = _jobs(tmp_path)
    finished: list[str] = []
    with engine.connect(workers=1) as client:
        engine.run_jobs(client, jobs, lambda job, outcome: finished.append(Path(job.program).name))
    assert finished == ["loop.ngc", "plain.ngc", "comments.ngc"]
