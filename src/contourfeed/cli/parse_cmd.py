"""``contourfeed parse``: interpret an NC program and list its motions."""

from __future__ import annotations

import click

from contourfeed.cli.listing import table_pieces
from contourfeed.cli.options import frontend_option, nc_setup, nurbs_option, nc_setup_options, program_file


def _load(program: str, setup):  # noqa: ANN001, ANN202 - NCSetup -> Program
    from contourfeed.nc.setup import read_program

    path = program_file(program)
    return read_program(path, setup, filename=program)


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

    Coordinates are those of LinuxCNC's canonical motion commands: program units in the work
    coordinate system in force, A/B/C in degrees, feed in units per minute (null for rapids); a
    motion under a tool length offset (G43) lists it as tool_offset (the controlled point is
    end + tool_offset), one in another work system than the program started in (G55, G10 L2,
    G92, ...) lists how far that system is as work_offset (the path adds it).
    """
    program_file(program)
    setup, _ = nc_setup(frontend, tool_table, parameter_file, ini_file, nurbs=nurbs)
    result = _load(program, setup)
    motions = result.motions
    if as_json:
        import json

        _write(json.dumps(motion.to_json_dict(), separators=(", ", ": ")) for motion in motions)
        _may_exit_quickly()
        return
    out = click.get_text_stream("stdout")
    for piece in table_pieces(motions):
        out.write(piece)
    out.flush()
    click.echo(f"{len(motions)} motions")
    _may_exit_quickly()


def _may_exit_quickly() -> None:
    """The listing is written: the process may end without freeing the program's objects."""
    import contourfeed.cli

    contourfeed.cli.quick_exit = True


def _write(lines, chunk: int = 4096) -> None:  # noqa: ANN001 - Iterable[str]
    """Write lines to stdout in chunks: one write per line (click.echo) costs more than the
    formatting on programs of 10^5 motions."""
    out = click.get_text_stream("stdout")
    batch: list[str] = []
    for line in lines:
        batch.append(line)
        if len(batch) == chunk:
            out.write("\n".join(batch) + "\n")
            batch.clear()
    if batch:
        out.write("\n".join(batch) + "\n")
    out.flush()
