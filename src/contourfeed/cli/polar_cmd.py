"""``contourfeed polar``: the maximum contour feed against direction at a point (Fig. 2)."""

from __future__ import annotations

from pathlib import Path

import click

from contourfeed.analysis.polar import ANGLES, polar_feed
from contourfeed.analysis.scan import parse_point_mm, plane_axes
from contourfeed.cli.options import machine_option
from contourfeed.conventional.limits import tool_limits
from contourfeed.errors import OutputError
from contourfeed.machines.definition import load_machine
from contourfeed.files import check_writable


@click.command("polar", epilog="\b\nExample: contourfeed polar --machine hexaglide --at 0,0,-1000 --plane yz --out figures")
@machine_option
@click.option("--at", "at", default=None, metavar="X,Y,Z",
              help="TCP position in mm, machine coordinates (the machine file's frame; for the Hexaglide X "
                   "along the rails, Z up, working-volume centre 0,0,-1000). Default: the home pose.")
@click.option("--plane", type=click.Choice(["yz", "xy", "xz"]), default="yz", show_default=True,
              help="Plane of the directions; angles run from its first axis towards its second.")
@click.option("--angles", type=click.IntRange(8, 100000), default=ANGLES, show_default=True,
              help="Directions over the full circle.")
@click.option("--force", is_flag=True, help="Replace existing CSV and PNG files.")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=Path("."),
              show_default=True, help="Folder for polar_<plane>.png and polar_<plane>.csv.")
def command(machine_name: str, at: str | None, plane: str, angles: int, force: bool, out: Path) -> None:
    """Maximum contour feed against direction in a plane at a point.

    The model's feed is the largest constant feed along a straight line in each direction that
    keeps every actuator speed limit and every force limit at zero path acceleration (velocity
    terms, gravity, Coulomb and viscous friction). The conventional method's constant
    tool-space axis limits (from the machine file, or derived over the working volume) are
    overlaid, with the per-axis single-direction figures for reference. Writes a PNG and a CSV
    (angle_deg, feed_m_per_min, conventional_m_per_min, ...) and prints both areas and their
    ratio.
    """
    machine = load_machine(machine_name)
    position = parse_point_mm(at) if at is not None else machine.home_pose[:3]
    plane_axes(plane)
    limits = tool_limits(machine)
    result = polar_feed(machine, position, plane=plane, angles=angles, conventional=limits)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{out}: cannot create the output folder ({error.strerror})") from None
    for target in (out / f"polar_{plane}.csv", out / f"polar_{plane}.png"):  # both or neither
        check_writable(target, force=force)
    csv_path = result.write_csv(out / f"polar_{plane}.csv", force=force)
    from contourfeed.report.plots import plot_polar  # matplotlib only when plotting

    png_path = plot_polar(result, out / f"polar_{plane}.png", force=force)
    names = plane.upper()
    click.echo(f"{machine.name}: feed against direction in the {names} plane at "
               f"({', '.join(f'{v * 1e3:g}' for v in position)}) mm")
    for angle in (0, 90, 180, 270):
        click.echo(f"  {angle:3d} deg: model {result.feed_along(angle):8.2f} m/min")
    click.echo(f"conventional limits ({limits.source}): "
               + ", ".join(f"{axis} {v * 60:.2f} m/min" for axis, v in zip("XYZ", limits.velocity[:3])))
    click.echo(f"model area        {result.model_area:12.6g} (m/min)^2")
    click.echo(f"conventional area {result.conventional_area:12.6g} (m/min)^2")
    click.echo(f"ratio             {result.area_ratio:12.4g}")
    click.echo(f"wrote {csv_path} and {png_path}")
