"""The conventional methods solved by the same time-optimal solver under constant limits.

Both methods use the model-based method's path, grid and corner/stop bounds; only the rows
differ (the solver never knows which physical limit a row came from):

``conventional_tool``
    the programmed feed, ``|x'_i| sd <= V_i`` and ``|x'_i sdd + x''_i sd^2| <= A_i`` for the
    tool-space axes X Y Z A B C (:func:`contourfeed.topp.axis_velocity_rows`,
    :func:`~contourfeed.topp.axis_acceleration_rows`) with the constants of
    :func:`contourfeed.conventional.tool_limits`;
``conventional_actuator``
    the programmed feed, ``|q'_j| sd <= speed_j`` and ``|q'_j sdd + q''_j sd^2| <= Aq_j``
    (:func:`~contourfeed.topp.actuator_speed_rows`,
    :func:`~contourfeed.topp.actuator_acceleration_rows`) with the constants of
    :func:`contourfeed.conventional.actuator_limits`.

Rows are evaluated at both ends of every interval with the interval's own segment (one-sided
at joins), as for the model-based rows. An axis with limit 0 (one the derivation did not cover)
gets its rows only where the path moves it, so such a path is infeasible rather than silently
moving an axis no limit protects.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.conventional import ActuatorConstantLimits, ToolLimits
from contourfeed.path.grid import Grid
from contourfeed.machines.base import Machine
from contourfeed.path import Path
from contourfeed.topp import (
    BoundaryConditions,
    ConstraintRows,
    FeedProfile,
    actuator_acceleration_rows,
    actuator_speed_rows,
    axis_acceleration_rows,
    axis_velocity_rows,
    solve,
    tool_feed_rows,
)

FloatArray = NDArray[np.float64]

AXIS_NAMES = ("x", "y", "z", "a", "b", "c")


def geometry_at_ends(path: Path, grid: Grid) -> tuple[FloatArray, FloatArray, FloatArray]:
    """x, x', x'' (each (N, 2, 6)) at both ends of every interval with its own segment."""
    s_ends, segment = grid.ends()
    x, dx, ddx = path.evaluate(s_ends.ravel(), np.repeat(segment, 2))
    shape = (grid.n_intervals, 2, 6)
    return x.reshape(shape), dx.reshape(shape), ddx.reshape(shape)


def conventional_tool_rows(path: Path, grid: Grid, limits: ToolLimits) -> ConstraintRows:
    """Feed, axis velocity and axis acceleration rows on ``grid``."""
    _, dx, ddx = geometry_at_ends(path, grid)
    moved = np.flatnonzero(np.any(dx != 0.0, axis=(0, 1)) | np.any(ddx != 0.0, axis=(0, 1)))
    names = [AXIS_NAMES[i] for i in moved]
    rows = [tool_feed_rows(path.segment_feeds[grid.segment]),
            axis_velocity_rows(dx[:, :, moved], limits.velocity[moved], names),
            axis_acceleration_rows(dx[:, :, moved], ddx[:, :, moved], limits.acceleration[moved], names)]
    return ConstraintRows.stack(rows)


def actuator_slopes(machine: Machine, path: Path, grid: Grid) -> tuple[FloatArray, FloatArray]:
    """q' and q'' (each (N, 2, n)) at both ends of every interval (sd = 1, sdd = 0)."""
    x, dx, ddx = geometry_at_ends(path, grid)
    flat = lambda a: a.reshape(-1, 6)  # noqa: E731
    _, dq, ddq = machine.actuator_motion(flat(x), flat(dx), flat(ddx))
    n = len(machine.actuator_names)
    return np.asarray(dq).reshape(grid.n_intervals, 2, n), np.asarray(ddq).reshape(grid.n_intervals, 2, n)


def conventional_actuator_rows(machine: Machine, path: Path, grid: Grid,
                               limits: ActuatorConstantLimits) -> ConstraintRows:
    """Feed, actuator speed and actuator acceleration rows on ``grid``."""
    dq, ddq = actuator_slopes(machine, path, grid)
    names = list(machine.actuator_names)
    return ConstraintRows.stack([tool_feed_rows(path.segment_feeds[grid.segment]),
                                 actuator_speed_rows(dq, limits.speed, names),
                                 actuator_acceleration_rows(dq, ddq, limits.acceleration, names)])


def solve_with_rows(grid: Grid, rows: ConstraintRows, boundary: BoundaryConditions) -> FeedProfile:
    """The time-optimal feed under ``rows`` with the model-based method's boundary conditions."""
    return solve(grid.s, rows, boundary, curves=False)
