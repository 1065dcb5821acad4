"""The NC output of an optimisation: fit, write, verify, then (and only then) save.

:func:`emit_program` fits the optimal feed (:func:`contourfeed.output.program_fit.fit_program_feed`),
writes the annotated program (:func:`contourfeed.output.writer.write_annotated`), verifies that text
by simulated execution (:func:`contourfeed.execution.verify.verify_program`) and saves the requested
format:

- ``annotated``: the annotated program (RS274/NGC with CFPOLY comments);
- ``segments``: plain G1/G2/G3 with constant F per block (:func:`contourfeed.output.writer.write_segments`);
- ``setpoints``: the interpolator's set points at the servo period: ``OUT`` as CSV and the same
  arrays in ``OUT`` with the suffix ``.npz`` (t, s, pose x y z a b c in machine coordinates,
  m and rad, actuator positions q_1..q_n in the machine's units).

The verification is that of the annotated program, whose feed the other formats are made from
(the segments' constant feeds never exceed it). An output that fails verification is not
written unless ``force``; then its header says so. Files are written atomically and never over
an existing file without ``force``; the input program is never written.
"""

from __future__ import annotations

import io
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np

from contourfeed.errors import GeometryError, NCError, OutputError
from contourfeed.execution.interpolator import DEFAULT_PERIOD, execute
from contourfeed.execution.limits_header import format_third_order_header
from contourfeed.output.fit import FitOptions
from contourfeed.output.writer import MAX_LINE_LENGTH, AnnotatedProgram, write_annotated, write_segments
from contourfeed.path.grid import DEFAULT_SPACING
from contourfeed.machines.base import Machine
from contourfeed.nc.program import Program
from contourfeed.output.grid_refinement import RefinementRounds
from contourfeed.planning.chunks import ChunkReuse
from contourfeed.planning.optimize import OptimizationResult, optimize_prepared, prepare_path
from contourfeed.files import atomic_open, check_writable, write_text
from contourfeed.output.program_fit import ProgramFeed, fit_program_feed
from contourfeed.execution.verify import TOLERANCE, Verification, verify_program

FORMATS = ("annotated", "segments", "setpoints")

_PENDING = "(verification: pending)"
_THIRD_PENDING = "(third-order verification: pending)"
_BIARCS_PENDING = "(verification on LinuxCNC's biarcs: pending)"

#: Grid halvings :func:`optimize_and_emit` tries when an output fails verification.
MAX_REFINEMENTS = 2

#: Rounds of local refinement (points added where the optimum exceeds a limit between its
#: grid points, :mod:`contourfeed.output.grid_refinement`) before the output is fitted.
MAX_LOCAL_REFINEMENTS = 8

#: Options of :func:`optimize_program` that belong to the grid and solve stages.
_GRID_OPTIONS = ("max_grid_points", "finest_spacing", "jacobian_condition_limit", "chunk_intervals", "jerk",
                 "force_rate")


