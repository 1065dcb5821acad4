"""The hexapod's definition-file reader (``machine.kind = "hexapod"``)."""

from __future__ import annotations

from contourfeed.machines.definition import Reader, read_common, read_platform
from contourfeed.machines.hexapod import Hexapod


def build(reader: Reader, name: str) -> Hexapod:
    """Build a :class:`Hexapod` from a definition (keys documented in data/hexapod.toml)."""
    n = 6
    geometry = dict(
        base_joints=reader.array("geometry.base_joints", (n, 3), "m", "base joint B_i, world frame"),
        platform_joints=reader.array("geometry.platform_joints", (n, 3), "m",
                                     "platform joint b_i in the platform frame"),
        tcp=reader.array("geometry.tcp", (3,), "m", "TCP in the platform frame"),
    )
    platform = read_platform(reader)
    struts = dict(
        cylinder_mass=reader.number("struts.cylinder_mass", "kg", "cylinder mass (base side)", sign="positive"),
        cylinder_com=reader.number("struts.cylinder_com", "m",
                                   "cylinder centre of mass: distance from the base joint", sign="nonnegative"),
        cylinder_inertia=reader.number("struts.cylinder_inertia", "kg m^2",
                                       "cylinder transverse inertia about its centre of mass", sign="nonnegative"),
        piston_mass=reader.number("struts.piston_mass", "kg", "piston mass (platform side)", sign="positive"),
        piston_com=reader.number("struts.piston_com", "m",
                                 "piston centre of mass: distance from the platform joint", sign="nonnegative"),
        piston_inertia=reader.number("struts.piston_inertia", "kg m^2",
                                     "piston transverse inertia about its centre of mass", sign="nonnegative"),
    )
    gravity = reader.number("environment.gravity", "m/s^2", "gravity along -Z", sign="nonnegative",
                            default=9.81)
    return Hexapod(name=name, platform=platform, gravity=gravity, **geometry, **struts,
                   **read_common(reader, n))
