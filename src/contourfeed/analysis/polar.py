"""The maximum contour feed against direction at a point (the paper's Fig. 2).

At a TCP position (machine coordinates, m; the machine frame of its definition file) and the
home orientation, for directions ``e(theta) = cos(theta) e_u + sin(theta) e_v`` in a plane
(theta from the plane's first axis towards its second), the largest feed sd along a straight
line (x'' = 0) at constant speed (sdd = 0) that keeps

- every actuator speed limit: ``|J_i e| sd <= speed_i``, and
- every force limit: ``|b_i sd^2 + c_i sd + g_i + w_i| <= force_i`` with the path dynamics
  ``b = ID(x, e, 0) - g`` (velocity terms), ``c = viscous J e``, ``g = ID(x, 0, 0)`` and
  Coulomb friction ``w = coulomb sign(J e)``, for every speed from 0 up to sd (the feed is
  reached from rest at sdd = 0+ without a gap).

The conventional constant limits overlay the same polar plot: with axis velocity limits V the
feed along e is ``min_j V_j / |e_j|`` (a square in a plane of two linear axes).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contourfeed.analysis.scan import AXIS_LETTERS, plane_axes, scannable
from contourfeed.conventional.limits import ToolLimits
from contourfeed.dynamics.reduction import JACOBIAN_CONDITION_LIMIT
from contourfeed.errors import ConfigurationError, KinematicsError
from contourfeed.machines.base import FloatArray, Machine, format_pose
from contourfeed.files import atomic_open

#: Default number of directions over the full circle.
ANGLES = 720


@dataclass(frozen=True)
class PolarFeed:
    """Feed against direction at one point.

    Attributes
    ----------
    machine : str
    plane : str
    position : (3,) array
        TCP position, m.
    angle : (K,) array
        Direction angle theta, rad, uniformly over [0, 2 pi).
    speed_feed, force_feed : (K,) arrays
        Largest feed from the speed limits and from the force limits at sdd = 0, m/s.
    feed : (K,) array
        The model's feed, ``min(speed_feed, force_feed)``, m/s.
    conventional : (K,) array
        The conventional tool-space box's feed along each direction, m/s.
    single_axis : (K,) array
        The feed along each direction of the box of the per-axis single-direction figures
        (each holds alone, not in combination; NaN when the limits come from the machine
        file), m/s.
    """

    machine: str
    plane: str
    position: FloatArray
    angle: FloatArray
    speed_feed: FloatArray
    force_feed: FloatArray
    feed: FloatArray
    conventional: FloatArray
    single_axis: FloatArray

    @staticmethod
    def _area(radius: FloatArray) -> float:
        # Polar area 1/2 integral r^2 dtheta on the uniform periodic grid, in (m/min)^2.
        return float(0.5 * np.sum((60.0 * radius) ** 2) * (2.0 * np.pi / len(radius)))

    @property
    def model_area(self) -> float:
        """Area enclosed by the model's feed curve, (m/min)^2."""
        return self._area(self.feed)

    @property
    def conventional_area(self) -> float:
        """Area enclosed by the conventional box's feed curve, (m/min)^2."""
        return self._area(self.conventional)

    @property
    def single_axis_area(self) -> float:
        """Area enclosed by the single-axis figures' box, (m/min)^2 (NaN without them)."""
        return self._area(self.single_axis)

    @property
    def area_ratio(self) -> float:
        """model_area / conventional_area."""
        return self.model_area / self.conventional_area

    def feed_along(self, angle_deg: float) -> float:
        """The model's feed (m/min) at the grid direction nearest to ``angle_deg``."""
        k = int(np.argmin(np.abs(np.angle(np.exp(1j * (self.angle - np.radians(angle_deg)))))))
        return float(60.0 * self.feed[k])

    def write_csv(self, path: str | Path, *, force: bool = False) -> Path:
        """Rows ``angle_deg, feed_m_per_min, conventional_m_per_min, speed_feed_m_per_min,
        force_feed_m_per_min, single_axis_m_per_min`` (feeds in m/min; ``inf`` where a limit
        does not bind, ``nan`` where there is no single-axis figure)."""
        path = Path(path)
        with atomic_open(path, "w", force=force) as handle:
            writer = csv.writer(handle)
            writer.writerow(["angle_deg", "feed_m_per_min", "conventional_m_per_min", "speed_feed_m_per_min",
                             "force_feed_m_per_min", "single_axis_m_per_min"])
            for row in zip(np.degrees(self.angle), *(60.0 * a for a in (self.feed, self.conventional, self.speed_feed,
                                                                          self.force_feed, self.single_axis))):
                writer.writerow([f"{value:.9g}" for value in row])
        return path