@dataclass(frozen=True)
class EmittedProgram:
    """What :func:`emit_program` produced.

    Attributes
    ----------
    feed : ProgramFeed
        The fitted feed.
    annotated : AnnotatedProgram
        The annotated program (verified; with its final header).
    verification : Verification
    files : tuple of pathlib.Path
        The files written.
    result : OptimizationResult
        The optimisation written (after grid refinements, see :func:`optimize_and_emit`).
    refinements : int
        Grid halvings :func:`optimize_and_emit` needed for the output to pass verification.
    timing : dict
        Wall time (s) of the fit (``fit_s``), the writer (``write_s``) and the verification
        (``verify_s``) of the output written.
    local_points : int
        Grid points :func:`optimize_and_emit` added where the optimum broke a limit between
        grid points (:mod:`contourfeed.output.grid_refinement`).
    biarc_verification : Verification or None
        For a program with G5.2/G5.3 NURBS (written back as G5.2, optimised and verified on the
        exact curve): the same output executed along the biarcs LinuxCNC 2.9's task runs for
        them (``verify --nurbs biarcs``); information only, it does not stop the output.
    biarc_error : str or None
        Why LinuxCNC 2.9's task cannot run the output's G5.2 as biarcs at all (its biarc
        construction gives no finite point, e.g. for a straight NURBS); information only.
    """

    feed: ProgramFeed
    annotated: AnnotatedProgram
    verification: Verification
    files: tuple[FilePath, ...]
    result: OptimizationResult | None = None
    refinements: int = 0
    timing: dict[str, float] = field(default_factory=dict)
    local_points: int = 0
    biarc_verification: Verification | None = None
    biarc_error: str | None = None

    def report(self) -> dict[str, object]:
        """Entries for the report JSON: ``verification``, ``fit``, ``output`` and ``timing``
        (``fit_s``, ``write_s``, ``verify_s`` of the output written; the CLI merges them into the
        optimisation's ``timing``)."""
        fit = self.feed.fit
        biarcs = {} if self.biarc_verification is None else {
            "verification_on_linuxcnc_biarcs": self.biarc_verification.to_json_dict()}
        if self.biarc_error is not None:
            biarcs = {"linuxcnc_biarcs_error": self.biarc_error}
        return {
            "timing": dict(self.timing),
            "verification": self.verification.to_json_dict(),
            **biarcs,
            "fit": {"parts": len(fit.parts), "duration_s": fit.duration, "duration_optimal_s": fit.duration_optimal,
                    "time_loss": fit.time_loss, "max_utilization": fit.max_utilization},
            "output": [str(f) for f in self.files],
            "grid_refinements": self.refinements,
            "grid_points_added_between": self.local_points,
        }


def setpoints_paths(out: str | os.PathLike[str]) -> tuple[FilePath, FilePath]:
    """The CSV file and its ``.npz`` companion for ``--format setpoints``."""
    path = FilePath(out)
    return path, path.with_suffix(".npz")


def _verdict(v: Verification) -> str:
    peaks = ", ".join(f"{name} {peak.value:.6f} [line {peak.line}{'' if peak.actuator is None else ', ' + peak.actuator}]"
                      for name, peak in v.peaks.items() if peak.place is None)
    state = "ok" if v.ok else f"FAILED, a utilisation exceeds {TOLERANCE}: do not run"
    return f"(verification: {state}; executed {v.duration_s:.6f} s at {v.period * 1e3:g} ms; max utilisation {peaks})"


def _third_verdict(v: Verification) -> str:
    """The header line of the jerk and force-rate utilisations (the verdict line has the rest)."""
    third = v.third_order
    if third is None:
        return "(third-order verification: no jerk or force-rate limit)"
    peaks = ", ".join(f"{name} {peak.value:.4g} [line {peak.line}, {peak.actuator}, {peak.place}]"
                      for name, peak in third.peaks.items())
    state = "ok" if all(p.value <= TOLERANCE for p in third.peaks.values()) else "FAILED"
    coulomb = "" if third.coulomb is None else (f"; Coulomb steps, excluded: {third.coulomb.count}, largest "
                                                f"{third.coulomb.largest:.4g} N")
    # a comment: no parentheses inside (rs274 and the built-in reader refuse nested comments)
    line = f"(third-order verification: {state}; max utilisation {peaks}{coulomb})"
    return line if len(line) <= MAX_LINE_LENGTH else line[:MAX_LINE_LENGTH - 1] + ")"


def _second_order_ok(v: Verification) -> bool:
    """Every utilisation but the third-order ones (tool jerk, force rate) at most TOLERANCE."""
    return all(peak.value <= TOLERANCE for peak in v.peaks.values() if peak.place is None)


def _verdicts(v: Verification) -> tuple[str, ...]:
    """The verdict lines without parentheses (segments and set-point headers)."""
    return (_verdict(v)[1:-1],) + (() if v.third_order is None else (_third_verdict(v)[1:-1],))


def _third_order_header(result: OptimizationResult) -> tuple[str, ...]:
    """``CFJERK`` / ``CFFORCERATE`` of the limits the result was optimised under (none without)."""
    third = result.third_order
    if third is None:
        return ()
    si = lambda values: None if values is None else [np.inf if v is None else float(v) for v in values]  # noqa: E731
    return format_third_order_header(si(third.get("jerk_limit")), si(third.get("force_rate_limit")))


