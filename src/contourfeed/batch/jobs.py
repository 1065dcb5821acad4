"""One unit of work of a batch or sweep: a program on a machine design, run on a Dask worker.

A :class:`Job` carries everything a worker needs (the program's text, the machine object, the
options in SI units), so a worker needs contourfeed installed but no access to the client's
files. :func:`run_job` never raises for a bad program or an unreachable design: the outcome is
a row with ``status`` ``ok``, ``infeasible`` or ``error`` and the ``file:line:col: error: ...``
text; the output files come back as bytes and the client writes them (atomically).
"""

from __future__ import annotations

import hashlib
import json
import math
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from contourfeed.batch import pipeline
from contourfeed.errors import ContourfeedError, InfeasibleError
from contourfeed.parallel.forking import in_process

#: Row columns every batch and sweep table has, in order (method columns and varied keys follow).
BASE_COLUMNS = ("program", "design", "status", "duration_s", "feed_duration_s", "verification",
                "max_utilization", "grid_points", "error", "warning", "wall_s")


@dataclass(frozen=True)
class Options:
    """The optimisation options of a batch (SI units), the same for every program.

    Attributes
    ----------
    origin : tuple of 3 float or None
        Machine coordinates (m) of program zero; None: the working-volume centre.
    fit : bool
        Place each program into the working volume (bounding-box centre to the volume centre,
        scaled down uniformly if larger; :func:`contourfeed.planning.placement.fit_program`).
    corner_feed, blend_tolerance : float or None
        m/s and m, as for :func:`contourfeed.planning.optimize.optimize_program`.
    exact_stop, blend_rapids : bool
    grid_spacing : float
        m.
    max_grid_points : int or None
    frontend : str
        ``builtin``, ``rs274`` or ``auto``.
    fmt : str or None
        Output format (``annotated``, ``segments``, ``setpoints``); None: no output program
        (a sweep), only the optimisation.
    period : float
        Servo period of the verification and the comparison (s).
    methods : tuple of str
        Conventional methods of :mod:`contourfeed.comparison` to run besides the model-based one.
    """

    origin: tuple[float, float, float] | None = None
    fit: bool = False
    corner_feed: float | None = None
    blend_tolerance: float | None = None
    exact_stop: bool = False
    blend_rapids: bool = False
    grid_spacing: float = 2e-3
    max_grid_points: int | None = None
    frontend: str = "builtin"
    fmt: str | None = "annotated"
    period: float = 1e-3
    methods: tuple[str, ...] = ("conventional_tool", "conventional_tool_tuned")

    def to_json_dict(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class Design:
    """A machine design: the machine object, its definition text and the varied values.

    Attributes
    ----------
    name : str
        ``""`` for a batch's single machine, ``d00``, ``d01``, ... in a sweep.
    machine : object or None
        The loaded machine (None when the definition is invalid: ``error`` says why).
    text : str
        The TOML definition (hashed into every job's key).
    values : dict
        Varied key -> value.
    error : str
        The definition's error, if any.
    """

    name: str
    machine: Any
    text: str
    values: dict[str, float] = field(default_factory=dict)
    error: str = ""


@dataclass(frozen=True)
class Job:
    """A program on a design.

    Attributes
    ----------
    name : str
        Unique output stem within the batch.
    program : str
        The program's path as the user gave it (named in messages).
    text : bytes
        The program's content.
    design : Design
    options : Options
    key : str
        Hash of the program, the machine definition, the options and the contourfeed version.
    """

    name: str
    program: str
    text: bytes
    design: Design
    options: Options
    key: str


@dataclass(frozen=True)
class Outcome:
    """What a worker sends back: the row, the report and the output files (name -> bytes)."""

    row: dict[str, Any]
    report: dict[str, Any]
    files: dict[str, bytes]
    cacheable: bool = True


def job_key(text: bytes, design: Design, options: Options) -> str:
    """sha256 of the program, the machine definition, the options and the version."""
    from contourfeed import __version__

    document = {"program": hashlib.sha256(text).hexdigest(),
                "machine": hashlib.sha256(design.text.encode()).hexdigest(),
                "options": options.to_json_dict(), "contourfeed": __version__}
    return hashlib.sha256(json.dumps(document, sort_keys=True).encode()).hexdigest()


def _finite(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _program_path(job: Job, folder: Path) -> Path:
    """The program as a file on this worker: the user's own file where it is there unchanged
    (so that subroutine files next to it are found), else a copy of the shipped text."""
    own = Path(job.program)
    try:
        if own.is_file() and own.read_bytes() == job.text:
            return own
    except OSError:
        pass
    copy = folder / (own.name or "program.ngc")
    copy.write_bytes(job.text)
    return copy


def run_job(job: Job, limits: Any = None) -> Outcome:
    """Optimise (and emit, verify, compare) one program on one design; never raises.

    Parameters
    ----------
    job : Job
    limits : ConventionalLimits or None
        The design's conventional constant limits (derived once per design), if methods need them.

    Returns
    -------
    Outcome
    """
    started = time.perf_counter()
    row: dict[str, Any] = {"program": job.program, "design": job.design.name, **job.design.values}
    report: dict[str, Any] = {}
    files: dict[str, bytes] = {}
    cacheable = True
    try:
        if job.design.error:
            raise _DesignError(job.design.error)
        if limits is not None and limits.error:
            raise _DesignError(limits.error)
        with in_process():  # one program per worker: the batch uses the cores
            row, report, files = _run(job, limits, row)
    except InfeasibleError as error:
        row.update(status="infeasible", error=_untemporary(error.format()))
    except _DesignError as error:
        row.update(status="error", error=str(error))
    except ContourfeedError as error:
        row.update(status="error", error=_untemporary(error.format()))
    except Exception as error:  # noqa: BLE001 - one program's bug never stops the others
        row.update(status="error", error=f"{job.program}: internal error ({type(error).__name__}: {error}); "
                                         "this is a bug, please report it")
        report["traceback"] = traceback.format_exc()
        cacheable = False
    row["wall_s"] = time.perf_counter() - started
    return Outcome(row=row, report=report, files=files, cacheable=cacheable)


def estimate_cost(job: Job) -> int:
    """A cheap estimate of the job's cost for ordering a batch: the number of motions of its
    program (interpreted as the job will interpret it; the optimisation grows with them).
    0 for a program that cannot be read (its job ends at once with that error)."""
    try:
        with tempfile.TemporaryDirectory(prefix="contourfeed-batch-") as temporary:
            program = pipeline.read_program(_program_path(job, Path(temporary)), filename=job.program,
                                            frontend=job.options.frontend)
            return len(program.motions)
    except Exception:  # noqa: BLE001 - the job itself reports the error
        return 0


def _untemporary(text: str) -> str:
    """A message that names the worker's temporary output by its name in the batch's folder."""
    import re

    return re.sub(r"\S*contourfeed-batch-[^/\s]+/out/", "", text)


class _DesignError(Exception):
    """A design whose definition (or conventional limits) failed: its message, already formatted."""


def _run(job: Job, limits: Any, row: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any], dict[str, bytes]]:
    o = job.options
    machine = job.design.machine
    with tempfile.TemporaryDirectory(prefix="contourfeed-batch-") as temporary:
        folder = Path(temporary)
        program = pipeline.read_program(_program_path(job, folder), filename=job.program, frontend=o.frontend)
        origin = o.origin
        scale = 1.0
        if o.fit:
            program, origin, scale = pipeline.fit_program(program, machine.working_volume)
        keywords = {"origin": origin, "corner_feed": o.corner_feed, "blend_tolerance": o.blend_tolerance,
                    "exact_stop": o.exact_stop, "blend_rapids": o.blend_rapids, "max_grid_points": o.max_grid_points}
        files: dict[str, bytes] = {}
        if o.fmt is None:
            result = pipeline.optimize_program(program, machine, grid_spacing=o.grid_spacing, **keywords)
            result.raise_for_status()
            report = result.report()
            row["verification"] = ""
        else:
            out = folder / "out" / output_name(job.name, o.fmt)
            out.parent.mkdir()
            emitted = pipeline.optimize_and_emit(program, out, machine, fmt=o.fmt, period=o.period,
                                                 grid_spacing=o.grid_spacing, **keywords)
            result = emitted.result
            report = result.report()
            report.update(emitted.report())
            for path in pipeline.output_paths(out, o.fmt):
                files[path.name] = path.read_bytes()
            v = emitted.verification
            row["verification"] = "ok" if v.ok else "FAILED"
            row["max_utilization"] = max(v.max_utilization.values()) if v.max_utilization else None
        row.update(status="ok", duration_s=result.duration, feed_duration_s=result.feed_duration,
                   grid_points=int(result.grid.s.size), error="",
                   warning="" if result.certified_optimal else f"{job.program}: warning: {result.message}")
        if o.fit:
            report["placement"] = {"origin_m": [float(v) for v in origin], "scale": scale}
        if o.methods:
            row.update(_compare(program, machine, result, limits, o, report))
    return row, report, files


def _compare(program: Any, machine: Any, result: Any, limits: Any, o: Options,
             report: dict[str, Any]) -> dict[str, Any]:
    """The conventional methods on the same path: durations, speed-ups, the tuned factor."""
    from contourfeed.comparison import compare_program

    comparison = compare_program(program, machine, optimization=result, period=o.period, curves=False,
                                 tool=None if limits is None else limits.tool,
                                 actuator=None if limits is None else limits.actuator,
                                 methods=("model_based", *o.methods))
    report["comparison"] = {k: v for k, v in comparison.report().items() if k != "optimization"}
    columns: dict[str, Any] = {}
    for name in o.methods:
        method = comparison.methods[name]
        columns[f"{name}_s"] = _finite(method.duration)
        columns[f"speedup_{name}"] = _finite(comparison.speedup(name))
        if method.tuning is not None:
            columns["tuned_factor"] = method.tuning.factor
    return columns


def output_name(name: str, fmt: str) -> str:
    """The optimised program's file name for output stem ``name``."""
    return f"{name}_setpoints.csv" if fmt == "setpoints" else f"{name}_cf.ngc"


@dataclass(frozen=True)
class ConventionalLimits:
    """A design's conventional constant limits (derived once, shared by its jobs)."""

    tool: Any = None
    actuator: Any = None
    error: str = ""


def derive_limits(design: Design, methods: tuple[str, ...]) -> ConventionalLimits:
    """The constant limits the methods need (tool-space and/or actuator); never raises."""
    from contourfeed.comparison import TOOL_METHODS
    from contourfeed.conventional import actuator_limits, tool_limits

    if design.error:
        return ConventionalLimits(error=design.error)
    try:
        tool = tool_limits(design.machine) if any(m in TOOL_METHODS for m in methods) else None
        actuator = actuator_limits(design.machine) if "conventional_actuator" in methods else None
    except ContourfeedError as error:
        return ConventionalLimits(error=f"conventional limits of the design: {error.format()}")
    return ConventionalLimits(tool, actuator)
