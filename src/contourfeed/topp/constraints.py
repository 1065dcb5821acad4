"""The standard constraint form of the feed optimisation and its builders.

Every limit becomes rows of one form, evaluated at both ends of every grid interval with that
interval's own geometry (one-sided at block joins)::

    lower <= a * u + b * v + c * sqrt(v) + d <= upper

with ``u`` = sdd on the interval (constant, 1/s^2 in path units: m/s^2) and ``v = sd**2`` at
the interval end (m^2/s^2).  Arrays have shape ``(N, 2, R)``: interval, end (0 = start,
1 = end), row.  The solver never knows which physical limit a row came from.

Coulomb friction at sd = 0
--------------------------
The Coulomb term ``coulomb * sign(q')`` vanishes where the actuator stands still (the paper's
eq. 6).  A row is the one-sided limit of the force *inside* its interval, where sd > 0 (an
interval traversed in finite time has sd > 0 everywhere inside, except possibly at its ends),
so the rows keep the Coulomb term with the interval's sign even where v = 0 at an end: that is
the force needed to start (or the force left when arriving) and exactly what the actuator must
deliver an instant after (before) the standstill.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contourfeed.errors import ConfigurationError

__all__ = [
    "ConstraintRows",
    "coulomb_terms",
    "tool_feed_rows",
    "actuator_speed_rows",
    "actuator_force_rows",
    "actuator_acceleration_rows",
    "axis_velocity_rows",
    "axis_acceleration_rows",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ConstraintRows:
    """Rows ``lower <= a u + b v + c sqrt(v) + d <= upper`` at both ends of every interval.

    Parameters
    ----------
    a, b, c, d, lower, upper : ndarray, shape (N, 2, R)
        Coefficients; ``lower`` may be ``-inf`` and ``upper`` ``+inf`` (one-sided rows).
    names : tuple of str, length R
        A name per row, e.g. ``"force[3]"`` or ``"tool_feed"`` (reported as the active limit).
    actuator : ndarray of int, shape (R,)
        Actuator index of each row, -1 for rows that do not come from an actuator.
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    lower: FloatArray
    upper: FloatArray
    names: tuple[str, ...]
    actuator: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))

    def __post_init__(self) -> None:
        shape = np.shape(self.a)
        if len(shape) != 3 or shape[1] != 2:
            raise ConfigurationError(f"constraint rows: a must have shape (N, 2, R), got {shape}")
        for name in ("a", "b", "c", "d", "lower", "upper"):
            value = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if value.shape != shape:
                raise ConfigurationError(
                    f"constraint rows: {name} has shape {value.shape}, expected {shape}"
                )
            object.__setattr__(self, name, value)
        if len(self.names) != shape[2]:
            raise ConfigurationError(
                f"constraint rows: {len(self.names)} names for {shape[2]} rows"
            )
        actuator = np.asarray(self.actuator, dtype=np.int64)
        if actuator.size == 0 and shape[2] > 0:
            actuator = np.full(shape[2], -1, np.int64)
        if actuator.shape != (shape[2],):
            raise ConfigurationError(
                f"constraint rows: actuator has shape {actuator.shape}, expected ({shape[2]},)"
            )
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "actuator", actuator)
        for name in ("a", "b", "c", "d"):
            if not np.all(np.isfinite(getattr(self, name))):
                bad = np.argwhere(~np.isfinite(getattr(self, name)))[0]
                raise ConfigurationError(
                    f"constraint rows: {name} is not finite at interval {bad[0]}, end {bad[1]},"
                    f" row {self.names[bad[2]]!r}"
                )
        if np.any(np.isnan(self.lower)) or np.any(np.isnan(self.upper)):
            raise ConfigurationError("constraint rows: NaN in lower/upper")
        if np.any(self.lower > self.upper):
            bad = np.argwhere(self.lower > self.upper)[0]
            raise ConfigurationError(
                f"constraint rows: lower > upper at interval {bad[0]}, end {bad[1]},"
                f" row {self.names[bad[2]]!r}"
            )
        if np.any(self.upper == -np.inf) or np.any(self.lower == np.inf):
            raise ConfigurationError("constraint rows: upper = -inf or lower = +inf")

    @property
    def n_intervals(self) -> int:
        """Number of grid intervals N."""
        return self.a.shape[0]

    @property
    def n_rows(self) -> int:
        """Number of rows R."""
        return self.a.shape[2]

    def __add__(self, other: ConstraintRows) -> ConstraintRows:
        """Stack the rows of two sets on the same grid."""
        if other.n_intervals != self.n_intervals:
            raise ConfigurationError(
                f"constraint rows: cannot join {self.n_intervals} and {other.n_intervals} intervals"
            )
        cat = lambda x, y: np.concatenate([x, y], axis=2)  # noqa: E731
        return ConstraintRows(
            cat(self.a, other.a),
            cat(self.b, other.b),
            cat(self.c, other.c),
            cat(self.d, other.d),
            cat(self.lower, other.lower),
            cat(self.upper, other.upper),
            self.names + other.names,
            np.concatenate([self.actuator, other.actuator]),
        )

    @staticmethod
    def stack(parts: list[ConstraintRows]) -> ConstraintRows:
        """Stack several row sets on the same grid (at least one)."""
        out = parts[0]
        for part in parts[1:]:
            out = out + part
        return out

    def evaluate(self, u: ArrayLike, v: ArrayLike) -> FloatArray:
        """Row values ``a u + b v + c sqrt(v) + d``, shape (N, 2, R).

        Parameters
        ----------
        u : array_like, shape (N,)
            sdd on every interval.
        v : array_like, shape (N + 1,)
            sd^2 at every grid point.
        """
        u = np.asarray(u, float)
        v = np.maximum(np.asarray(v, float), 0.0)
        vv = np.stack([v[:-1], v[1:]], axis=1)[:, :, None]
        return self.a * u[:, None, None] + self.b * vv + self.c * np.sqrt(vv) + self.d

    def violation(self, u: ArrayLike, v: ArrayLike) -> FloatArray:
        """Relative violation of every row, shape (N, 2, R) (<= 0 where the row holds).

        The violation is scaled by the row's magnitude ``1 + |bound| + |a u| + |b v| + ...``,
        so that it is a relative measure for rows of any unit.
        """
        u = np.asarray(u, float)
        v = np.maximum(np.asarray(v, float), 0.0)
        vv = np.stack([v[:-1], v[1:]], axis=1)[:, :, None]
        terms = (
            np.abs(self.a * u[:, None, None])
            + np.abs(self.b * vv)
            + np.abs(self.c * np.sqrt(vv))
            + np.abs(self.d)
        )
        value = self.evaluate(u, v)
        finite_up = np.where(np.isfinite(self.upper), self.upper, 0.0)
        finite_lo = np.where(np.isfinite(self.lower), self.lower, 0.0)
        scale = np.maximum(terms + np.maximum(np.abs(finite_up), np.abs(finite_lo)), 1e-300)
        over = np.where(np.isfinite(self.upper), value - self.upper, -np.inf)
        under = np.where(np.isfinite(self.lower), self.lower - value, -np.inf)
        return np.maximum(over, under) / scale