def _first_crossing(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """Smallest s > 0 with ``a s^2 + b s + c = 0`` where ``c <= 0`` (feasible at 0); inf if none, 0 if c > 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = b * b - 4.0 * a * c
        root = np.sqrt(np.maximum(disc, 0.0))
        # Stable pair of roots: q = -(b + sign(b) root) / 2, s1 = q / a, s2 = c / q.
        q = -0.5 * (b + np.where(b >= 0, root, -root))
        s1 = np.where(a != 0, q / a, np.inf)
        s2 = np.where(q != 0, c / q, np.inf)
        linear = np.where(b > 0, -c / b, np.inf)
    roots = np.stack((s1, s2))
    roots = np.where((roots > 0) & np.isfinite(roots), roots, np.inf).min(axis=0)
    roots = np.where(a == 0, linear, np.where(disc < 0, np.inf, roots))
    return np.where(c > 0, 0.0, roots)


def polar_feed(machine: Machine, position: FloatArray, *, plane: str = "yz", angles: int = ANGLES,
               conventional: ToolLimits, condition_limit: float = JACOBIAN_CONDITION_LIMIT) -> PolarFeed:
    """The model's and the conventional method's feed against direction at ``position`` (3,) m.

    Raises
    ------
    KinematicsError
        The point is unreachable (naming the actuator) or near-singular.
    """
    iu, iv, _ = plane_axes(plane)
    position = np.asarray(position, dtype=float)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise ConfigurationError(f"position must be three finite numbers (m), got {position!r}")
    if angles < 8:
        raise ConfigurationError(f"angles must be at least 8, got {angles}")
    pose = np.r_[position, np.asarray(machine.home_pose, float)[3:6]][None, :]
    machine.inverse_kinematics(pose)  # raises KinematicsError naming the actuator
    if not scannable(machine, pose, condition_limit)[0]:
        raise KinematicsError(f"{machine.name}: pose {format_pose(pose[0])} is near-singular "
                              f"(Jacobian condition number > {condition_limit:g})")
    theta = 2.0 * np.pi * np.arange(angles) / angles
    e = np.zeros((angles, 6))
    e[:, iu], e[:, iv] = np.cos(theta), np.sin(theta)
    x = np.repeat(pose, angles, axis=0)
    rate = np.einsum("nij,nj->ni", machine.jacobian(x), e)  # q' per unit feed, (K, n)
    with np.errstate(divide="ignore"):
        speed_feed = np.min(np.where(np.abs(rate) > 0, machine.limits.speed / np.abs(rate), np.inf), axis=1)
    zero = np.zeros_like(x)
    g = machine.inverse_dynamics(x, zero, zero, friction=False)
    b = machine.inverse_dynamics(x, e, zero, friction=False) - g
    c = machine.friction.viscous * rate
    offset = g + machine.friction.coulomb * np.sign(rate)
    force = machine.limits.force
    upper = _first_crossing(b, c, offset - force)  # b s^2 + c s + offset <= force
    lower = _first_crossing(-b, -c, -offset - force)  # -(b s^2 + c s + offset) <= force
    force_feed = np.minimum(upper, lower).min(axis=1)
    return PolarFeed(machine.name, plane.lower(), position, theta, speed_feed, force_feed,
                     np.minimum(speed_feed, force_feed), _box_feed(conventional.velocity, e),
                     _box_feed(conventional.single_velocity, e))


def _box_feed(limits: FloatArray, e: FloatArray) -> FloatArray:
    """Feed (K,) along unit directions e (K, 6) inside the box ``|xd_j| <= limits_j``: ``min_j limits_j / |e_j|``."""
    moving = np.abs(e) > 1e-12
    with np.errstate(invalid="ignore"):
        ratio = np.where(moving, limits / np.where(moving, np.abs(e), 1.0), np.inf)
    return ratio.min(axis=1)


__all__ = ["AXIS_LETTERS", "PolarFeed", "polar_feed"]
