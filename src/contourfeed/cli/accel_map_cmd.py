"""``contourfeed accel-map``: the maximum acceleration from standstill over a plane (Fig. 3)."""

from __future__ import annotations

from pathlib import Path

import click

from contourfeed.analysis.accel_map import RESOLUTION, acceleration_map
from contourfeed.analysis.scan import AXIS_LETTERS, parse_direction, plane_axes
from contourfeed.cli.options import machine_option
from contourfeed.errors import ConfigurationError, OutputError
from contourfeed.machines.definition import load_machine
from contourfeed.files import check_writable


def _range_mm(text: str | None, option: str) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        low, high = (float(p) * 1e-3 for p in text.split(","))
    except ValueError:
        raise ConfigurationError(f"{option} must be MIN,MAX in mm, got {text!r}") from None
    if not low < high:
        raise ConfigurationError(f"{option} must be increasing (MIN < MAX), got {text!r}")
    return low, high


@click.command("accel-map", epilog="\b\nExample: contourfeed accel-map --machine hexaglide --direction +y --plane yz "
                                   "--at 0 --out figures")
@machine_option
@click.option("--direction", default="+y", show_default=True,
              help="Direction of the acceleration: +x, -x, +y, -y, +z, -z (or a vector dx,dy,dz).")
@click.option("--plane", type=click.Choice(["yz", "xy", "xz"]), default="yz", show_default=True,
              help="Plane of machine coordinates to scan.")
@click.option("--at", "at", type=float, default=None, metavar="MM",
              help="Coordinate of the plane's normal axis in mm (X for yz). Default: the working volume's centre.")
@click.option("--u-range", default=None, metavar="MIN,MAX",
              help="Range of the plane's first axis in mm. Default: the working volume's centre +- 3 times its "
                   "largest half-size.")
@click.option("--v-range", default=None, metavar="MIN,MAX", help="Range of the plane's second axis in mm.")
@click.option("--resolution", type=click.IntRange(2, 2001), default=RESOLUTION, show_default=True,
              help="Grid points per axis.")
@click.option("--force", is_flag=True, help="Replace existing CSV and PNG files.")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=Path("."),
              show_default=True, help="Folder for accel_map_<direction>_<plane>.png and .csv.")
def command(machine_name: str, direction: str, plane: str, at: float | None, u_range: str | None,
            v_range: str | None, resolution: int, force: bool, out: Path) -> None:
    """Maximum acceleration from standstill in a direction over a plane.

    At each grid point (home orientation) the largest acceleration from rest along the
    direction that keeps every actuator force limit (gravity and Coulomb break-away friction
    included). Unreachable or near-singular points are masked: blank in the PNG, an empty
    acceleration field in the CSV (columns <u>_mm, <v>_mm, acceleration_m_per_s2,
    held_at_rest). Poses that cannot be held at rest (gravity alone exceeds a force limit) are
    grey in the PNG, held_at_rest 0 and no acceleration in the CSV. Prints the minimum and
    maximum over the poses that can be held.
    """
    machine = load_machine(machine_name)
    e, label = parse_direction(direction)
    plane_axes(plane)
    result = acceleration_map(machine, e, plane=plane, at=None if at is None else at * 1e-3,
                              u_range=_range_mm(u_range, "--u-range"), v_range=_range_mm(v_range, "--v-range"),
                              resolution=resolution, direction_label=label)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{out}: cannot create the output folder ({error.strerror})") from None
    stem = f"accel_map_{label.replace('+', 'p').replace('-', 'm')}_{plane}"
    if not label[1:].isalpha():
        stem = f"accel_map_vector_{plane}"
    for target in (out / f"{stem}.csv", out / f"{stem}.png"):  # both or neither
        check_writable(target, force=force)
    csv_path = result.write_csv(out / f"{stem}.csv", force=force)
    from contourfeed.report.plots import plot_acceleration_map  # matplotlib only when plotting

    png_path = plot_acceleration_map(result, out / f"{stem}.png", force=force)
    u_name, v_name = result.axis_names
    where = result.argmax()
    normal = AXIS_LETTERS[plane_axes(plane)[2]].upper()
    click.echo(f"{machine.name}: acceleration from standstill along {label} over the {plane.upper()} plane at "
               f"{normal} = {result.at * 1e3:g} mm ({int(result.mask.sum())} of {result.mask.size} points reachable, "
               f"{int(result.not_held.sum())} of them cannot be held at rest)")
    click.echo(f"min {result.minimum:.4g} m/s^2")
    click.echo(f"max {result.maximum:.4g} m/s^2 at {u_name.upper()} = {where[0] * 1e3:g} mm, "
               f"{v_name.upper()} = {where[1] * 1e3:g} mm")
    click.echo(f"wrote {csv_path} and {png_path}")
