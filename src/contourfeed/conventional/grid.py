"""The sampling grid of the working volume over which the conventional limits must hold."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contourfeed.errors import KinematicsError
from contourfeed.machines.base import FloatArray, Machine, format_pose

#: Default samples per axis of the working volume (9^3 = 729 positions), before refinement.
POINTS_PER_AXIS = 9


@dataclass(frozen=True)
class VolumeGrid:
    """A regular grid of TCP positions over the working volume at one fixed orientation.

    Attributes
    ----------
    lower, upper : (3,) arrays
        The working volume's corners, m.
    points_per_axis : int
        Samples per axis (bounds included).
    orientation : (3,) array
        The platform orientation (a, b, c) held at every sample, rad (the machine's home
        orientation).
    """

    lower: FloatArray
    upper: FloatArray
    points_per_axis: int
    orientation: FloatArray

    @property
    def step(self) -> FloatArray:
        """Grid step per axis, m (3,)."""
        return (self.upper - self.lower) / max(self.points_per_axis - 1, 1)

    def positions(self) -> FloatArray:
        """TCP positions (P, 3) with P = points_per_axis^3, m."""
        axes = [np.linspace(self.lower[i], self.upper[i], self.points_per_axis) for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

    def poses(self, positions: FloatArray) -> FloatArray:
        """Poses (P, 6) at the grid's orientation for positions (P, 3)."""
        positions = np.asarray(positions, dtype=float)
        return np.concatenate((positions, np.broadcast_to(self.orientation, (len(positions), 3))), axis=1)

    def describe(self) -> str:
        lo, hi = self.lower * 1e3, self.upper * 1e3
        return (f"{self.points_per_axis}^3 regular grid over X {lo[0]:g}..{hi[0]:g}, Y {lo[1]:g}..{hi[1]:g}, "
                f"Z {lo[2]:g}..{hi[2]:g} mm at orientation (a, b, c) = "
                f"({', '.join(f'{v:g}' for v in np.degrees(self.orientation))}) deg")


def volume_grid(machine: Machine, points_per_axis: int = POINTS_PER_AXIS) -> VolumeGrid:
    """The grid of ``machine.working_volume`` at the home orientation; checks reachability.

    Raises
    ------
    KinematicsError
        A sample of the working volume is unreachable (naming the pose and the actuator).
    """
    if points_per_axis < 2:
        raise ValueError(f"points_per_axis must be at least 2, got {points_per_axis}")
    grid = VolumeGrid(np.asarray(machine.working_volume.lower, float), np.asarray(machine.working_volume.upper, float),
                      int(points_per_axis), np.asarray(machine.home_pose, float)[3:6].copy())
    poses = grid.poses(grid.positions())
    ok = machine.reachable(poses)
    if not ok.all():
        point, actuator = np.argwhere(~ok)[0]
        raise KinematicsError(f"{machine.name}: the working volume contains pose {format_pose(poses[point])}, "
                              f"unreachable for actuator {machine.actuator_names[actuator]!r}: fix working_volume "
                              "in the machine definition")
    return grid
