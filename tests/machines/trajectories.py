"""Smooth analytic test trajectories in pose space (translation and rotation)."""

from __future__ import annotations

import numpy as np


class SineTrajectory:
    """x(t) = centre + amplitude * sin(frequency * t + phase), per pose coordinate.

    Parameters are (6,) arrays in m, rad, rad/s.
    """

    def __init__(self, centre, amplitude, frequency, phase) -> None:
        self.centre, self.amplitude = np.asarray(centre, float), np.asarray(amplitude, float)
        self.frequency, self.phase = np.asarray(frequency, float), np.asarray(phase, float)

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Poses, velocities, accelerations (N, 6) at times t (N,)."""
        arg = np.multiply.outer(np.atleast_1d(t), self.frequency) + self.phase
        a, w = self.amplitude, self.frequency
        return self.centre + a * np.sin(arg), a * w * np.cos(arg), -a * w * w * np.sin(arg)


def random_trajectory(machine, rng: np.random.Generator, rotation: bool = True) -> SineTrajectory:
    """A random trajectory around the home pose, inside a quarter of the working volume."""
    half = 0.25 * (machine.working_volume.upper - machine.working_volume.lower)
    centre = np.array(machine.home_pose, dtype=float)
    amplitude = np.r_[half * rng.uniform(0.3, 1.0, 3), np.radians(rng.uniform(2, 6, 3)) * rotation]
    return SineTrajectory(centre, amplitude, rng.uniform(2.0, 6.0, 6), rng.uniform(0, 2 * np.pi, 6))


def random_poses(machine, rng: np.random.Generator, count: int, max_angle_deg: float = 8.0) -> np.ndarray:
    """Random poses (count, 6) in the working volume with rotations up to ``max_angle_deg``."""
    volume = machine.working_volume
    position = rng.uniform(volume.lower, volume.upper, (count, 3))
    angles = np.radians(rng.uniform(-max_angle_deg, max_angle_deg, (count, 3)))
    return np.concatenate((position, angles), axis=1)
