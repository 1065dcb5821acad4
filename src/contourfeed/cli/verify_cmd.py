"""``contourfeed verify``: run an annotated program as an interpolator would and measure every limit."""

from __future__ import annotations

import json

import click

from contourfeed.cli.options import (
    force_rate_option,
    force_rate_values,
    jerk_option,
    jerk_values,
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
@jerk_option("the program's CFJERK comment, else the machine file's limits.jerk, else none")
@force_rate_option("the program's CFFORCERATE comment, else the machine file's limits.force_rate, else none",
                   "counted apart (count, largest step)")
@nurbs_option
@nc_setup_options
@click.pass_context
def command(ctx: click.Context, program: str, machine_name: str, origin: str | None, period: float,
            as_json: bool, jerk: str | None, force_rate: str | None, nurbs: str, tool_table: str | None,
            parameter_file: str | None, ini_file: str | None) -> None:
    """Execute an annotated PROGRAM (CFPOLY feed polynomials) on the exact machine model.

    Steps the feed of every block's CFPOLY polynomial at the servo period (sd = sqrt(P),
    sdd = P'/2), evaluates the machine's kinematics and inverse dynamics at every step and
    prints, per limit (tool feed, actuator speed, actuator force), the largest utilisation
    |value| / limit with its line, s and actuator, and the executed duration. Exit status 0
    when every utilisation is at most 1.001, 1 otherwise, 2 on bad input (a motion block
    without CFPOLY names its line). --nurbs biarcs runs G5.2/G5.3 blocks along the biarcs
    LinuxCNC's task makes of them (each G5.3's polynomial spread over its biarcs by arc
    length) instead of the exact curve the feed was optimised on.

    With a tool jerk or actuator force-rate limit (--jerk, --force-rate, else the program's
    CFJERK/CFFORCERATE header comments, else the machine file's) it also reports tool_jerk
    (per axis) and actuator_force_rate: the analytic values inside every piece and the steps
    (jumps of the tool acceleration or of the force without Coulomb friction) at piece
    boundaries and at the path's ends, a step measured as the jerk over 10 us; the place
    says which (inside; piece, join, stop, start, end for the steps).
    """
    from contourfeed.cli.optimize_cmd import _origin
    from contourfeed.execution.verify import TOLERANCE, verify_program

    program_file(program)
    setup, _ = nc_setup("builtin", tool_table, parameter_file, ini_file, machine_nc_files(machine_name), nurbs=nurbs)
    if not (period > 0 and period < float("inf")):
        raise ConfigurationError(f"--period {period!r}: must be positive (ms)")
    result = verify_program(program, machine_name, origin=_origin(origin), period=period * 1e-3, nc_setup=setup,
                            jerk=jerk_values(jerk), force_rate=force_rate_values(force_rate))
    if as_json:
        click.echo(json.dumps(result.to_json_dict(), indent=1))
    else:
        click.echo(f"{program}: executed {result.duration_s:.6f} s ({result.steps} steps of {period:g} ms)")
        for name, peak in result.peaks.items():
            where = f"line {peak.line}, s = {peak.s:.6f} m, t = {peak.t:.4f} s"
            if peak.actuator is not None:
                where += f", {peak.actuator}"
            if peak.place is not None:
                where += f", {peak.place}"
            flag = "" if peak.value <= TOLERANCE else "  EXCEEDED"
            click.echo(f"  {name:22s} {peak.value:.6f}  ({where}){flag}")
        if result.third_order is not None:
            _third_order_lines(result.third_order)
        click.echo("ok" if result.ok else f"FAILED: a utilisation exceeds {TOLERANCE}")
    if not result.ok:
        ctx.exit(1)


def _third_order_lines(third) -> None:  # noqa: ANN001 - a ThirdOrderMeasurement
    """The limits, the largest step per place and the Coulomb steps (text output)."""
    from contourfeed.dynamics.third_order import AXES

    limits = third.limits
    if limits.jerk is not None:
        finite = [f"{a} {v:g}" for a, v in zip(AXES, limits.jerk) if v < float("inf")]
        click.echo(f"  jerk limit ({third.sources.get('jerk')}): {', '.join(finite)} (m/s^3, rad/s^3)")
    if limits.force_rate is not None:
        click.echo(f"  force-rate limit ({third.sources.get('force_rate')}): "
                   f"{', '.join(f'{v:g}' for v in limits.force_rate)} N/s")
    for place, peaks in third.by_place.items():
        text = ", ".join(f"{name} {peak.value:.6g} (line {peak.line}, s = {peak.s:.6f} m, {peak.actuator})"
                         for name, peak in peaks.items())
        click.echo(f"  largest {'inside a piece' if place == 'inside' else f'step ({place})'}: {text}")
    if third.coulomb is not None:
        c = third.coulomb
        where = "" if c.actuator is None else f" (line {c.line}, s = {c.s:.6f} m, {c.actuator})"
        click.echo(f"  Coulomb steps (excluded from the force rate): {c.count}, largest {c.largest:g} N{where}")