def _per_interval(values: ArrayLike, n_intervals: int, name: str) -> FloatArray:
    """Broadcast a per-interval (N,) or per-end (N, 2) array to (N, 2)."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n_intervals, float(arr))
    if arr.ndim == 1:
        arr = np.stack([arr, arr], axis=1)
    if arr.shape != (n_intervals, 2):
        raise ConfigurationError(f"{name}: expected shape ({n_intervals},) or ({n_intervals}, 2)")
    return arr


def _limits(limit: ArrayLike, n: int, name: str) -> FloatArray:
    arr = np.broadcast_to(np.asarray(limit, dtype=float), (n,)).copy()
    bad = np.flatnonzero(~(arr > 0))
    if bad.size:
        raise ConfigurationError(
            f"{name}[{bad[0]}] must be positive (got {arr[bad[0]]!r})"
        )
    return arr


def _names(prefix: str, n: int, names: list[str] | tuple[str, ...] | None) -> tuple[str, ...]:
    if names is None:
        return tuple(f"{prefix}[{j}]" for j in range(n))
    if len(names) != n:
        raise ConfigurationError(f"{prefix}: {len(names)} names for {n} actuators/axes")
    return tuple(f"{prefix}[{name}]" for name in names)


def coulomb_terms(dq: ArrayLike, coulomb: ArrayLike) -> FloatArray:
    """Coulomb friction ``coulomb_j * sign(q'_j)`` with the sign taken inside each interval.

    Parameters
    ----------
    dq : array_like, shape (N, 2, n)
        q'_j at both ends of every interval (actuator units per m of path).
    coulomb : array_like, shape (n,)
        Coulomb friction force of every actuator (N or N m).

    Returns
    -------
    ndarray, shape (N, 2, n)
        The same value at both ends of an interval: the sign of q' inside it, read from the sum
        of its end values (the grid has points where q' = 0, so inside an interval the sign is
        constant; an interval with q' = 0 at both ends does not move the actuator: zero).
    """
    dq = np.asarray(dq, dtype=float)
    sign = np.sign(dq[:, 0, :] + dq[:, 1, :])
    w = sign * np.asarray(coulomb, dtype=float)[None, :]
    return np.repeat(w[:, None, :], 2, axis=1)


def _rows(a, b, c, d, lower, upper, names, actuator) -> ConstraintRows:
    shape = np.shape(a)
    full = lambda x: np.broadcast_to(np.asarray(x, float), shape).copy()  # noqa: E731
    return ConstraintRows(full(a), full(b), full(c), full(d), full(lower), full(upper),
                          names, np.asarray(actuator, np.int64))


def tool_feed_rows(feed: ArrayLike, n_intervals: int | None = None) -> ConstraintRows:
    """Programmed tool feed: ``sd <= feed`` on every interval (both ends).

    Parameters
    ----------
    feed : array_like, shape (N,) or (N, 2)
        Largest path speed per interval (m/s), e.g. the programmed feed of its block.
    n_intervals : int, optional
        N, when ``feed`` is a scalar.
    """
    arr = np.asarray(feed, float)
    n = arr.shape[0] if arr.ndim else int(n_intervals or 0)
    f = _per_interval(arr, n, "tool feed")
    if np.any(~(f > 0)):
        k = int(np.argwhere(~(f > 0))[0][0])
        raise ConfigurationError(f"tool feed must be positive (interval {k}: {f[k].tolist()})")
    upper = (f**2)[:, :, None]
    zero = np.zeros_like(upper)
    return _rows(zero, np.ones_like(upper), zero, zero, -np.inf, upper, ("tool_feed",), [-1])


def actuator_speed_rows(
    dq: ArrayLike, speed: ArrayLike, names: list[str] | None = None
) -> ConstraintRows:
    """Actuator speed ``|q'_j| sd <= speed_j`` as ``q'_j^2 v <= speed_j^2``.

    Parameters
    ----------
    dq : array_like, shape (N, 2, n)
        q'_j at both ends of every interval.
    speed : array_like, shape (n,)
        Speed limit of every actuator (m/s or rad/s).
    """
    dq = np.asarray(dq, float)
    n = dq.shape[2]
    vmax = _limits(speed, n, "speed")
    zero = np.zeros_like(dq)
    return _rows(zero, dq**2, zero, zero, -np.inf, vmax**2, _names("speed", n, names), range(n))


def actuator_force_rows(
    m: ArrayLike,
    b: ArrayLike,
    g: ArrayLike,
    force: ArrayLike,
    *,
    c: ArrayLike | None = None,
    coulomb: ArrayLike | None = None,
    names: list[str] | None = None,
) -> ConstraintRows:
    """Actuator force ``|m sdd + b sd^2 + c sd + g + w| <= force``.

    Parameters
    ----------
    m, b, g : array_like, shape (N, 2, n)
        The paper's reduced dynamics at both ends of every interval (eq. 5-6), with that
        interval's geometry: inertia along the path m (N s^2/m per ...), centrifugal/Coriolis b,
        gravity g (N or N m).
    force : array_like, shape (n,)
        Force limit of every actuator.
    c : array_like, shape (N, 2, n), optional
        Viscous friction ``viscous_j * q'_j`` (multiplies sd = sqrt(v)).
    coulomb : array_like, shape (N, 2, n), optional
        Coulomb friction with the sign of q' inside the interval (see :func:`coulomb_terms`).
    """
    m = np.asarray(m, float)
    n = m.shape[2]
    fmax = _limits(force, n, "force")
    c = np.zeros_like(m) if c is None else np.asarray(c, float)
    w = np.zeros_like(m) if coulomb is None else np.asarray(coulomb, float)
    d = np.asarray(g, float) + w
    return _rows(m, b, c, d, -fmax, fmax, _names("force", n, names), range(n))


def actuator_acceleration_rows(
    dq: ArrayLike, ddq: ArrayLike, acceleration: ArrayLike, names: list[str] | None = None
) -> ConstraintRows:
    """Actuator acceleration ``|q' sdd + q'' sd^2| <= acceleration``.

    Parameters
    ----------
    dq, ddq : array_like, shape (N, 2, n)
        q' and q'' at both ends of every interval.
    acceleration : array_like, shape (n,)
        Acceleration limit of every actuator.
    """
    dq = np.asarray(dq, float)
    n = dq.shape[2]
    amax = _limits(acceleration, n, "acceleration")
    zero = np.zeros_like(dq)
    return _rows(dq, ddq, zero, zero, -amax, amax, _names("acceleration", n, names), range(n))


def axis_velocity_rows(
    dx: ArrayLike, velocity: ArrayLike, names: list[str] | None = None
) -> ConstraintRows:
    """Tool-space axis velocity ``|x'_i| sd <= velocity_i`` (conventional limits).

    Parameters
    ----------
    dx : array_like, shape (N, 2, 6)
        Pose derivative x' at both ends of every interval.
    velocity : array_like, shape (6,)
        Axis velocity limits (m/s, rad/s).
    """
    rows = actuator_speed_rows(dx, velocity, names or list("xyzabc")[: np.shape(dx)[2]])
    return ConstraintRows(rows.a, rows.b, rows.c, rows.d, rows.lower, rows.upper,
                          tuple(n.replace("speed", "axis_velocity") for n in rows.names),
                          np.full(rows.n_rows, -1))


def axis_acceleration_rows(
    dx: ArrayLike, ddx: ArrayLike, acceleration: ArrayLike, names: list[str] | None = None
) -> ConstraintRows:
    """Tool-space axis acceleration ``|x'_i sdd + x''_i sd^2| <= acceleration_i``.

    Parameters
    ----------
    dx, ddx : array_like, shape (N, 2, 6)
        x' and x'' at both ends of every interval.
    acceleration : array_like, shape (6,)
        Axis acceleration limits (m/s^2, rad/s^2).
    """
    rows = actuator_acceleration_rows(dx, ddx, acceleration,
                                      names or list("xyzabc")[: np.shape(dx)[2]])
    return ConstraintRows(rows.a, rows.b, rows.c, rows.d, rows.lower, rows.upper,
                          tuple(n.replace("acceleration", "axis_acceleration") for n in rows.names),
                          np.full(rows.n_rows, -1))
