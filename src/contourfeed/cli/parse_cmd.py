"""``contourfeed parse``: interpret an NC program and list its motions."""

from __future__ import annotations

import json

import click

from contourfeed.cli.options import frontend_option, nc_setup, nurbs_option, nc_setup_options, program_file


def _load(program: str, setup):  # noqa: ANN001, ANN202 - NCSetup -> Program
    from contourfeed.nc.setup import read_program

    path = program_file(program)
    return read_program(path, setup, filename=program)


def _fmt(values: object) -> str:
    return " ".join(f"{v:10.4f}" for v in values)  # type: ignore[union-attr]


@click.command(
    "parse",
    epilog="Example: contourfeed parse examples/paper_path.ngc --json",
)
@click.argument("program", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="One JSON object per motion per line (the stable contract).")
@frontend_option
@nurbs_option
@nc_setup_options
def command(program: str, as_json: bool, frontend: str, nurbs: str, tool_table: str | None, parameter_file: str | None,
            ini_file: str | None) -> None:
    """Interpret an RS274/NGC PROGRAM as LinuxCNC 2.9 does and list its motions.

    Coordinates are those of LinuxCNC's canonical motion commands: program units after all
    offsets, A/B/C in degrees, feed in units per minute (null for rapids); a motion under a tool
    length offset (G43) lists it as tool_offset (the controlled point is end + tool_offset).
    """
    program_file(program)
    setup, _ = nc_setup(frontend, tool_table, parameter_file, ini_file, nurbs=nurbs)
    result = _load(program, setup)
    motions = result.motions
    if as_json:
        for motion in motions:
            click.echo(json.dumps(motion.to_json_dict(), separators=(", ", ": ")))
        return
    click.echo(f"{'line':>6} {'kind':<5} {'units':<4} {'feed':>10}   end (x y z a b c)")
    for motion in motions:
        feed = "-" if motion.feed is None else f"{motion.feed:.4f}"
        text = f"{motion.line:>6} {motion.kind:<5} {motion.units:<4} {feed:>10}   {_fmt(motion.end)}"
        if motion.kind == "arc":
            text += f"   center {_fmt(motion.center)} normal {_fmt(motion.normal)} turns {motion.turns}"
        click.echo(text)
    click.echo(f"{len(motions)} motions")
