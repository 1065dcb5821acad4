"""The machine protocol: what every machine model offers the rest of the pipeline.

A machine is an immutable description (a frozen dataclass for the built-ins); its methods are
vectorised over N poses. Poses are ``(x, y, z, a, b, c)`` in m and rad: TCP position and
fixed-axis X-Y-Z angles, ``R = Rz(c) @ Ry(b) @ Rx(a)``; pose velocities and accelerations are
the time derivatives of these six coordinates.

Any object with the attributes and methods of :class:`Machine` can be used: the built-in
models (:mod:`contourfeed.machines.hexaglide`, :mod:`~contourfeed.machines.hexapod`,
:mod:`~contourfeed.machines.cartesian`) or a user's class.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import ConfigurationError, KinematicsError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def _frozen_array(values: object, shape: tuple[int, ...] | None = None) -> FloatArray:
    array = np.array(values, dtype=float)
    if shape is not None and array.shape != shape:
        raise ValueError(f"expected shape {shape}, got {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class ActuatorLimits:
    """Limits of the drives.

    Parameters
    ----------
    speed : (n,) array
        Actuator speed limit, m/s (rad/s for a rotary axis), symmetric.
    force : (n,) array
        Actuator force limit, N (N m for a rotary axis), symmetric.
    acceleration : (n,) array or None
        Optional actuator acceleration limit, m/s^2 (rad/s^2).
    axis_velocity : (6,) array or None
        Optional tool-space axis velocity limits for the conventional methods, in m/s for
        x, y, z and rad/s for a, b, c.
    axis_acceleration : (6,) array or None
        Optional tool-space axis acceleration limits (m/s^2, rad/s^2).
    travel_min, travel_max : (n,) array or None
        Optional actuator travel range, m (rad); a pose outside it is unreachable.
    jerk : (6,) array or None
        Optional tool jerk limit per axis X Y Z A B C, m/s^3 and rad/s^3 (``inf``: none).
    force_rate : (n,) array or None
        Optional limit of |d tau / dt| per actuator, N/s (N m/s), without the step Coulomb
        friction makes where an actuator reverses or starts.
    """

    speed: FloatArray
    force: FloatArray
    acceleration: FloatArray | None = None
    axis_velocity: FloatArray | None = None
    axis_acceleration: FloatArray | None = None
    travel_min: FloatArray | None = None
    travel_max: FloatArray | None = None
    jerk: FloatArray | None = None
    force_rate: FloatArray | None = None

    def __post_init__(self) -> None:
        for name in ("speed", "force", "acceleration", "axis_velocity", "axis_acceleration",
                     "travel_min", "travel_max", "jerk", "force_rate"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _frozen_array(value))


@dataclass(frozen=True)
class Friction:
    """Friction per actuator: ``coulomb * sign(qdot) + viscous * qdot``.

    Parameters
    ----------
    coulomb : (n,) array
        Coulomb friction force, N (N m); zero at ``qdot = 0`` (the paper's eq. 6).
    viscous : (n,) array
        Viscous friction coefficient, N s/m (N m s/rad).
    """

    coulomb: FloatArray
    viscous: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "coulomb", _frozen_array(self.coulomb))
        object.__setattr__(self, "viscous", _frozen_array(self.viscous))

    def force(self, qd: FloatArray) -> FloatArray:
        """Friction force (..., n) for actuator velocities ``qd`` (..., n)."""
        return self.coulomb * np.sign(qd) + self.viscous * qd


@dataclass(frozen=True)
class Box:
    """An axis-aligned box of TCP positions, m.

    Parameters
    ----------
    lower, upper : (3,) array
        Corners (x, y, z) in m.
    """

    lower: FloatArray
    upper: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "lower", _frozen_array(self.lower, (3,)))
        object.__setattr__(self, "upper", _frozen_array(self.upper, (3,)))

    def contains(self, points: FloatArray) -> BoolArray:
        """Whether each point (N, 3) lies in the box (bounds included)."""
        points = np.asarray(points, dtype=float)
        return np.all((points >= self.lower) & (points <= self.upper), axis=-1)


@runtime_checkable
class Machine(Protocol):
    """The machine protocol.

    Attributes
    ----------
    name : str
    actuator_names : tuple of str, length n
    limits : ActuatorLimits
    friction : Friction
    working_volume : Box
        TCP positions the conventional constant limits are derived over, m.
    home_pose : (6,) array
        A reachable, well-conditioned pose (m, rad).

    Methods (vectorised over N poses; x, xd, xdd of shape (N, 6))
    ---------------------------------------------------------------
    reachable(x) -> (N, n) bool
        Non-raising reachability mask per actuator (for workspace scans).
    inverse_kinematics(x) -> q (N, n)
        Raises :class:`KinematicsError` naming the actuator and the pose when unreachable.
    jacobian(x) -> J (N, n, 6)
        ``qdot = J @ xdot``.
    actuator_motion(x, xd, xdd) -> (q, qd, qdd), each (N, n)
        Actuator positions and their first two time derivatives.
    inverse_dynamics(x, xd, xdd, friction=True) -> tau (N, n)
        Actuator forces, gravity included; friction ``coulomb * sign(qd) + viscous * qd``.
    """

    name: str
    actuator_names: tuple[str, ...]
    limits: ActuatorLimits
    friction: Friction
    working_volume: Box
    home_pose: FloatArray

    def reachable(self, x: FloatArray) -> BoolArray: ...

    def inverse_kinematics(self, x: FloatArray) -> FloatArray: ...

    def jacobian(self, x: FloatArray) -> FloatArray: ...

    def actuator_motion(
        self, x: FloatArray, xd: FloatArray, xdd: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]: ...

    def inverse_dynamics(
        self, x: FloatArray, xd: FloatArray, xdd: FloatArray, friction: bool = True
    ) -> FloatArray: ...


def motion_and_forces(machine: Machine, x: FloatArray, xd: FloatArray,
                      xdd: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Actuator speeds, accelerations and forces without friction, each (N, n), at poses x
    (N, 6) with motions xd, xdd (N, 6): ``actuator_motion`` and ``inverse_dynamics(friction=False)``
    (the same numbers). A machine with a method of this name (the built-in ones) computes the
    actuator motion once for both; any other machine is asked twice."""
    combined = getattr(machine, "motion_and_forces", None)
    if combined is not None:
        return combined(x, xd, xdd)
    _, qd, qdd = machine.actuator_motion(x, xd, xdd)
    return qd, qdd, machine.inverse_dynamics(x, xd, xdd, friction=False)


def freeze_arrays(instance: object) -> None:
    """Make every numpy array attribute of a (frozen dataclass) machine read-only."""
    for name, value in vars(instance).items():
        if isinstance(value, np.ndarray):
            frozen = np.array(value, dtype=float if value.dtype.kind in "iuf" else value.dtype)
            frozen.setflags(write=False)
            object.__setattr__(instance, name, frozen)


def format_pose(pose: FloatArray) -> str:
    """A pose as ``(x, y, z) m, (a, b, c) deg`` for messages."""
    p = np.asarray(pose, dtype=float)
    angles = np.degrees(p[3:6])
    return (f"(x, y, z) = ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g}) m, "
            f"(a, b, c) = ({angles[0]:.6g}, {angles[1]:.6g}, {angles[2]:.6g}) deg")


def raise_unreachable(machine_name: str, actuator_names: tuple[str, ...], x: FloatArray,
                      ok: BoolArray, why: str = "") -> None:
    """Raise :class:`KinematicsError` for the first pose (row of ``x``) with a false ``ok``."""
    point, actuator = np.argwhere(~ok)[0]
    error = KinematicsError(
        f"{machine_name}: pose {point} {format_pose(x[point])} is unreachable for actuator "
        f"{actuator_names[actuator]!r}{': ' + why if why else ''}"
    )
    # for callers that rephrase the place (the path dynamics names block, line and s)
    error.actuator = actuator_names[actuator]  # type: ignore[attr-defined]
    error.reason = why  # type: ignore[attr-defined]
    raise error


def as_poses(x: FloatArray) -> FloatArray:
    """Poses as a float array (N, 6); one pose (6,) becomes (1, 6)."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != 6:
        raise ConfigurationError(f"poses must have shape (N, 6), got {x.shape}")
    return x


__all__ = [
    "ActuatorLimits", "Box", "Friction", "Machine", "as_poses", "format_pose",
    "freeze_arrays", "raise_unreachable",
]
