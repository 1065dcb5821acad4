"""``contourfeed demo``: the paper's example end to end on the built-in Hexaglide."""

from __future__ import annotations

import sys
from pathlib import Path

import click


@click.command("demo", epilog="Example: contourfeed demo --out contourfeed_demo")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=Path("contourfeed_demo"),
              show_default=True, help="Folder for the programs, figures (PNG + CSV) and reports.")
@click.option("--force", is_flag=True, help="Reuse an existing, non-empty folder (its files are replaced).")
def command(out: Path, force: bool) -> None:
    """Run the paper's example on the built-in Hexaglide and compare every method.

    The program (examples/paper_path.ngc) has program zero at the working-volume centre
    (0, 0, -1000) mm: a rapid to the start that ends at rest, then three feed blocks (-X line,
    quarter circle, -Y line). Writes the optimised program (CFPOLY feed polynomials, verified),
    report.json, report.html (self-contained), the polar feed, the acceleration map, the feed
    plot, the comparison plot and the actuator forces with and without jerk and force-rate
    limits (PNG with their CSV data), and prints the comparison table and the cost of smoothness.
    """
    from contourfeed.report.demo import run_demo

    def tick(step: str) -> None:
        if sys.stderr.isatty():
            click.echo(f"demo: {step} ...", err=True)

    result = run_demo(out, force=force, progress=tick)
    comparison = result.comparison
    opt = comparison.optimization
    click.echo(f"The paper's example on {opt.machine.name} (program zero at (0, 0, -1000) mm); "
               "feed blocks: the paper's path after the rapid")
    click.echo(comparison.table())
    if not opt.certified_optimal:
        click.echo(f"demo: warning: {opt.message}", err=True)
    if result.smoothness is not None:
        click.echo("cost of smoothness (cycle time under tool jerk / actuator force-rate limits):")
        for row in result.smoothness.rows:
            limits = [f"jerk {row.jerk:g} m/s^3"] if row.jerk is not None else []
            limits += [f"force rate {row.force_rate:g} N/s"] if row.force_rate is not None else []
            time_text = "infeasible" if row.duration_s is None else f"{row.duration_s:.4f} s (x{row.ratio:.3f})"
            click.echo(f"  {', '.join(limits) or 'none':<40} {time_text}")
    v = result.verification
    click.echo(f"optimised program {result.files['optimized_program']}: verified {'ok' if v.ok else 'FAILED'}, "
               f"executed {v.duration_s:.4f} s")
    click.echo(f"wrote {len(result.files)} files to {out} (report: {result.files['report_html']}) "
               f"in {result.seconds:.1f} s")
