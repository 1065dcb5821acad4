"""``batch`` and ``sweep``: many programs on one machine, or on every design of a sweep.

Both build the jobs, skip those whose outputs are up to date (:mod:`contourfeed.batch.store`),
run the rest on Dask (:mod:`contourfeed.batch.engine`), save each outcome as it arrives and
rewrite ``results.csv`` after every job (so an interrupted batch leaves the rows it finished),
then write the summary page with its figures (:mod:`contourfeed.batch.summary`).
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from contourfeed.machines.definition import load_machine
from contourfeed.batch import engine, store
from contourfeed.batch.jobs import Design, Job, Options, Outcome, job_key
from contourfeed.batch.progress import Progress
from contourfeed.errors import ConfigurationError


@dataclass
class BatchResult:
    """The rows (in the order of the programs, designs outer), what was recomputed, the files.

    Attributes
    ----------
    rows : list of dict
    computed : list of str
        Names of the jobs computed in this run (the others were up to date).
    files : list of Path
        results.csv (and .parquet), summary.html, figures.
    wall_s : float
    """

    rows: list[dict[str, Any]]
    computed: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def all_ok(self) -> bool:
        return all(row.get("status") == "ok" for row in self.rows)


def _names(programs: Sequence[str]) -> list[str]:
    """Output stems: the file's stem, plus a short hash of the path where two stems collide."""
    stems = [Path(p).stem for p in programs]
    return [stem if stems.count(stem) == 1 else f"{stem}-{hashlib.sha256(p.encode()).hexdigest()[:6]}"
            for stem, p in zip(stems, programs)]


def _read(programs: Sequence[str]) -> list[bytes]:
    from contourfeed.errors import NCError, SourceLocation

    texts = []
    for program in programs:
        path = Path(program)
        if not path.is_file():
            raise ConfigurationError(f"PROGRAM {program!r}: no such file")
        data = path.read_bytes()
        if not data:
            raise NCError("empty program (no blocks, no program end)", location=SourceLocation(program, 1, 1))
        texts.append(data)
    if len({Path(p).resolve() for p in programs}) != len(programs):
        raise ConfigurationError("PROGRAM: a program is given twice")
    return texts


def build_jobs(programs: Sequence[str], designs: Sequence[Design], options: Options) -> list[Job]:
    """Every program on every design (designs outer)."""
    texts = _read(programs)
    names = _names(programs)
    return [Job(name=name, program=program, text=text, design=design, options=options,
                key=job_key(text, design, options))
            for design in designs for name, program, text in zip(names, programs, texts)]


def machine_design(machine: str) -> Design:
    """The single design of a batch: a built-in machine or a definition file."""
    from contourfeed.batch import pipeline

    loaded = load_machine(machine)
    try:
        _, text = pipeline.machine_text(machine)
    except OSError as error:
        raise ConfigurationError(f"--machine {machine!r}: {error}") from None
    return Design(name="", machine=loaded, text=text)


