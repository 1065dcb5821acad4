"""The Cartesian machine's definition-file reader (``machine.kind = "cartesian"``)."""

from __future__ import annotations

import numpy as np

from contourfeed.machines.cartesian import ROTARY, Cartesian
from contourfeed.machines.definition import Reader, read_common


def build(reader: Reader, name: str) -> Cartesian:
    """Build a :class:`Cartesian` from a definition (keys documented in data/cartesian.toml)."""
    masses = np.array([
        reader.number(f"stages.{axis}_mass", "kg", f"moving mass of the {axis.upper()} stage alone", sign="positive")
        for axis in "xyz"])
    raw = reader.raw("rotary.axes", False) or []
    if not isinstance(raw, list) or any(a not in ROTARY for a in raw) or list(raw) != sorted(set(raw)):
        raise reader.error("rotary.axes", f'expected distinct axes from "A", "B", "C" in that order, got {raw!r}')
    axes = tuple(raw)
    inertia = np.zeros(0)
    if axes:
        reader.record("rotary.axes", axes, "", "rotary axes driving the pose angles a, b, c")
        inertia = reader.array("rotary.inertia", (len(axes),), "kg m^2", "moment of inertia about each rotary axis",
                               sign="positive", scalar_ok=True)
    gravity = reader.number("environment.gravity", "m/s^2", "gravity along -Z", sign="nonnegative", default=9.81)
    return Cartesian(name=name, stage_masses=masses, rotary_axes=axes, rotary_inertia=inertia, gravity=gravity,
                     **read_common(reader, 3 + len(axes), rotary=bool(axes)))
