"""``contourfeed machines [NAME]``: list the built-in machines, or print one definition with units."""

from __future__ import annotations

import click
import numpy as np

from contourfeed.machines.capability import max_acceleration_from_standstill, max_feed_from_speed_limit
from contourfeed.machines.definition import MachineDefinition, builtin_names, read_definition

AXES = {"+X": (1, 0, 0), "+Y": (0, 1, 0), "+Z": (0, 0, 1)}


def key_figures(definition: MachineDefinition) -> dict[str, str]:
    """Figures at the home pose: feed from the speed limit and acceleration from standstill per axis."""
    machine = definition.machine
    home = machine.home_pose[None, :]
    feed, accel = [], []
    for direction in AXES.values():
        e = np.r_[direction, 0.0, 0.0, 0.0]
        feed.append(60.0 * max_feed_from_speed_limit(machine, home, e)[0])
        accel.append(max_acceleration_from_standstill(machine, home, e)[0])
    return {
        "actuators": str(len(machine.actuator_names)),
        "feed X/Y/Z at home (m/min)": "/".join(f"{v:.0f}" for v in feed),
        "accel +X/+Y/+Z at home (m/s^2)": "/".join(f"{v:.1f}" for v in accel),
    }


def _value(value: object) -> str:
    if isinstance(value, np.ndarray):
        if value.ndim == 0:
            return f"{float(value):g}"
        return "[" + ", ".join(_value(item) for item in value) + "]"
    if isinstance(value, (float, np.floating)):
        return f"{float(value):g}"
    if isinstance(value, tuple):
        return ", ".join(map(str, value))
    return str(value)


@click.command("machines", epilog="Example: contourfeed machines hexaglide")
@click.argument("name", required=False)
def command(name: str | None) -> None:
    """List the built-in machines with their key figures, or print the definition NAME (a
    built-in name or a TOML file) with every value's unit.

    Key figures are taken at the home pose: the feed the actuator speed limits allow along
    X, Y and Z, and the acceleration from standstill the force limits allow (Coulomb friction
    to break away included).
    """
    if name is None:
        rows = []
        for builtin in builtin_names():
            definition = read_definition(builtin)
            rows.append({"name": builtin, "kind": definition.kind, **key_figures(definition),
                         "description": definition.description})
        headers = list(rows[0])
        widths = [max(len(h), *(len(r[h]) for r in rows)) for h in headers]
        click.echo("  ".join(h.ljust(w) for h, w in zip(headers, widths)).rstrip())
        for row in rows:
            click.echo("  ".join(row[h].ljust(w) for h, w in zip(headers, widths)).rstrip())
        return
    definition = read_definition(name)
    click.echo(f"# {definition.file}: {definition.description}")
    click.echo(f"# kind: {definition.kind}; " + "; ".join(f"{k}: {v}" for k, v in key_figures(definition).items()))
    for entry in definition.entries:
        unit = f" [{entry.unit}]" if entry.unit else ""
        click.echo(f"{entry.key} = {_value(entry.value)}{unit}  # {entry.meaning}")
