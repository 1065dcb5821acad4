"""The Hexaglide's definition-file reader (``machine.kind = "hexaglide"``)."""

from __future__ import annotations

import numpy as np

from contourfeed.machines.definition import Reader, read_common, read_platform
from contourfeed.machines.hexaglide import Hexaglide


def build(reader: Reader, name: str) -> Hexaglide:
    """Build a :class:`Hexaglide` from a definition (keys documented in data/hexaglide.toml)."""
    n = 6
    branches = reader.array("geometry.branches", (n,), "", "branch sigma_i (+1: slider ahead of its joint in X)")
    if not np.all(np.abs(branches) == 1):
        raise reader.error("geometry.branches", f"each branch must be +1 or -1, got {branches.tolist()}")
    geometry = dict(
        strut_length=reader.number("geometry.strut_length", "m", "strut length L", sign="positive"),
        rails=reader.array("geometry.rails", (n, 2), "m", "rail of each strut, (y, z)"),
        platform_joints=reader.array("geometry.platform_joints", (n, 3), "m",
                                     "platform joint b_i in the platform frame"),
        branches=branches,
        tcp=reader.array("geometry.tcp", (3,), "m", "TCP in the platform frame"),
    )
    platform = read_platform(reader)
    slider_mass = reader.number("sliders.mass", "kg", "slider mass (moves along X)", sign="positive")
    strut_mass = reader.number("struts.mass", "kg", "strut mass (uniform slender rod)", sign="positive")
    gravity = reader.number("environment.gravity", "m/s^2", "gravity along -Z", sign="nonnegative",
                            default=9.81)
    return Hexaglide(name=name, platform=platform, slider_mass=slider_mass, strut_mass=strut_mass,
                     gravity=gravity, **geometry, **read_common(reader, n))