def _header(result: OptimizationResult) -> tuple[str, ...]:
    origin_mm = result.path.origin * 1e3
    return (
        f"contourfeed: time-optimal feed of {result.program.source} on {result.machine.name}, "
        f"optimum {result.duration:.6f} s",
        f"CFMACHINE {result.machine.name}",
        "CFORIGIN " + " ".join(repr(float(v)) for v in origin_mm),
    ) + _third_order_header(result)


def _setpoints(feed: ProgramFeed, period: float) -> dict[str, np.ndarray]:
    result = feed.result
    run = execute(feed.fit.feed, period=period)
    segment = feed.part_segment[np.minimum(run.part, len(feed.part_segment) - 1)]
    x = result.path.evaluate(run.s, segment)[0]
    q = result.machine.inverse_kinematics(x)
    return {"t": run.t, "s": run.s, "pose": x, "q": q}


def _check_targets(result: OptimizationResult, out: str | os.PathLike[str], fmt: str, force: bool) -> tuple[FilePath, ...]:
    if fmt not in FORMATS:
        raise OutputError(f"unknown output format {fmt!r} (expected one of {', '.join(FORMATS)})")
    inputs = (result.program.source,) if result.program.source else ()
    targets = setpoints_paths(out) if fmt == "setpoints" else (FilePath(out),)
    for target in targets:
        check_writable(target, force=force, inputs=inputs)
    return targets


#: ``progress(stage, fraction)`` of the output stages: ``"fit"`` (fraction of the path fitted),
#: ``"write"``, ``"verify"`` (0 at the start, 1 at the end of each).
OutputProgress = Callable[[str, float], None]


def _verified(result: OptimizationResult, name: str, period: float, fit_options: FitOptions | None,
              progress: OutputProgress | None = None
              ) -> tuple[ProgramFeed, AnnotatedProgram, Verification, dict[str, float], Verification | str | None]:
    """Fit, write the annotated text (with its verdict line) and verify it; the wall times; for
    a program with NURBS also the verification along LinuxCNC's biarcs (its own verdict line),
    or why LinuxCNC's task cannot run them (a message)."""
    tick = progress or (lambda stage, fraction: None)
    timing: dict[str, float] = {}
    clock = time.perf_counter()
    tick("fit", 0.0)
    if progress is None:
        feed = fit_program_feed(result, fit_options)
    else:
        feed = fit_program_feed(result, fit_options, progress=lambda fraction: tick("fit", fraction))
    now = time.perf_counter()
    timing["fit_s"], clock = now - clock, now
    tick("write", 0.0)
    header = _header(result)
    draft = write_annotated(feed, header=header, jobs=fit_options.jobs if fit_options is not None else 0)
    lines = draft.text.split("\n")
    nurbs = any(m.kind == "nurbs" for m in result.program.motions)
    pending = (_PENDING,) + ((_THIRD_PENDING,) if result.third_order is not None else ()) + \
        ((_BIARCS_PENDING,) if nurbs else ())
    lines[len(header):len(header)] = pending
    text = "\n".join(lines)
    blocks = tuple(type(b)(b.line + len(pending), b.kind, b.segment, b.s_start, b.s_end, b.source_line)
                   for b in draft.blocks)
    now = time.perf_counter()
    timing["write_s"], clock = now - clock, now
    stages = ("read", "execute", "measure")
    tick("verify", 0.0)
    verification = verify_program(name, result.machine, origin=result.path.origin, period=period, text=text,
                                  progress=lambda stage: tick("verify", stages.index(stage) / len(stages)))
    biarcs = None
    if nurbs:
        from contourfeed.nc.setup import NCSetup

        try:
            biarcs = verify_program(name, result.machine, origin=result.path.origin, period=period, text=text,
                                    nc_setup=NCSetup(nurbs="biarcs"))
        except (NCError, GeometryError) as error:  # the exact curve is verified; this is information
            biarcs = error.format()
            message = biarcs.replace("(", "[").replace(")", "]")  # no nested parentheses in a comment
            line = f"(on LinuxCNC's biarcs of G5.2: not runnable, {message})"
        else:
            peaks = ", ".join(f"{name} {peak.value:.4f} [line {peak.line}]" for name, peak in biarcs.peaks.items())
            line = f"(on LinuxCNC's biarcs of G5.2: {'ok' if biarcs.ok else 'FAILED'}; max utilisation {peaks})"
        # a comment line rs274 reads (at most MAX_LINE_LENGTH characters)
        text = text.replace(_BIARCS_PENDING, line if len(line) <= MAX_LINE_LENGTH else line[:MAX_LINE_LENGTH - 1] + ")", 1)
    timing["verify_s"] = time.perf_counter() - clock
    tick("verify", 1.0)
    text = text.replace(_PENDING, _verdict(verification), 1).replace(_THIRD_PENDING, _third_verdict(verification), 1)
    return feed, AnnotatedProgram(text, blocks), verification, timing, biarcs