def execute(jobs: list[Job], out: Path, *, workers: int | None = None, scheduler: str | None = None,
            progress: bool = True, keys: tuple[str, ...] = (), unit: str = "program",
            serial: bool = False) -> BatchResult:
    """Run the jobs that are not up to date and save every outcome into ``out``.

    Parameters
    ----------
    jobs : list of Job
    out : Path
        The batch's folder (created).
    workers, scheduler
        See :func:`contourfeed.batch.engine.connect`.
    progress : bool
        Show progress on stderr.
    keys : tuple of str
        Varied keys (sweep), as table columns after the design.
    serial : bool
        Run in this process, without Dask (the reference of tests and benchmarks).
    """
    started = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    store.remove_stale_temporaries(out)
    rows: dict[int, dict[str, Any]] = {}
    index = {id(job): i for i, job in enumerate(jobs)}
    bar = Progress(len(jobs), unit=unit, enabled=progress)
    todo = []
    for i, job in enumerate(jobs):
        row = store.cached_row(out, job)
        if row is None:
            todo.append(job)
        else:
            rows[i] = row
            bar.finished(_label(job), row.get("status", "?"), cached=True)
    computed: list[str] = []

    def done(job: Job, outcome: Outcome) -> None:
        store.save(out, job, outcome)
        rows[index[id(job)]] = outcome.row
        computed.append(job.name if not job.design.name else f"{job.design.name}/{job.name}")
        store.write_results(out, [rows[i] for i in sorted(rows)], keys)
        detail = (f"{outcome.row['duration_s']:.4f} s" if outcome.row.get("status") == "ok"
                  else str(outcome.row.get("error", ""))[:200])
        bar.finished(_label(job), outcome.row.get("status", "?"), detail)

    try:
        if todo and serial:
            engine.run_serial(todo, done)
        elif todo:
            with engine.connect(scheduler, workers) as client:
                bar.set_running(min(len(todo), sum(client.nthreads().values())))
                engine.run_jobs(client, todo, done, tick=bar.set_running)
    finally:
        bar.close()
    ordered = [rows[i] for i in sorted(rows)]
    files = store.write_results(out, ordered, keys)
    return BatchResult(rows=ordered, computed=computed, files=files, wall_s=time.perf_counter() - started)


def _label(job: Job) -> str:
    return f"{job.design.name}/{job.name}" if job.design.name else job.name


def run_batch(programs: Sequence[str], machine: str, out: str | Path, options: Options | None = None, *,
              workers: int | None = None, scheduler: str | None = None, progress: bool = True,
              summary: bool = True, serial: bool = False) -> BatchResult:
    """Optimise every program on ``machine``: outputs, reports, ``results.csv``, ``summary.html``.

    Parameters
    ----------
    programs : sequence of str
        NC files.
    machine : str
        Built-in machine or definition file.
    out : path-like
        The batch's folder.
    options : Options, optional
        Default :class:`Options` () (annotated outputs, conventional_tool and its tuned box).
    workers, scheduler, progress, serial
        See :func:`execute`.
    summary : bool
        Write ``summary.html`` and the figures.

    Returns
    -------
    BatchResult
    """
    folder = Path(out)
    options = Options() if options is None else options
    jobs = build_jobs(programs, [machine_design(machine)], options)
    result = execute(jobs, folder, workers=workers, scheduler=scheduler, progress=progress, serial=serial)
    if summary:
        from contourfeed.batch.summary import write_batch_summary

        result.files += write_batch_summary(folder, result.rows, machine, options)
    return result


def run_sweep(programs: Sequence[str], machine: str, varied: list[tuple[str, tuple[float, ...]]],
              out: str | Path, options: Options | None = None, *,
              workers: int | None = None, scheduler: str | None = None, progress: bool = True,
              summary: bool = True, serial: bool = False) -> BatchResult:
    """Every program on every design of the Cartesian product of ``varied``.

    Parameters
    ----------
    varied : list of (key, values)
        Dotted keys of the machine definition and their values
        (:func:`contourfeed.batch.designs.parse_vary`).
    programs, machine, out, options, workers, scheduler, progress, summary, serial
        As for :func:`run_batch`; by default no output program and no conventional method (the
        table holds each design's cycle times).
    """
    from contourfeed.batch.designs import make_designs

    if not varied:
        raise ConfigurationError("sweep: give at least one --vary KEY=LIST")
    options = Options(fmt=None, methods=()) if options is None else options
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    designs = make_designs(machine, varied, folder / "designs")
    keys = tuple(k for k, _ in varied)
    jobs = build_jobs(programs, designs, options)
    result = execute(jobs, folder, workers=workers, scheduler=scheduler, progress=progress, keys=keys,
                     unit="run", serial=serial)
    if summary:
        from contourfeed.batch.summary import write_sweep_summary

        result.files += write_sweep_summary(folder, result.rows, machine, keys, [Path(p).name for p in programs])
    return result
