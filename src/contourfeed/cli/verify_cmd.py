"""``contourfeed verify``: run an annotated program as an interpolator would and measure every limit."""

from __future__ import annotations

import json

import click

from contourfeed.cli.options import (
    machine_nc_files,
    machine_option,
    nc_setup,
    nc_setup_options,
    nurbs_option,
    origin_option,
    program_file,
)
from contourfeed.errors import ConfigurationError


@click.command(
    "verify",
    epilog="Example: contourfeed verify part_cf.ngc --machine hexaglide --origin 0,0,-1000",
)
@click.argument("program", type=click.Path(dir_okay=False))
@machine_option
@origin_option("the program's CFORIGIN comment, else the working-volume centre")
@click.option("--period", type=float, default=1.0, show_default=True, metavar="MS", help="Servo period (ms).")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
@nurbs_option
@nc_setup_options
@click.pass_context
def command(ctx: click.Context, program: str, machine_name: str, origin: str | None, period: float,
            as_json: bool, nurbs: str, tool_table: str | None, parameter_file: str | None,
            ini_file: str | None) -> None:
    """Execute an annotated PROGRAM (CFPOLY feed polynomials) on the exact machine model.

    Steps the feed of every block's CFPOLY polynomial at the servo period (sd = sqrt(P),
    sdd = P'/2), evaluates the machine's kinematics and inverse dynamics at every step and
    prints, per limit (tool feed, actuator speed, actuator force), the largest utilisation
    |value| / limit with its line, s and actuator, and the executed duration. Exit status 0
    when every utilisation is at most 1.001, 1 otherwise, 2 on bad input (a motion block
    without CFPOLY names its line). --nurbs biarcs runs G5.2/G5.3 blocks along the biarcs
    LinuxCNC's task makes of them (each G5.3's polynomial spread over its biarcs by arc
    length) instead of the exact curve the feed was optimised on.
    """
    from contourfeed.cli.optimize_cmd import _origin
    from contourfeed.execution.verify import TOLERANCE, verify_program

    program_file(program)
    setup, _ = nc_setup("builtin", tool_table, parameter_file, ini_file, machine_nc_files(machine_name), nurbs=nurbs)
    if not (period > 0 and period < float("inf")):
        raise ConfigurationError(f"--period {period!r}: must be positive (ms)")
    result = verify_program(program, machine_name, origin=_origin(origin), period=period * 1e-3, nc_setup=setup)
    if as_json:
        click.echo(json.dumps(result.to_json_dict(), indent=1))
    else:
        click.echo(f"{program}: executed {result.duration_s:.6f} s ({result.steps} steps of {period:g} ms)")
        for name, peak in result.peaks.items():
            where = f"line {peak.line}, s = {peak.s:.6f} m, t = {peak.t:.4f} s"
            if peak.actuator is not None:
                where += f", {peak.actuator}"
            flag = "" if peak.value <= TOLERANCE else "  EXCEEDED"
            click.echo(f"  {name:22s} {peak.value:.6f}  ({where}){flag}")
        click.echo("ok" if result.ok else f"FAILED: a utilisation exceeds {TOLERANCE}")
    if not result.ok:
        ctx.exit(1)
