"""``contourfeed sweep``: a family of programs on every design of a machine-definition sweep."""

from __future__ import annotations

from typing import Any

import click

from contourfeed.cli.batch_cmd import (
    build_options,
    engine_options,
    methods_option,
    optimize_options,
    report_end,
)
from contourfeed.cli.options import machine_option


@click.command("sweep", epilog="\b\nExample: contourfeed sweep --machine hexaglide --vary geometry.strut_length="
                               "1.1,1.2,1.3 --vary actuators.force_limit=1200:1800:3 parts/*.ngc --fit --out sweep")
@click.argument("programs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@machine_option
@click.option("--vary", "vary", multiple=True, required=True, metavar="KEY=LIST",
              help="A dotted key of the machine's TOML definition and its values: a list (a,b,c) or a range "
                   "START:STOP:COUNT; repeat for more keys (the designs are the Cartesian product).")
@engine_options
@optimize_options
@methods_option("none")
def command(programs: tuple[str, ...], machine_name: str, vary: tuple[str, ...], out: str, workers: int | None,
            scheduler: str | None, quiet: bool, **params: Any) -> None:
    """Run every PROGRAM on every design of a sweep over machine-definition keys, on Dask.

    Each design is written as a complete definition file (--out/designs/dNN.toml); each program
    is optimised on each design. results.csv has one row per program and design (the varied
    values, the cycle time, or the error of a design that cannot run the program); the figures
    show the cycle time against each varied key per program, and a heat map for two keys;
    summary.html holds the table and the figures. Exit status 0 only when every row is ok.
    """
    from contourfeed.batch import run_sweep
    from contourfeed.batch.designs import parse_vary

    varied = [parse_vary(text) for text in vary]
    options = build_options(params, None)
    result = run_sweep(list(programs), machine_name, varied, out, options, workers=workers, scheduler=scheduler,
                       progress=not quiet)
    report_end(result, out, quiet)
