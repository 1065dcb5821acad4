"""``contourfeed batch``: many programs on one machine, on a Dask cluster."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click

from contourfeed.cli.options import grid_spacing_option, machine_option, origin_option
from contourfeed.errors import ConfigurationError

#: Conventional methods a batch row can carry (``--methods``).
METHOD_CHOICES = ("conventional_tool", "conventional_tool_tuned", "conventional_actuator", "trapezoid_tool",
                  "sin2_tool")


def engine_options(function: Callable[..., Any]) -> Callable[..., Any]:
    """``--out``, ``--workers``, ``--scheduler``, ``--quiet``."""
    for option in reversed((
        click.option("--out", "out", required=True, type=click.Path(file_okay=False),
                     help="Folder of the outputs, reports, results.csv and summary.html (created; a re-run "
                          "skips what is up to date)."),
        click.option("--workers", type=int, default=None, metavar="N",
                     help="Worker processes of the local Dask cluster [default: the number of cores]."),
        click.option("--scheduler", default=None, metavar="ADDRESS",
                     help="Run on an existing Dask cluster, e.g. tcp://127.0.0.1:8786, instead of a local one."),
        click.option("-q", "--quiet", is_flag=True, help="No progress, no summary line."),
    )):
        function = option(function)
    return function


def optimize_options(function: Callable[..., Any]) -> Callable[..., Any]:
    """The options of ``optimize`` that apply to every program, plus ``--fit`` and ``--methods``."""
    for option in reversed((
        origin_option(),
        click.option("--fit", is_flag=True,
                     help="Place each program into the working volume (bounding-box centre to its centre, "
                          "scaled down uniformly if larger), e.g. for foreign programs; excludes --origin."),
        click.option("--corner-feed", type=float, default=None, metavar="F",
                     help="Feed (mm/min) allowed at corners that are not smoothed [default: 0, a stop]."),
        click.option("--blend-tolerance", type=float, default=None, metavar="T",
                     help="Blend tolerance (mm) at every G64 corner instead of the program's P."),
        click.option("--exact-stop", is_flag=True, help="Treat every block as G61.1: stop at every corner."),
        click.option("--blend-rapids", is_flag=True, help="Smooth corners with rapids instead of stopping."),
        grid_spacing_option,
        click.option("--max-grid-points", type=int, default=None, metavar="N", help="Cap on the grid points."),
        click.option("--frontend", type=click.Choice(["builtin", "rs274", "auto"]), default="builtin",
                     show_default=True,
                     help="Built-in interpreter, LinuxCNC's rs274, or auto: rs274 where the built-in one lacks "
                          "a feature."),
        click.option("--period", type=float, default=1.0, show_default=True, metavar="MS",
                     help="Servo period (ms) of the verification and the comparison."),
    )):
        function = option(function)
    return function


def methods_option(default: str) -> Callable[..., Any]:
    """``--methods LIST``: conventional methods to compare with (comma-separated, or none)."""
    return click.option("--methods", default=default, show_default=True, metavar="LIST",
                        help="Conventional methods to run on every program, comma-separated ("
                             + ", ".join(METHOD_CHOICES) + "), or none.")


def parse_methods(text: str) -> tuple[str, ...]:
    if text.strip().lower() in ("", "none"):
        return ()
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in METHOD_CHOICES]
    if bad:
        raise ConfigurationError(f"--methods {text!r}: unknown {', '.join(bad)}; choose from {', '.join(METHOD_CHOICES)}")
    return names


def build_options(params: dict[str, Any], fmt: str | None) -> Any:
    """The library's :class:`contourfeed.batch.Options` (SI) from the command line's values (mm, ms)."""
    from contourfeed.batch import Options
    from contourfeed.batch.pipeline import default_grid_spacing
    from contourfeed.cli.optimize_cmd import _origin

    if params["fit"] and params["origin"] is not None:
        raise ConfigurationError("--fit and --origin exclude each other")
    period = params["period"]
    if not (0 < period < float("inf")):
        raise ConfigurationError(f"--period {period!r}: must be positive (ms)")
    for name in ("corner_feed", "blend_tolerance", "grid_spacing"):
        value = params[name]
        if value is not None and not (value >= 0 if name == "corner_feed" else value > 0):
            raise ConfigurationError(f"--{name.replace('_', '-')} {value!r}: must be "
                                     f"{'>= 0' if name == 'corner_feed' else 'positive'}")
    return Options(
        origin=_origin(params["origin"]), fit=params["fit"],
        corner_feed=None if params["corner_feed"] is None else params["corner_feed"] * 1e-3 / 60.0,
        blend_tolerance=None if params["blend_tolerance"] is None else params["blend_tolerance"] * 1e-3,
        exact_stop=params["exact_stop"], blend_rapids=params["blend_rapids"],
        grid_spacing=default_grid_spacing() if params["grid_spacing"] is None else params["grid_spacing"] * 1e-3,
        max_grid_points=params["max_grid_points"], frontend=params["frontend"], fmt=fmt, period=period * 1e-3,
        methods=parse_methods(params["methods"]))


def report_end(result: Any, out: str, quiet: bool) -> None:
    """The closing line; exit status 1 when a row is not ok."""
    if not quiet:
        statuses = [row.get("status") for row in result.rows]
        click.echo(f"{out}: {len(result.rows)} rows, {statuses.count('ok')} ok, {statuses.count('infeasible')} "
                   f"infeasible, {statuses.count('error')} error; {len(result.computed)} computed, "
                   f"{len(result.rows) - len(result.computed)} up to date; {result.wall_s:.1f} s; "
                   f"results.csv, summary.html")
    if not result.all_ok:
        raise click.exceptions.Exit(1)


@click.command("batch", epilog="\b\nExample: contourfeed batch parts/*.ngc --machine hexaglide --out optimized "
                               "--workers 4")
@click.argument("programs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@machine_option
@engine_options
@optimize_options
@click.option("--format", "output_format", type=click.Choice(["annotated", "segments", "setpoints"]),
              default="annotated", show_default=True, help="Output format of every optimised program.")
@methods_option("conventional_tool,conventional_tool_tuned")
def command(programs: tuple[str, ...], machine_name: str, out: str, workers: int | None, scheduler: str | None,
            quiet: bool, output_format: str, **params: Any) -> None:
    """Optimise every PROGRAM on a machine, in parallel on Dask.

    For each program: the optimised, verified output (NAME_cf.ngc) and its report (NAME.json) in
    --out, and one row of results.csv (program, status ok/infeasible/error, cycle times of the
    model-based and the conventional methods, speed-ups, verification, the error). A program
    that fails never stops the others; the exit status is 0 only when every row is ok. A re-run
    recomputes only programs whose program text, machine definition or options changed.
    Without --scheduler a local cluster of --workers processes runs the programs.
    """
    from contourfeed.batch import run_batch

    options = build_options(params, output_format)
    result = run_batch(list(programs), machine_name, out, options, workers=workers, scheduler=scheduler,
                       progress=not quiet)
    report_end(result, out, quiet)
