"""``contourfeed compare``: the model-based method against the conventional ones on a program."""

from __future__ import annotations

import json
import sys

import click

from contourfeed.cli.options import (
    frontend_option,
    nurbs_option,
    grid_spacing_option,
    ini_tool_limits,
    machine_option,
    machine_nc_files,
    nc_setup,
    nc_setup_options,
    origin_option,
    program_file,
)
from contourfeed.errors import ConfigurationError


class _Steps:
    """Names the running step on stderr (only on a terminal)."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled

    def __call__(self, step: str) -> None:
        if self.enabled:
            click.echo(f"compare: {step} ...", err=True)


def parse_origin_mm(text: str | None) -> tuple[float, float, float] | None:
    """``X,Y,Z`` in mm -> metres (None stays None)."""
    from contourfeed.cli.optimize_cmd import _origin

    return _origin(text)


@click.command("compare", epilog="\b\nExample: contourfeed compare examples/paper_path.ngc --machine hexaglide "
                                 "--report compare.html")
@click.argument("program", type=click.Path(dir_okay=False))
@machine_option
@origin_option()
@grid_spacing_option
@click.option("--period", type=float, default=1.0, show_default=True, metavar="MS",
              help="Servo period (ms) of the execution against the model.")
@click.option("--report", "report_path", type=click.Path(dir_okay=False), default=None,
              help="Write the report here: JSON, or a self-contained HTML page when the name ends in .html.")
@click.option("--force", is_flag=True, help="Replace an existing report file.")
@click.option("-q", "--quiet", is_flag=True, help="No progress, no table.")
@frontend_option
@nurbs_option
@nc_setup_options
def command(program: str, machine_name: str, origin: str | None, grid_spacing: float | None, period: float,
            report_path: str | None, force: bool, quiet: bool, frontend: str, nurbs: str, tool_table: str | None,
            parameter_file: str | None, ini_file: str | None) -> None:
    """Compare the model-based feed with the conventional methods on an RS274/NGC PROGRAM.

    Methods: model_based (the model's speed and force limits); conventional_tool and
    conventional_actuator (the same time-optimal solver under constant tool-space axis or
    actuator limits, from the machine file or derived over the working volume); trapezoid_tool
    and sin2_tool (classical per-block velocity profiles under the constant tool-space limits).
    All use the same path and corner/stop policy; every method's feed is executed at the servo
    period against the exact model. With --ini, the INI's [AXIS_X/Y/Z/A/B/C] MAX_VELOCITY and
    MAX_ACCELERATION are the constant tool-space limits (an axis it does not limit must not
    move) instead of the machine file's or derived ones. Prints the table (durations, the model-based speed-up, the
    largest force and speed utilisation); a method that exceeds a limit is marked EXCEEDS.
    """
    from contourfeed.comparison import compare_program
    from contourfeed.report.comparison import is_html, write_comparison_html
    from contourfeed.path.grid import DEFAULT_SPACING
    from contourfeed.files import check_writable, write_text

    from contourfeed.nc.setup import read_program

    program_file(program)
    setup, ini = nc_setup(frontend, tool_table, parameter_file, ini_file, machine_nc_files(machine_name), nurbs=nurbs)
    if report_path is not None:
        check_writable(report_path, force=force, inputs=(program,))
    if not (0 < period < float("inf")):
        raise ConfigurationError(f"--period {period!r}: must be positive (ms)")
    if grid_spacing is not None and not grid_spacing > 0:
        raise ConfigurationError(f"--grid-spacing {grid_spacing!r}: must be positive")
    parsed = read_program(program, setup, filename=program)
    comparison = compare_program(parsed, machine_name, origin=parse_origin_mm(origin), tool=ini_tool_limits(ini),
                                 grid_spacing=DEFAULT_SPACING if grid_spacing is None else grid_spacing * 1e-3,
                                 period=period * 1e-3, progress=_Steps(not quiet and sys.stderr.isatty()))
    if not comparison.optimization.certified_optimal:
        click.echo(f"{program}: warning: {comparison.optimization.message}", err=True)
    if report_path is not None:
        if is_html(report_path):
            write_comparison_html(comparison, report_path, force=force)
        else:
            write_text(report_path, json.dumps(comparison.report(), indent=1) + "\n", force=force)
    if not quiet:
        click.echo(f"{program} on {comparison.optimization.machine.name}:")
        click.echo(comparison.table())
        if report_path is not None:
            click.echo(f"wrote {report_path}")
