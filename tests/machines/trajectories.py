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


def driven(machine) -> np.ndarray:
    """(6,) mask of the pose coordinates the machine can move (a gantry without rotaries: x, y, z)."""
    mask = np.zeros(6, dtype=bool)
    mask[getattr(machine, "coordinate_indices", range(6))] = True
    return mask


def random_trajectory(machine, rng: np.random.Generator) -> SineTrajectory:
    """A random trajectory around the home pose, inside a quarter of the working volume."""
    half = 0.25 * (machine.working_volume.upper - machine.working_volume.lower)
    centre = np.array(machine.home_pose, dtype=float)
    amplitude = np.r_[half * rng.uniform(0.3, 1.0, 3), np.radians(rng.uniform(2, 6, 3))] * driven(machine)
    return SineTrajectory(centre, amplitude, rng.uniform(2.0, 6.0, 6), rng.uniform(0, 2 * np.pi, 6))


def random_poses(machine, rng: np.random.Generator, count: int, max_angle_deg: float = 8.0) -> np.ndarray:
    """Random poses (count, 6) in the working volume with rotations up to ``max_angle_deg``."""
    volume = machine.working_volume
    position = rng.uniform(volume.lower, volume.upper, (count, 3))
    angles = np.radians(rng.uniform(-max_angle_deg, max_angle_deg, (count, 3))) * driven(machine)[3:]
    return np.concatenate((position, angles), axis=1)


def with_rotary_axes(tmp_dir) -> str:
    """A cartesian definition with rotary A and C axes, written to ``tmp_dir``; returns its path."""
    from importlib import resources

    text = (resources.files("contourfeed.machines") / "data" / "cartesian.toml").read_text()
    text = text.replace('names = ["X", "Y", "Z"]', 'names = ["X", "Y", "Z", "A", "C"]')
    text = text.replace("[6000.0, 3000.0, 2000.0]", "[6000.0, 3000.0, 2000.0, 300.0, 300.0]")
    text = text.replace("[0.5, 0.5, 0.4]", "[0.5, 0.5, 0.4, 6.0, 10.0]")
    text = text.replace("[-0.5, -0.4, -0.3]", "[-0.5, -0.4, -0.3, -2.0, -7.0]")
    text = text.replace("[0.5, 0.4, 0.3]  ", "[0.5, 0.4, 0.3, 2.0, 7.0]")
    text = text.replace("[150.0, 80.0, 50.0]", "[150.0, 80.0, 50.0, 5.0, 5.0]")
    text = text.replace("[300.0, 150.0, 100.0]", "[300.0, 150.0, 100.0, 2.0, 2.0]")
    text += '\n[rotary]\naxes = ["A", "C"]\ninertia = [0.8, 1.5]\n'
    path = tmp_dir / "cartesian_ac.toml"
    path.write_text(text)
    return str(path)