def emit_program(
    result: OptimizationResult,
    out: str | os.PathLike[str],
    *,
    fmt: str = "annotated",
    force: bool = False,
    period: float = DEFAULT_PERIOD,
    fit_options: FitOptions | None = None,
    progress: OutputProgress | None = None,
    _prepared: tuple[ProgramFeed, AnnotatedProgram, Verification, dict[str, float], Verification | str | None] | None = None,
) -> EmittedProgram:
    """Fit, write, verify and save the output of an optimisation.

    Parameters
    ----------
    result : OptimizationResult
        An optimal result.
    out : path-like
        The output file (for ``setpoints`` also its ``.npz`` companion).
    fmt : {"annotated", "segments", "setpoints"}
    force : bool
        Replace existing files, and write an output that fails verification (marked so in its
        header).
    period : float
        Servo period (s) of the verification and of the set points.
    fit_options : FitOptions, optional
    progress : callable, optional
        ``progress(stage, fraction)`` of fit, write and verify (see ``OutputProgress``).

    Returns
    -------
    EmittedProgram

    Raises
    ------
    OutputError
        Unknown format, a file exists (without ``force``), or the output fails verification
        (without ``force``).
    """
    targets = _check_targets(result, out, fmt, force)
    name = str(targets[0]) if fmt == "annotated" else f"{targets[0]} (annotated)"
    feed, annotated, verification, timing, biarcs = _prepared or _verified(result, name, period, fit_options, progress)
    if not verification.ok and not force:
        worst = max(verification.peaks.values(), key=lambda p: p.value)
        raise OutputError(f"{targets[0]}: not written, the output fails verification: utilisation "
                          f"{worst.value:.6f} > {TOLERANCE} at line {worst.line} (use --force to write it anyway)")
    header = _header(result)
    warn = () if verification.ok else ("WARNING: this output FAILED verification, see below",)
    if fmt == "annotated":  # the verdict line of the header says FAILED when it failed
        files = (write_text(targets[0], annotated.text, force=force),)
    elif fmt == "segments":
        plain = write_segments(feed, header=warn + header[:1] + _verdicts(verification))
        files = (write_text(targets[0], plain.text, force=force),)
    else:
        data = _setpoints(feed, period)
        names = list(result.machine.actuator_names)
        columns = ["t_s", "s_m", "x_m", "y_m", "z_m", "a_rad", "b_rad", "c_rad"] + [f"q_{i + 1}" for i in range(len(names))]
        table = np.column_stack([data["t"], data["s"], data["pose"], data["q"]])
        buffer = io.StringIO()
        for line in warn + header[:1] + _verdicts(verification) + ("actuators: " + ", ".join(names),):
            buffer.write(f"# {line}\n")
        buffer.write(",".join(columns) + "\n")
        np.savetxt(buffer, table, delimiter=",", fmt="%.17g")
        csv_path = write_text(targets[0], buffer.getvalue(), force=force)
        with atomic_open(targets[1], "wb", force=force) as stream:
            np.savez(stream, t=data["t"], s=data["s"], pose=data["pose"], q=data["q"],
                     actuators=np.array(names), ok=np.array(verification.ok))
        files = (csv_path, targets[1])
    return EmittedProgram(feed=feed, annotated=annotated, verification=verification, files=files, result=result,
                          timing=timing, biarc_verification=biarcs if isinstance(biarcs, Verification) else None,
                          biarc_error=biarcs if isinstance(biarcs, str) else None)


