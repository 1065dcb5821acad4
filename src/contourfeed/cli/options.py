"""Options that several subcommands share, defined once so their names and help agree."""

from __future__ import annotations

from pathlib import Path

import click

from contourfeed.errors import ConfigurationError, NCError, SourceLocation


def program_file(program: str) -> Path:
    """The PROGRAM argument as a path: an existing, non-empty file, else the error that says so."""
    path = Path(program)
    if not path.is_file():
        raise ConfigurationError(f"PROGRAM {program!r}: no such file")
    if path.stat().st_size == 0:
        raise NCError("empty program (no blocks, no program end)", location=SourceLocation(program, 1, 1))
    return path

#: ``--machine``: a built-in machine or a definition file, passed as ``machine_name``.
machine_option = click.option(
    "--machine", "machine_name", default="hexaglide", show_default=True,
    help="Built-in machine name or a machine definition file (TOML).",
)


def origin_option(default_text: str = "the working-volume centre"):  # noqa: ANN201 - a click decorator
    """``--origin X,Y,Z``: machine coordinates (mm) of program zero; ``default_text`` says the default."""
    return click.option("--origin", default=None, metavar="X,Y,Z",
                        help=f"Machine coordinates (mm) of program zero [default: {default_text}].")


#: ``--grid-spacing``: the largest grid spacing along a block, mm.
grid_spacing_option = click.option(
    "--grid-spacing", type=float, default=None, metavar="MM",
    help="Largest grid spacing along a block (mm) [default: 2].",
)
