"""Planes, directions and the non-raising reachability mask used by the workspace scans."""

from __future__ import annotations

import re

import numpy as np

from contourfeed.dynamics.reduction import JACOBIAN_CONDITION_LIMIT
from contourfeed.errors import ConfigurationError
from contourfeed.machines.base import BoolArray, FloatArray, Machine
from contourfeed.machines.linalg import condition_number

#: Plane name -> (first in-plane axis, second in-plane axis, normal axis), indices of x, y, z.
PLANES: dict[str, tuple[int, int, int]] = {"yz": (1, 2, 0), "xy": (0, 1, 2), "xz": (0, 2, 1)}

AXIS_LETTERS = "xyzabc"


def plane_axes(plane: str) -> tuple[int, int, int]:
    """(u, v, normal) axis indices of a plane name ``yz``, ``xy`` or ``xz``."""
    try:
        return PLANES[plane.lower()]
    except KeyError:
        raise ConfigurationError(f"plane must be one of {', '.join(PLANES)}, got {plane!r}") from None


def parse_direction(text: str) -> tuple[FloatArray, str]:
    """A direction ``+y``, ``-z``, ``x`` ... (or ``dx,dy,dz``) as a unit pose vector (6,) and a label."""
    spec = text.strip().lower()
    match = re.fullmatch(r"([+-]?)([xyzabc])", spec)
    e = np.zeros(6)
    if match:
        e[AXIS_LETTERS.index(match.group(2))] = -1.0 if match.group(1) == "-" else 1.0
        return e, (match.group(1) or "+") + match.group(2)
    try:
        parts = [float(p) for p in spec.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or not np.all(np.isfinite(parts)) or not np.any(parts):
        raise ConfigurationError(f"direction must be an axis with a sign (+x, -y, +z, +a ...) or a non-zero "
                                 f"vector dx,dy,dz, got {text!r}")
    e[:3] = np.asarray(parts) / np.linalg.norm(parts)
    return e, "(" + ",".join(f"{v:.4g}" for v in e[:3]) + ")"


def parse_point_mm(text: str, option: str = "--at") -> FloatArray:
    """``X,Y,Z`` in mm as a position (3,) in m."""
    try:
        parts = [float(p) for p in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or not np.all(np.isfinite(parts)):
        raise ConfigurationError(f"{option} must be X,Y,Z in mm (three numbers), got {text!r}")
    return np.asarray(parts) * 1e-3


def scannable(machine: Machine, x: FloatArray, condition_limit: float = JACOBIAN_CONDITION_LIMIT) -> BoolArray:
    """Non-raising mask (N,): every actuator reaches the pose and the Jacobian is well conditioned.

    Parameters
    ----------
    machine : Machine
    x : (N, 6) poses, m and rad.
    condition_limit : float
        Largest admissible condition number of the Jacobian (Frobenius norm); the path
        dynamics' bound by default. Near-singular poses have meaningless limits.
    """
    ok = machine.reachable(x).all(axis=1)
    if ok.any():
        condition = condition_number(machine.jacobian(x[ok]))
        ok[np.flatnonzero(ok)] = condition <= condition_limit
    return ok