def optimize_and_emit(
    program: Program | str | os.PathLike[str],
    out: str | os.PathLike[str],
    machine: Machine | str = "hexaglide",
    *,
    fmt: str = "annotated",
    force: bool = False,
    period: float = DEFAULT_PERIOD,
    refinements: int = MAX_REFINEMENTS,
    grid_spacing: float = DEFAULT_SPACING,
    fit_options: FitOptions | None = None,
    output_progress: OutputProgress | None = None,
    **optimize_options: object,
) -> EmittedProgram:
    """:func:`contourfeed.planning.optimize.optimize_program`, then :func:`emit_program`.

    The solver keeps the limits at its grid points; where the dynamics change fast inside an
    interval the optimum (and so the fit, which never exceeds it) can break a limit between
    grid points by more than the verification's 0.1 % margin. Before the fit, the optimum is
    checked inside every interval (:func:`~contourfeed.output.grid_refinement.between_grid_excess`)
    and solved again with the midpoints of the intervals that exceed a limit added to the grid,
    until none does (at most :data:`MAX_LOCAL_REFINEMENTS` rounds; the path is built once).
    When the output still fails verification, the whole grid is solved again at half the
    spacing (at most ``refinements`` times) before giving up; not when only the tool jerk or
    the force rate fail (:mod:`contourfeed.execution.rates`: the fit's, not the grid's).
    ``EmittedProgram.refinements`` says how many halvings were needed. ``output_progress`` is
    the ``progress`` of :func:`emit_program`.
    """
    grid_options = {k: optimize_options.pop(k) for k in _GRID_OPTIONS if k in optimize_options}
    if "progress" in optimize_options:
        grid_options["progress"] = optimize_options["progress"]
    started = time.perf_counter()
    third = {k: grid_options[k] for k in ("jerk", "force_rate") if k in grid_options}
    path = prepare_path(program, machine, **optimize_options, **third)  # type: ignore[arg-type]
    spacing = grid_spacing
    for attempt in range(refinements + 1):
        extra = np.zeros(0)
        rounds = RefinementRounds()
        reuse = ChunkReuse()  # chunks a round leaves unchanged are not solved again
        for _ in range(MAX_LOCAL_REFINEMENTS + 1):
            result = optimize_prepared(path, grid_spacing=spacing, extra_grid_points=extra, started=started,
                                       chunk_reuse=reuse, **grid_options).raise_for_status()  # type: ignore[arg-type]
            # under third-order limits the fit (output.c1_fit) keeps every limit between the
            # grid points itself, below the optimum where it must: no refinement
            more = np.zeros(0) if result.third_order_limits is not None else rounds.excess(result)
            if more.size == 0:
                break
            extra = np.concatenate([extra, more])
        targets = _check_targets(result, out, fmt, force)
        name = str(targets[0]) if fmt == "annotated" else f"{targets[0]} (annotated)"
        prepared = _verified(result, name, period, fit_options, output_progress)
        # a finer grid helps where the optimum breaks a limit between grid points; the jerk and
        # force rate of the output are the fit's (its steps at part boundaries, its values near
        # stops), which a finer grid does not change: those alone fail without another solve
        if _second_order_ok(prepared[2]) or attempt == refinements:
            break
        spacing *= 0.5
        started = time.perf_counter()
    emitted = emit_program(result, out, fmt=fmt, force=force, period=period, _prepared=prepared)
    return EmittedProgram(emitted.feed, emitted.annotated, emitted.verification, emitted.files, result, attempt,
                          emitted.timing, int(extra.size), emitted.biarc_verification, emitted.biarc_error)
