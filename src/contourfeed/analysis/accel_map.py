"""The maximum acceleration from standstill in one direction over a plane (the paper's Fig. 3).

At every point of a regular grid in a plane of machine coordinates (the machine frame of the
definition file; for the Hexaglide X along the rails, Z up, the working-volume centre at
(0, 0, -1) m), at the home orientation, the largest acceleration along the direction from
rest that keeps every actuator force limit (gravity and Coulomb break-away friction
included): :func:`contourfeed.machines.capability.max_acceleration_from_standstill`. Points the
machine cannot reach, or where its Jacobian is near-singular, are masked (NaN, ``mask`` False);
poses it reaches but cannot hold at rest (gravity alone exceeds a force limit,
:func:`contourfeed.machines.capability.held_at_rest`) have no acceleration either (NaN,
``held`` False) and are marked as such, never counted as 0.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contourfeed.analysis.scan import AXIS_LETTERS, plane_axes, scannable
from contourfeed.dynamics.reduction import JACOBIAN_CONDITION_LIMIT
from contourfeed.errors import ConfigurationError
from contourfeed.machines.base import BoolArray, FloatArray, Machine
from contourfeed.files import atomic_open
from contourfeed.machines.capability import held_at_rest, max_acceleration_from_standstill

#: Default grid points per in-plane axis.
RESOLUTION = 181

#: Default scan extent: the working volume's centre +- this many times its largest half-size.
EXTENT_FACTOR = 3.0


@dataclass(frozen=True)
class AccelerationMap:
    """Acceleration from standstill over a plane grid.

    Attributes
    ----------
    machine : str
    plane : str
        ``yz``, ``xy`` or ``xz``: u is its first axis, v its second.
    direction : (6,) array
        Unit pose direction; ``direction_label`` its name (``+y``).
    direction_label : str
    at : float
        Coordinate of the plane's normal axis, m.
    u, v : (nu,), (nv,) arrays
        Grid coordinates, m.
    acceleration : (nv, nu) array
        m/s^2 (rad/s^2 for a rotary direction); NaN where masked or not held at rest.
    mask : (nv, nu) bool array
        True where reachable and well conditioned.
    held : (nv, nu) bool array
        True where the pose can be held at rest (gravity within every force limit); False
        also where masked.
    """

    machine: str
    plane: str
    direction: FloatArray
    direction_label: str
    at: float
    u: FloatArray
    v: FloatArray
    acceleration: FloatArray
    mask: BoolArray
    held: BoolArray

    @property
    def axis_names(self) -> tuple[str, str]:
        """Names of the in-plane axes, e.g. ("y", "z")."""
        iu, iv, _ = plane_axes(self.plane)
        return AXIS_LETTERS[iu], AXIS_LETTERS[iv]

    @property
    def minimum(self) -> float:
        """Smallest acceleration over the reachable poses that can be held at rest, m/s^2 (NaN: none)."""
        return float(np.nanmin(self.acceleration)) if self.held.any() else float("nan")

    @property
    def maximum(self) -> float:
        """Largest acceleration over the reachable poses that can be held at rest, m/s^2 (NaN: none)."""
        return float(np.nanmax(self.acceleration)) if self.held.any() else float("nan")

    def argmax(self) -> tuple[float, float]:
        """(u, v) in m where the maximum is (NaN where no pose can be held at rest)."""
        if not self.held.any():
            return float("nan"), float("nan")
        row, col = np.unravel_index(np.nanargmax(self.acceleration), self.acceleration.shape)
        return float(self.u[col]), float(self.v[row])

    @property
    def not_held(self) -> BoolArray:
        """(nv, nu) True where the pose is reachable but cannot be held at rest."""
        return self.mask & ~self.held

    def write_csv(self, path: str | Path, *, force: bool = False) -> Path:
        """One row per grid point: ``<u>_mm, <v>_mm, acceleration_m_per_s2, held_at_rest``.

        The acceleration is empty where masked or not held at rest; ``held_at_rest`` is 1 or 0
        at reachable points and empty where masked.
        """
        path = Path(path)
        names = self.axis_names
        uu, vv = np.meshgrid(self.u, self.v)
        with atomic_open(path, "w", force=force) as handle:
            writer = csv.writer(handle)
            writer.writerow([f"{names[0]}_mm", f"{names[1]}_mm", "acceleration_m_per_s2", "held_at_rest"])
            for u, v, a, m, h in zip(uu.ravel(), vv.ravel(), self.acceleration.ravel(), self.mask.ravel(),
                                     self.held.ravel()):
                writer.writerow([f"{u * 1e3:.6g}", f"{v * 1e3:.6g}", "" if np.isnan(a) else f"{a:.9g}",
                                 (1 if h else 0) if m else ""])
        return path


def default_extent(machine: Machine, plane: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """The scan ranges (m) of the plane's two axes: the working volume's centre +- 3 x its largest half-size."""
    iu, iv, _ = plane_axes(plane)
    lower, upper = np.asarray(machine.working_volume.lower), np.asarray(machine.working_volume.upper)
    centre, half = 0.5 * (lower + upper), EXTENT_FACTOR * 0.5 * np.max(upper - lower)
    return (centre[iu] - half, centre[iu] + half), (centre[iv] - half, centre[iv] + half)


def acceleration_map(
    machine: Machine, direction: FloatArray, *, plane: str = "yz", at: float | None = None,
    u_range: tuple[float, float] | None = None, v_range: tuple[float, float] | None = None,
    resolution: int = RESOLUTION, direction_label: str = "", condition_limit: float = JACOBIAN_CONDITION_LIMIT,
) -> AccelerationMap:
    """Map the acceleration from standstill along ``direction`` over a plane.

    Parameters
    ----------
    machine : Machine
    direction : (6,) array
        Pose direction (normalised here).
    plane : str
        ``yz`` (default), ``xy`` or ``xz``.
    at : float, optional
        Coordinate of the normal axis, m; default the working volume's centre.
    u_range, v_range : (min, max) in m, optional
        Default :func:`default_extent`.
    resolution : int
        Grid points per axis.
    """
    iu, iv, normal = plane_axes(plane)
    e = np.asarray(direction, dtype=float)
    if e.shape != (6,) or not np.all(np.isfinite(e)) or not np.any(e):
        raise ConfigurationError(f"direction must be a non-zero (6,) vector, got {direction!r}")
    e = e / np.linalg.norm(e)
    if resolution < 2:
        raise ConfigurationError(f"resolution must be at least 2, got {resolution}")
    default_u, default_v = default_extent(machine, plane)
    u_range, v_range = u_range or default_u, v_range or default_v
    for name, (low, high) in (("u", u_range), ("v", v_range)):
        if not low < high:
            raise ConfigurationError(f"{name} range must be increasing, got {low!r}..{high!r}")
    if at is None:
        at = float(0.5 * (machine.working_volume.lower[normal] + machine.working_volume.upper[normal]))
    u = np.linspace(u_range[0], u_range[1], resolution)
    v = np.linspace(v_range[0], v_range[1], resolution)
    uu, vv = np.meshgrid(u, v)
    x = np.tile(np.asarray(machine.home_pose, float), (uu.size, 1))
    x[:, iu], x[:, iv], x[:, normal] = uu.ravel(), vv.ravel(), at
    mask = scannable(machine, x, condition_limit)
    if not mask.any():
        raise ConfigurationError(f"{machine.name}: no point of the {plane} plane at {AXIS_LETTERS[normal]} = "
                                 f"{at * 1e3:g} mm in the scanned range is reachable")
    held = np.zeros(uu.size, dtype=bool)
    held[mask] = held_at_rest(machine, x[mask])
    values = np.full(uu.size, np.nan)
    values[held] = max_acceleration_from_standstill(machine, x[held], e)
    return AccelerationMap(machine.name, plane.lower(), e, direction_label, float(at), u, v,
                           values.reshape(uu.shape), mask.reshape(uu.shape), held.reshape(uu.shape))
