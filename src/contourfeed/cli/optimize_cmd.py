"""``contourfeed optimize``: the time-optimal feed of a whole program on a machine."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from contourfeed.cli.options import (
    force_rate_option,
    force_rate_values,
    frontend_option,
    jerk_option,
    jerk_values,
    nurbs_option,
    grid_spacing_option,
    machine_option,
    machine_nc_files,
    nc_setup,
    nc_setup_options,
    origin_option,
    program_file,
)
from contourfeed.errors import ConfigurationError


def _origin(text: str | None) -> tuple[float, float, float] | None:
    """``X,Y,Z`` in mm -> metres."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        values = tuple(float(p) * 1e-3 for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(abs(v) < float("inf") for v in values):
        raise ConfigurationError(f"--origin {text!r}: expected X,Y,Z in mm, e.g. 0,0,-1000")
    return values  # type: ignore[return-value]


class _StageBar:
    """A tqdm bar over the optimisation's stages on stderr (only on a terminal)."""

    def __init__(self, enabled: bool) -> None:
        self.bar = None
        if enabled:
            from tqdm import tqdm

            from contourfeed.planning.optimize import STAGES

            self.bar = tqdm(total=len(STAGES), desc="optimize", unit="stage", file=sys.stderr, leave=False)
        self.started = False

    def __call__(self, stage: str) -> None:
        if self.bar is None:
            return
        if self.started:
            self.bar.update(1)
        self.started = True
        self.bar.set_postfix_str(stage)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class _OutputBar:
    """A tqdm bar over fit, write and verify of ``-o`` on stderr (only on a terminal)."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar = None
        self.stage = ""

    def __call__(self, stage: str, fraction: float) -> None:
        if not self.enabled:
            return
        if stage != self.stage:
            from tqdm import tqdm

            self.close()
            self.bar = tqdm(total=100, desc=stage, unit="%", file=sys.stderr, leave=False)
            self.stage = stage
        assert self.bar is not None
        self.bar.update(max(0, int(round(100 * fraction)) - self.bar.n))

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


@click.command(
    "optimize",
    epilog="Example: contourfeed optimize part.ngc --machine hexaglide -o part_cf.ngc --report part.json",
)
@click.argument("program", type=click.Path(dir_okay=False))
@machine_option
@origin_option()
@click.option("--corner-feed", type=float, default=None, metavar="F",
              help="Feed (mm/min) allowed at corners that are not smoothed (G61, G64 corners that cannot be blended) "
                   "[default: 0, a stop]; G61.1 and --exact-stop always stop.")
@click.option("--blend-tolerance", type=float, default=None, metavar="T",
              help="Blend tolerance (mm) at every G64 corner instead of the program's P.")
@click.option("--exact-stop", is_flag=True,
              help="Treat every block as G61.1 (LinuxCNC's exact stop): no smoothing, the motion stops at the "
                   "end of every block, tangent joins included (G61, exact path, stops only at corners).")
@click.option("--blend-rapids", is_flag=True, help="Smooth corners with rapids instead of stopping at their ends.")
@grid_spacing_option
@click.option("--max-grid-points", type=int, default=None, metavar="N", help="Cap on the number of grid points.")
@frontend_option
@nurbs_option
@nc_setup_options
@click.option("--report", "report_path", type=click.Path(dir_okay=False), default=None,
              help="Write the report here (atomically): JSON, or a self-contained HTML page with the feed plot "
                   "when the name ends in .html.")
@click.option("-o", "--output", "output_path", type=click.Path(dir_okay=False), default=None,
              help="Write the optimised program here (fitted, then verified by simulated execution).")
@click.option("--format", "output_format", type=click.Choice(["annotated", "segments", "setpoints"]),
              default="annotated", show_default=True,
              help="annotated: the program with a CFPOLY feed polynomial per block; segments: constant F "
                   "per block; setpoints: CSV (+ .npz) of t, s, pose, actuator positions at the servo period.")
@click.option("--period", type=float, default=1.0, show_default=True, metavar="MS",
              help="Servo period (ms) of the verification and the set points.")
@click.option("--force", is_flag=True,
              help="Replace existing output/report files; write an output that fails verification (marked in its header).")
@jerk_option("the machine file's limits.jerk, else none")
@force_rate_option("the machine file's limits.force_rate, else none", "listed in the report")
@click.option("--jobs", type=int, default=None, metavar="N",
              help="Worker processes of the feed fit for -o [default: every core]; the output is the same "
                   "with any number.")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar, no summary.")
def command(program: str, machine_name: str, origin: str | None, corner_feed: float | None,
            blend_tolerance: float | None, exact_stop: bool, blend_rapids: bool, grid_spacing: float | None,
            max_grid_points: int | None, frontend: str, nurbs: str, tool_table: str | None, parameter_file: str | None,
            ini_file: str | None, output_path: str | None, output_format: str,
            period: float, report_path: str | None, force: bool, jerk: str | None, force_rate: str | None,
            jobs: int | None, quiet: bool) -> None:
    """Compute the time-optimal feed along an RS274/NGC PROGRAM on a machine.

    One optimisation over the whole program: corners are smoothed where the program asks for
    G64 P (or --blend-tolerance), bounded by the corner feed under G61/G61.1, rapids run as
    fast as the machine allows and stop at their ends; dwells, tool changes, spindle commands
    and the program end stop the motion. Prints the cycle time; --report writes the details.
    """
    from contourfeed.path.grid import DEFAULT_SPACING
    from contourfeed.planning.optimize import optimize_program
    from contourfeed.files import check_writable, write_text

    program_file(program)
    if report_path is not None:
        check_writable(report_path, force=force, inputs=(program,))
    if output_path is not None:
        from contourfeed.output.emit import setpoints_paths

        targets = setpoints_paths(output_path) if output_format == "setpoints" else (output_path,)
        for target in targets:
            check_writable(target, force=force, inputs=(program,))
        if report_path is not None and Path(report_path).resolve() in [Path(t).resolve() for t in targets]:
            raise ConfigurationError(f"--report and -o name the same file {report_path!r}")
    if not (period > 0 and period < float("inf")):
        raise ConfigurationError(f"--period {period!r}: must be positive (ms)")
    for name, value in (("--corner-feed", corner_feed), ("--blend-tolerance", blend_tolerance),
                        ("--grid-spacing", grid_spacing)):
        if value is not None and not (value >= 0 if name == "--corner-feed" else value > 0):
            raise ConfigurationError(f"{name} {value!r}: must be {'>= 0' if name == '--corner-feed' else 'positive'}")
    if jobs is not None and jobs < 1:
        raise ConfigurationError(f"--jobs {jobs!r}: must be at least 1")
    setup, _ = nc_setup(frontend, tool_table, parameter_file, ini_file, machine_nc_files(machine_name), nurbs=nurbs)
    bar = _StageBar(enabled=not quiet and sys.stderr.isatty())
    output_bar = _OutputBar(enabled=not quiet and sys.stderr.isatty())
    options = dict(
        origin=_origin(origin),
        corner_feed=None if corner_feed is None else corner_feed * 1e-3 / 60.0,
        blend_tolerance=None if blend_tolerance is None else blend_tolerance * 1e-3,
        exact_stop=exact_stop, blend_rapids=blend_rapids,
        max_grid_points=max_grid_points, frontend=frontend, nc_setup=setup, progress=bar,
        jerk=jerk_values(jerk), force_rate=force_rate_values(force_rate),
    )
    spacing = DEFAULT_SPACING if grid_spacing is None else grid_spacing * 1e-3
    emitted = None
    try:
        if output_path is None:
            result = optimize_program(program, machine_name, grid_spacing=spacing, **options)
        else:
            from contourfeed.output.emit import optimize_and_emit
            from contourfeed.output.fit import FitOptions

            # verifies its output; refines the grid when the output fails verification
            def stages(stage: str, fraction: float) -> None:
                bar.close()  # the optimisation is done once the output stages start
                output_bar(stage, fraction)

            emitted = optimize_and_emit(program, output_path, machine_name, fmt=output_format, force=force,
                                        period=period * 1e-3, grid_spacing=spacing, output_progress=stages if output_bar.enabled else None,
                                        fit_options=FitOptions(jobs=jobs or 0), **options)
            result = emitted.result
    finally:
        bar.close()
        output_bar.close()
    result.raise_for_status()
    report = result.report()
    if emitted is not None:
        extra = emitted.report()
        output_timing = extra.pop("timing")
        report.update(extra)
        report["timing"] = {**report.get("timing", {}), **output_timing}  # type: ignore[dict-item]
    if report_path is not None and report_path.lower().endswith((".html", ".htm")):
        from contourfeed.report.comparison import write_optimization_html

        write_optimization_html(result, report_path, force=force,
                                verification=None if emitted is None else emitted.report())
    elif report_path is not None:
        write_text(report_path, json.dumps(report, indent=1) + "\n", force=force)
    if not result.certified_optimal:  # a feed that meets every limit, optimality bounded
        click.echo(f"{program}: warning: {result.message}", err=True)
    biarcs = None if emitted is None else emitted.biarc_verification
    if emitted is not None and emitted.biarc_error is not None:
        click.echo(f"{output_path}: warning: LinuxCNC 2.9's task cannot run this G5.2 as biarcs "
                   f"({emitted.biarc_error}); the output is verified on the exact NURBS", err=True)
    if biarcs is not None and not biarcs.ok:
        worst = max(biarcs.peaks.items(), key=lambda item: item[1].value)
        click.echo(f"{output_path}: warning: LinuxCNC 2.9 runs G5.2 as biarcs, along which this feed reaches "
                   f"{worst[0]} {worst[1].value:.4f} (line {worst[1].line}); optimise with --nurbs biarcs "
                   f"for LinuxCNC", err=True)
    if not quiet:
        click.echo(f"{program}: {result.duration:.4f} s on {result.machine.name} "
                   f"({len(result.program.motions)} blocks, {result.grid.s.size} grid points, "
                   f"feed blocks {result.feed_duration:.4f} s)")
        if emitted is not None:
            v = emitted.verification
            peaks = ", ".join(f"{name} {value:.4f}" for name, value in v.max_utilization.items())
            click.echo(f"{output_path}: {output_format}, verified {'ok' if v.ok else 'FAILED'}: executed "
                       f"{v.duration_s:.4f} s, max utilisation {peaks}")
