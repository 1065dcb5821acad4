"""Time-optimal path parameterisation: constraint rows, the exact solver, the feed profile.

``solve(s, rows, boundary) -> FeedProfile`` computes the time-optimal feed of the discretised
problem (see :mod:`contourfeed.topp.solver`) for rows built with the ``*_rows`` builders.
"""

from contourfeed.topp.constraints import (
    ConstraintRows,
    actuator_acceleration_rows,
    actuator_force_rows,
    actuator_speed_rows,
    axis_acceleration_rows,
    axis_velocity_rows,
    coulomb_terms,
    tool_feed_rows,
)
from contourfeed.topp.result import FeedProfile, Location
from contourfeed.topp.solver import BoundaryConditions, lattice_defects, solve

__all__ = [
    "ConstraintRows",
    "BoundaryConditions",
    "FeedProfile",
    "Location",
    "solve",
    "lattice_defects",
    "tool_feed_rows",
    "actuator_speed_rows",
    "actuator_force_rows",
    "actuator_acceleration_rows",
    "axis_velocity_rows",
    "axis_acceleration_rows",
    "coulomb_terms",
]
