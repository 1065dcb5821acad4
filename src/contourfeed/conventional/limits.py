"""Constant limits of the conventional methods, and how they are derived from the model.

A conventional controller limits every tool-space axis (X Y Z A B C; LinuxCNC's
``MAX_VELOCITY`` / ``MAX_ACCELERATION`` per axis) or every actuator by a constant. For a PKM
these constants must hold at every position of the working volume and for every combination
of axis motions the controller may command, so they are the worst case of the model.

``conventional_tool`` (:func:`tool_limits`)
    If the machine definition gives tool-space axis limits (``ActuatorLimits.axis_velocity``
    and ``axis_acceleration``) they are used as they are. Otherwise they are derived over the
    working volume (``machine.working_volume``, home orientation held; see
    :class:`~contourfeed.conventional.grid.VolumeGrid`) for the *derived axes* (default X Y Z):

    1. single-axis figures: per axis j, the worst over the volume of the feed along +-e_j from
       the actuator speed limits and of the acceleration along +e_j and -e_j from standstill
       (force limits, gravity, Coulomb break-away friction);
    2. the velocity box ``|xd_j| <= V_j`` with ``V = lambda * V_single``: the largest lambda
       with ``sum_j |J_ij| V_j <= speed_i`` (the box's worst vertex) for every actuator at every
       sample;
    3. the acceleration box ``|xdd_j| <= A_j`` with ``A = mu * A_single``: the largest mu such
       that for every actuator at every sample, for *every* velocity in the velocity box and
       every acceleration in the acceleration box, ``|tau_i| <= force_i``, where
       ``tau = g + M xdd + Q(xd) + viscous * J xd + coulomb * sign(J xd)``. The acceleration
       term's worst case is the box vertex ``sum_j |M_ij| A_j``; the velocity terms' exact
       extremes over the box come from the face enumeration of
       :func:`~contourfeed.conventional.worstcase.quadratic_box_extrema`; Coulomb friction is
       taken at its worst, ``+-coulomb_i``, for every actuator the derived axes move. Where
       the machine has actuator acceleration limits, ``sum_j |J_ij| A_j + max |Jdot xd|_i`` must
       keep them too.

    Axes that are not derived get the limit 0: the derivation guarantees nothing for them, so
    a conventional method must not move them.

``conventional_actuator`` (:func:`actuator_limits`)
    The actuator speed limit is the machine's; the acceleration limit is the machine's if it
    has one, else ``Aq = mu * reference`` (see :attr:`ActuatorConstantLimits.single_acceleration`)
    with the largest mu such that every motion of the derived axes the method allows,
    ``|qd| <= speed`` and ``|qdd| <= Aq``, keeps every force limit at every sample. With
    ``qd = J xd`` and ``qdd = J xdd + r(xd)`` (r = Jdot xd, quadratic in xd), write
    ``xdd = -J^+ r + delta``; then ``|J delta + P r| <= Aq`` (P projects orthogonally to the range
    of J) and

    - the speeds are those in the velocity polytope ``|J xd| <= speed`` for which ``P r(xd)`` lies
      in the projection of the box ``|u| <= Aq`` (a zonotope, tested exactly by its facets): at
      high speed the acceleration limit itself forbids motions whose centripetal actuator
      accelerations no pose acceleration can cancel;
    - delta lies in ``(mu + rho v^2)`` times the polytope ``|J delta| <= reference``
      (``rho = max_k |(P r_e)_k| / reference_k``, a safe enlargement, exact where P r = 0);
      its worst inertial force comes from that polytope's vertices;
    - ``tau = M delta + (Q - M J^+ r) + viscous qd + coulomb sign(qd) + g`` is bounded per
      velocity direction e (sampled: ``VELOCITY_DIRECTIONS`` on the sphere plus the speed
      polytope's vertex directions and the axes) exactly over the feasible speeds 0..v_max(e).

    On a Cartesian machine (r = 0, J = I) this is exact and gives the closed form.

The tool derivation is exact at each sample position (the actuator one up to the sampled
velocity directions); between samples the zoom of
:func:`~contourfeed.conventional.worstcase.refine_minimum` searches for lower values.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from contourfeed.errors import ConfigurationError
from contourfeed.machines.base import FloatArray, Machine
from contourfeed.machines.capability import max_acceleration_from_standstill, max_feed_from_speed_limit
from contourfeed.conventional.grid import POINTS_PER_AXIS, VolumeGrid, volume_grid
from contourfeed.conventional.worstcase import quadratic_box_extrema, refine_minimum, velocity_quadratic

AXES = "XYZABC"

#: Zoom between grid samples (worst samples kept, levels) for the tool and actuator limits.
TOOL_ZOOM = (8, 4)
ACTUATOR_ZOOM = (2, 3)


def _zoom_text(zoom: tuple[int, int]) -> str:
    return (f"plus a zoom around the {zoom[0]} worst samples ({zoom[1]} levels of 5^3 local points spanning "
            "one step either side, halving the step)")
_UNIT_V = ("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
_UNIT_A = ("m/s^2", "m/s^2", "m/s^2", "rad/s^2", "rad/s^2", "rad/s^2")


@dataclass(frozen=True)
class ToolLimits:
    """Constant tool-space axis limits of the ``conventional_tool`` method.

    Attributes
    ----------
    velocity : (6,) array
        Axis velocity limits X Y Z (m/s) and A B C (rad/s).
    acceleration : (6,) array
        Axis acceleration limits X Y Z (m/s^2) and A B C (rad/s^2).
    source : str
        ``"machine file"`` or ``"derived"``.
    axes : str
        The axes the limits were derived for (others are 0), e.g. ``"XYZ"``.
    single_velocity : (6,) array
        Per-axis single-direction figures: worst feed along +-e_j over the volume (m/s,
        rad/s); NaN for axes not derived or when taken from the machine file.
    single_acceleration_plus, single_acceleration_minus : (6,) arrays
        Worst acceleration from standstill along +e_j and -e_j (m/s^2, rad/s^2); NaN likewise.
    velocity_scale, acceleration_scale : float
        lambda and mu of the derivation (the box is the scaled single-axis figures).
    grid : VolumeGrid or None
    worst_velocity_position, worst_acceleration_position : (3,) arrays or None
        Where lambda and mu are attained, m.
    """

    velocity: FloatArray
    acceleration: FloatArray
    source: str
    axes: str
    single_velocity: FloatArray
    single_acceleration_plus: FloatArray
    single_acceleration_minus: FloatArray
    velocity_scale: float = float("nan")
    acceleration_scale: float = float("nan")
    grid: VolumeGrid | None = None
    worst_velocity_position: FloatArray | None = None
    worst_acceleration_position: FloatArray | None = None

    def describe(self) -> str:
        """The method, grid and values as printable text."""
        lines = [f"conventional_tool limits ({self.source})"]
        if self.source == "derived":
            lines += [f"  grid: {self.grid.describe()}, {_zoom_text(TOOL_ZOOM)}",
                      f"  derived axes: {' '.join(self.axes)} (others 0: not to be moved)",
                      f"  velocity box = {self.velocity_scale:.4f} x single-axis feeds (worst vertex at "
                      f"{_mm(self.worst_velocity_position)})",
                      f"  acceleration box = {self.acceleration_scale:.4f} x single-axis accelerations from "
                      f"standstill, at any velocity in the box (worst at {_mm(self.worst_acceleration_position)})"]
        lines.append("  axis   single feed   single acc +   single acc -   box velocity   box acceleration")
        for j, axis in enumerate(AXES):
            factor = 60.0 if j < 3 else 1.0
            unit = "m/min" if j < 3 else "rad/s"
            lines.append(f"  {axis}   {self.single_velocity[j] * factor:8.2f} {unit:5s}  "
                         f"{self.single_acceleration_plus[j]:8.3f}  {self.single_acceleration_minus[j]:12.3f}   "
                         f"{self.velocity[j] * factor:8.2f} {unit:5s}  {self.acceleration[j]:8.3f} {_UNIT_A[j]}")
        return "\n".join(lines)


@dataclass(frozen=True)
class ActuatorConstantLimits:
    """Constant actuator limits of the ``conventional_actuator`` method.

    Attributes
    ----------
    speed : (n,) array
        Actuator speed limits, m/s (rad/s).
    acceleration : (n,) array
        Actuator acceleration limits, m/s^2 (rad/s^2).
    source : str
        ``"machine file"`` or ``"derived"``.
    actuator_names : tuple of str
    single_acceleration : (n,) array
        The reference shape the limits scale, m/s^2: where each actuator drives one derived
        axis, its worst acceleration from standstill over the volume; for coupled actuators
        (a PKM, where one cannot move alone) ``force_k / max(force)`` (1 m/s^2 for identical
        drives). NaN when the limits come from the machine file.
    acceleration_scale : float
        mu of the derivation.
    grid : VolumeGrid or None
    worst_position : (3,) array or None
        Where mu is attained, m.
    """

    speed: FloatArray
    acceleration: FloatArray
    source: str
    actuator_names: tuple[str, ...]
    single_acceleration: FloatArray
    acceleration_scale: float = float("nan")
    grid: VolumeGrid | None = None
    worst_position: FloatArray | None = None
    axes: str = ""

    def describe(self) -> str:
        """The method, grid and values as printable text."""
        lines = [f"conventional_actuator limits ({self.source})"]
        if self.source == "derived":
            lines += [f"  grid: {self.grid.describe()}, {_zoom_text(ACTUATOR_ZOOM)}",
                      f"  motions of the axes {' '.join(self.axes)}; velocity directions: {VELOCITY_DIRECTIONS} on "
                      "the sphere plus the speed polytope's vertices and the axes",
                      f"  acceleration = {self.acceleration_scale:.4g} x reference, for any motion within the "
                      f"actuator speed and acceleration limits (worst at {_mm(self.worst_position)})"]
        lines.append("  actuator      speed (m/s)  reference (m/s^2)  acceleration (m/s^2)")
        for k, name in enumerate(self.actuator_names):
            lines.append(f"  {name:10s} {self.speed[k]:12.4g}  {self.single_acceleration[k]:17.4g}  "
                         f"{self.acceleration[k]:20.4g}")
        return "\n".join(lines)


def _mm(position: FloatArray | None) -> str:
    if position is None:
        return "-"
    return "(" + ", ".join(f"{v * 1e3:.1f}" for v in position) + ") mm"


def _evaluate(machine: Machine, x: FloatArray, xd: FloatArray, xdd: FloatArray) -> FloatArray:
    """Inverse dynamics without friction for stacked motions (K, N, 6) -> (K, N, n)."""
    if getattr(machine, "accepts_stacked_motion", False):
        return machine.inverse_dynamics(x, xd, xdd, friction=False)
    return np.stack([machine.inverse_dynamics(x, v, a, friction=False) for v, a in zip(xd, xdd)])


def _actuator_acceleration(machine: Machine, x: FloatArray, xd: FloatArray) -> FloatArray:
    """Actuator accelerations (K, N, n) at pose acceleration 0 for stacked velocities xd (K, N, 6)."""
    zero = np.zeros_like(xd)
    if getattr(machine, "accepts_stacked_motion", False):
        return np.asarray(machine.actuator_motion(x, xd, zero)[2])
    return np.stack([machine.actuator_motion(x, v, a)[2] for v, a in zip(xd, zero)])


def _axis_indices(axes: str) -> list[int]:
    axes = axes.upper()
    if not axes or any(a not in AXES for a in axes) or len(set(axes)) != len(axes):
        raise ConfigurationError(f"derived axes must be distinct letters of {AXES}, got {axes!r}")
    return sorted(AXES.index(a) for a in axes)


def tool_limits(machine: Machine, *, axes: str = "XYZ", points_per_axis: int = POINTS_PER_AXIS,
                derive: bool = False) -> ToolLimits:
    """The ``conventional_tool`` limits: from the machine file if it has them, else derived.

    Parameters
    ----------
    machine : Machine
    axes : str
        Tool-space axes to derive limits for (letters of ``XYZABC``); the others get 0.
    points_per_axis : int
        Grid samples per axis of the working volume.
    derive : bool
        Derive even when the machine file gives tool-space axis limits.
    """
    given = machine.limits
    if not derive and (given.axis_velocity is None) != (given.axis_acceleration is None):
        missing = "axis_acceleration" if given.axis_acceleration is None else "axis_velocity"
        raise ConfigurationError(f"{machine.name}: the machine gives tool-space axis limits without {missing}; "
                                 "give both, or neither to derive them from the model")
    if not derive and given.axis_velocity is not None and given.axis_acceleration is not None:
        nan = np.full(6, np.nan)
        return ToolLimits(np.array(given.axis_velocity, float), np.array(given.axis_acceleration, float),
                          "machine file", AXES, nan, nan, nan)
    return derive_tool_limits(machine, axes=axes, points_per_axis=points_per_axis)


def derive_tool_limits(machine: Machine, *, axes: str = "XYZ", points_per_axis: int = POINTS_PER_AXIS) -> ToolLimits:
    """Derive the largest safe constant tool-space axis limits (see the module docstring)."""
    index = _axis_indices(axes)
    grid = volume_grid(machine, points_per_axis)
    positions = grid.positions()
    x = grid.poses(positions)
    eye = np.eye(6)

    single_v, single_plus, single_minus = (np.full(6, np.nan) for _ in range(3))
    for j in index:
        single_v[j] = np.min(max_feed_from_speed_limit(machine, x, eye[j]))
        single_plus[j] = np.min(max_acceleration_from_standstill(machine, x, eye[j]))
        single_minus[j] = np.min(max_acceleration_from_standstill(machine, x, -eye[j]))
    ref_v = single_v[index]
    ref_a = np.minimum(single_plus, single_minus)[index]
    if not np.all(np.isfinite(ref_v)) or np.any(ref_a <= 0):
        raise ConfigurationError(f"{machine.name}: no positive acceleration from standstill holds over the whole "
                                 f"working volume along every derived axis ({axes}); shrink working_volume")
    speed = machine.limits.speed

    def velocity_scale(p: FloatArray) -> FloatArray:
        rate = np.abs(machine.jacobian(grid.poses(p))[:, :, index]) @ ref_v  # (N, n)
        with np.errstate(divide="ignore"):
            return np.min(np.where(rate > 0, speed / rate, np.inf), axis=1)

    lam, worst_v = refine_minimum(velocity_scale, positions, velocity_scale(positions),
                                  grid.lower, grid.upper, grid.step, keep=TOOL_ZOOM[0], levels=TOOL_ZOOM[1])
    velocity = lam * ref_v

    def acceleration_scale(p: FloatArray) -> FloatArray:
        return _tool_acceleration_scale(machine, grid.poses(p), index, velocity, ref_a)

    mu, worst_a = refine_minimum(acceleration_scale, positions, acceleration_scale(positions),
                                 grid.lower, grid.upper, grid.step, keep=TOOL_ZOOM[0], levels=TOOL_ZOOM[1])
    if not mu > 0:
        raise ConfigurationError(
            f"{machine.name}: at {_mm(worst_a)} the velocity terms and friction at the velocity box alone reach "
            "the force limit: no constant acceleration limit is safe; shrink working_volume")
    v6, a6 = np.zeros(6), np.zeros(6)
    v6[index], a6[index] = velocity, mu * ref_a
    return ToolLimits(v6, a6, "derived", "".join(AXES[j] for j in index), single_v, single_plus, single_minus,
                      float(lam), float(mu), grid, worst_v, worst_a)


def _tool_acceleration_scale(machine: Machine, x: FloatArray, index: list[int], velocity: FloatArray,
                             ref_a: FloatArray) -> FloatArray:
    """Pointwise largest mu (N,) such that the boxes keep every force (and acceleration) limit."""
    n_points, k = len(x), len(index)
    basis = np.zeros((n_points, k, 6))
    basis[:, np.arange(k), index] = 1.0
    zero = np.zeros((1, n_points, 6))
    g = _evaluate(machine, x, zero, zero)[0]
    inertia = _evaluate(machine, x, np.zeros((k, n_points, 6)), np.moveaxis(basis, 1, 0)) - g  # (k, N, n)
    inertia = np.moveaxis(inertia, 0, -1)  # (N, n, k)
    h = velocity_quadratic(lambda xd: _evaluate(machine, x, xd, np.zeros_like(xd)) - g, basis)
    jac = machine.jacobian(x)[:, :, index]  # (N, n, k)
    linear = machine.friction.viscous[:, None] * jac
    q_max, q_min = quadratic_box_extrema(h, linear, velocity)
    coulomb = machine.friction.coulomb * np.any(jac != 0, axis=2)
    force = machine.limits.force
    spread = np.abs(inertia) @ ref_a  # (N, n): acceleration term at the worst vertex for mu = 1
    with np.errstate(divide="ignore"):
        up = np.where(spread > 0, (force - g - q_max - coulomb) / spread, np.inf)
        down = np.where(spread > 0, (force + g + q_min - coulomb) / spread, np.inf)
    scale = np.minimum(up, down).min(axis=1)
    if machine.limits.acceleration is not None:
        hr = velocity_quadratic(lambda xd: _actuator_acceleration(machine, x, xd), basis)
        r_max, r_min = quadratic_box_extrema(hr, np.zeros_like(linear), velocity)
        rate = np.abs(jac) @ ref_a
        head = machine.limits.acceleration - np.maximum(r_max, -r_min)
        with np.errstate(divide="ignore"):
            scale = np.minimum(scale, np.where(rate > 0, head / rate, np.inf).min(axis=1))
    return scale


def actuator_limits(machine: Machine, *, axes: str = "XYZ", points_per_axis: int = POINTS_PER_AXIS,
                    derive: bool = False) -> ActuatorConstantLimits:
    """The ``conventional_actuator`` limits: speed from the machine; acceleration from the file or derived."""
    names = tuple(machine.actuator_names)
    if not derive and machine.limits.acceleration is not None:
        n = len(names)
        return ActuatorConstantLimits(np.array(machine.limits.speed, float), np.array(machine.limits.acceleration, float),
                                      "machine file", names, np.full(n, np.nan))
    return derive_actuator_limits(machine, axes=axes, points_per_axis=points_per_axis)


def _single_actuator_accelerations(machine: Machine, x: FloatArray) -> FloatArray:
    """Worst (over poses x) acceleration (n,) of each actuator alone from standstill.

    Actuator k alone (the others at rest, all six pose coordinates free) starts with
    ``qdd_k = +-a``: ``tau_i = g_i +- K_ik a +- coulomb_k [i = k]`` with the actuator-space
    inertia ``K = M J^+``; the largest a keeping every ``|tau_i| <= force_i``.
    """
    n_points = len(x)
    basis = np.moveaxis(np.linalg.pinv(machine.jacobian(x)), 2, 0)  # (n, N, 6): xdd of unit qdd_k
    zero = np.zeros((1, n_points, 6))
    g = _evaluate(machine, x, zero, zero)[0]
    inertia = np.moveaxis(_evaluate(machine, x, np.zeros_like(basis), basis) - g, 0, -1)  # (N, n_i, n_k)
    force, coulomb = machine.limits.force, machine.friction.coulomb
    eye = np.eye(len(force))
    single = np.full(len(force), np.inf)
    for sign in (1.0, -1.0):
        slope = sign * inertia
        offset = g[:, :, None] + sign * coulomb[:, None] * eye
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = np.where(slope > 0, (force[:, None] - offset) / slope,
                             np.where(slope < 0, (-force[:, None] - offset) / slope, np.inf))
        bound = np.where(np.abs(offset) > force[:, None], 0.0, bound)
        single = np.minimum(single, bound.min(axis=(0, 1)))
    return single


#: Bisection steps for the actuator acceleration scale (relative resolution 2^-24).
_BISECTION_STEPS = 24

#: Sampled velocity directions (Fibonacci sphere) of the actuator-limit derivation, to which
#: the directions of the speed polytope's vertices and of the axes are added.
VELOCITY_DIRECTIONS = 300

#: Poses per vectorised chunk of the actuator-limit derivation (bounds the scratch memory).
_CHUNK = 128


def _sphere(count: int) -> FloatArray:
    """``count`` nearly uniform unit vectors (count, 3) on the sphere (Fibonacci lattice)."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    phi = np.pi * (1.0 + 5.0 ** 0.5) * i
    rho = np.sqrt(1.0 - z * z)
    return np.stack((rho * np.cos(phi), rho * np.sin(phi), z), axis=1)


def _polytope_vertices(jac: FloatArray, bound: FloatArray) -> FloatArray:
    """Vertices (N, P, k) of ``|jac @ v| <= bound`` (jac (N, n, k), bound (n,)); NaN where not a vertex."""
    n_points, n, k = jac.shape
    out = []
    for active in itertools.combinations(range(n), k):
        block = jac[:, list(active), :]
        regular = np.abs(np.linalg.det(block)) > 1e-12 * np.max(np.abs(block), axis=(1, 2)) ** k
        inverse = np.linalg.inv(np.where(regular[:, None, None], block, np.eye(k)))
        for sides in itertools.product((1.0, -1.0), repeat=k):
            v = np.einsum("nij,j->ni", inverse, np.asarray(sides) * bound[list(active)])
            inside = regular & np.all(np.abs(np.einsum("nik,nk->ni", jac, v)) <= bound * (1 + 1e-9), axis=1)
            out.append(np.where(inside[:, None], v, np.nan))
    return np.stack(out, axis=1)


def _polytope_vertex_directions(jac: FloatArray, bound: FloatArray) -> FloatArray:
    """Unit directions (N, P, k) of the vertices of ``|jac @ v| <= bound`` (NaN where not a vertex)."""
    v = _polytope_vertices(jac, bound)
    norm = np.linalg.norm(v, axis=2, keepdims=True)
    return v / np.where(norm > 0, norm, np.nan)


def _zonotope_gauge(jac: FloatArray, single: FloatArray, y_full: FloatArray) -> FloatArray:
    """Gauge of the actuator accelerations ``y`` (N, D, n) that no pose acceleration can produce.

    A pose acceleration a of the derived axes gives actuator accelerations ``J_S a`` in the
    range of J_S; with ``qdd = J_S a + y`` and ``|qdd| <= mu single`` the component of y
    orthogonal to that range must lie in the projection of the box ``|u| <= single`` (a
    zonotope, scaled by mu). Returns the smallest mu (N, D) for which it does: the largest
    ratio over the zonotope's facet normals of ``|normal . W^T y| / support(normal)``.
    """
    n_points, n, k = jac.shape
    d = n - k
    if d == 0:
        return np.zeros(y_full.shape[:2])
    u, _, _ = np.linalg.svd(jac, full_matrices=True)
    w = u[:, :, k:]  # (N, n, d): orthonormal basis of the left null space
    y = np.einsum("nid,nci->ncd", w, y_full)  # (N, D, d)
    generators = w * single[None, :, None]  # (N, n, d): the zonotope's generators
    if d == 1:
        normals = np.ones((n_points, 1, 1))
    elif d == 2:
        normals = np.stack((-generators[..., 1], generators[..., 0]), axis=-1)
    elif d == 3:
        pairs = list(itertools.combinations(range(n), 2))
        normals = np.stack([np.cross(generators[:, i], generators[:, j]) for i, j in pairs], axis=1)
    else:
        raise ConfigurationError(f"actuator-limit derivation supports up to 3 more actuators than derived axes, got {d}")
    support = np.abs(np.einsum("nmd,nkd->nmk", normals, generators)).sum(axis=2)  # (N, M)
    valid = support > 1e-12 * np.max(support, axis=1, keepdims=True)
    ratio = np.abs(np.einsum("nmd,ncd->ncm", normals, y)) / np.where(valid, support, 1.0)[:, None, :]
    return np.max(np.where(valid[:, None, :], ratio, 0.0), axis=2)


def _actuator_acceleration_scale(machine: Machine, x: FloatArray, index: list[int], single: FloatArray,
                                 directions: int = VELOCITY_DIRECTIONS) -> FloatArray:
    """Pointwise largest mu (N,) such that ``|qd| <= speed``, ``|qdd| <= mu single`` keep the forces."""
    return np.concatenate([_actuator_scale_chunk(machine, x[i:i + _CHUNK], index, single, directions)
                           for i in range(0, len(x), _CHUNK)])


def _actuator_scale_chunk(machine: Machine, x: FloatArray, index: list[int], single: FloatArray,
                          directions: int) -> FloatArray:
    n_points, k = len(x), len(index)
    force, speed = machine.limits.force, machine.limits.speed
    coulomb, viscous = machine.friction.coulomb, machine.friction.viscous
    basis = np.zeros((n_points, k, 6))
    basis[:, np.arange(k), index] = 1.0
    zero = np.zeros((1, n_points, 6))
    g = _evaluate(machine, x, zero, zero)[0]
    inertia = np.moveaxis(_evaluate(machine, x, np.zeros((k, n_points, 6)), np.moveaxis(basis, 1, 0)) - g, 0, -1)
    jac = machine.jacobian(x)[:, :, index]  # (N, n, k)
    h = velocity_quadratic(lambda xd: _evaluate(machine, x, xd, np.zeros_like(xd)) - g, basis)
    hr = velocity_quadratic(lambda xd: _actuator_acceleration(machine, x, xd), basis)
    # Directions: the sphere, the speed polytope's vertices (where linear terms peak), the axes.
    sphere = _sphere(directions) if k == 3 else np.zeros((0, k))
    axes = np.concatenate((np.eye(k), -np.eye(k)))
    e = np.concatenate((np.broadcast_to(np.concatenate((sphere, axes)), (n_points, len(sphere) + 2 * k, k)),
                        _polytope_vertex_directions(jac, speed)), axis=1)
    valid = np.all(np.isfinite(e), axis=2)
    e = np.nan_to_num(e)
    quad = np.einsum("ncj,nijl,ncl->nci", e, h, e)  # (N, D, n): velocity terms per unit speed^2
    centripetal = np.einsum("ncj,nijl,ncl->nci", e, hr, e)  # (N, D, n): Jdot e per unit speed^2
    rate = np.einsum("nij,ncj->nci", jac, e)  # (N, D, n): qd per unit speed
    # Pose acceleration a = -J^+ r v^2 + delta: the least-squares compensation of the centripetal
    # actuator accelerations r plus delta with |J delta + P r v^2| <= mu single (P: projection
    # orthogonal to the range of J_S). So delta lies in (mu + rho v^2) times the polytope
    # |J delta| <= single, rho = max_k |(P r)_k| / single_k, whose worst inertial force per unit
    # scale, inertial (N, n), comes from its vertices (exact at standstill).
    pinv = np.linalg.pinv(jac)  # (N, k, n)
    compensation = np.einsum("nil,ncl->nci", inertia @ pinv, centripetal)  # M J^+ r per unit speed^2
    residual = quad - compensation  # velocity terms after compensation, per unit speed^2
    orthogonal = centripetal - np.einsum("nij,njl,ncl->nci", jac, pinv, centripetal)
    rho = np.max(np.abs(orthogonal) / single, axis=2)  # (N, D)
    vertices = np.nan_to_num(_polytope_vertices(jac, single))  # NaN rows -> 0, harmless in a max of |.|
    inertial = np.max(np.abs(np.einsum("nik,npk->npi", inertia, vertices)), axis=1)  # (N, n)
    upper_quad = residual + rho[:, :, None] * inertial[:, None, :]
    lower_quad = residual - rho[:, :, None] * inertial[:, None, :]
    linear = viscous * rate
    gauge = np.where(valid, _zonotope_gauge(jac, single, centripetal), 0.0)  # v^2 gauge <= mu
    with np.errstate(divide="ignore"):
        v_speed = np.min(np.where(np.abs(rate) > 0, speed / np.abs(rate), np.inf), axis=2)  # (N, D)
    v_speed = np.where(valid, v_speed, 0.0)

    def turning(quad_coeff: FloatArray, largest: bool) -> tuple[FloatArray, FloatArray]:
        """Speed (N, D, n) of the interior extremum of quad_coeff v^2 + linear v (inf if none) and its value."""
        inward = quad_coeff < 0 if largest else quad_coeff > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            speed_at = np.where(inward, -linear / (2.0 * quad_coeff), np.inf)
            value = np.where(inward, -linear * linear / (4.0 * quad_coeff), 0.0)
        return np.where(speed_at > 0, speed_at, np.inf), value

    upper_turn, lower_turn = turning(upper_quad, True), turning(lower_quad, False)

    def extreme(quad_coeff: FloatArray, turn: tuple[FloatArray, FloatArray], top: FloatArray,
                largest: bool) -> FloatArray:
        """Max (or min) over v in [0, top] of quad_coeff v^2 + linear v, over directions (N, n)."""
        at_top = (quad_coeff * top + linear) * top
        if largest:
            return np.where(turn[0] <= top, turn[1], np.maximum(at_top, 0.0)).max(axis=1)
        return np.where(turn[0] <= top, turn[1], np.minimum(at_top, 0.0)).min(axis=1)

    def worst(mu: FloatArray) -> FloatArray:
        """Smallest force margin (N,) at scale mu over directions, speeds and actuators."""
        with np.errstate(divide="ignore", invalid="ignore"):
            reach = np.where(gauge > 0, np.sqrt(mu[:, None] / gauge), np.inf)
        top = np.minimum(v_speed, reach)[:, :, None]  # (N, D, 1): the largest feasible speed
        up = force - (g + mu[:, None] * inertial + extreme(upper_quad, upper_turn, top, True) + coulomb)
        down = (g - mu[:, None] * inertial + extreme(lower_quad, lower_turn, top, False) - coulomb) + force
        return np.minimum(up, down).min(axis=1)

    # An upper bound of mu: the standstill condition without friction, |g| + mu inertial <= force.
    with np.errstate(divide="ignore"):
        high = np.min(np.where(inertial > 0, (force - np.abs(g)) / inertial, np.inf), axis=1)
    high = np.where(np.isfinite(high), np.maximum(high, 0.0), 1e6)
    low = np.zeros(n_points)
    ok_low = worst(low) >= 0
    if np.all(worst(high) >= 0):
        return np.where(ok_low, high, 0.0)
    for _ in range(_BISECTION_STEPS):
        middle = 0.5 * (low + high)
        good = worst(middle) >= 0
        low, high = np.where(good, middle, low), np.where(good, high, middle)
    return np.where(ok_low, low, 0.0)


def derive_actuator_limits(machine: Machine, *, axes: str = "XYZ",
                           points_per_axis: int = POINTS_PER_AXIS) -> ActuatorConstantLimits:
    """Derive the largest safe constant actuator acceleration limits (see the module docstring)."""
    index = _axis_indices(axes)
    grid = volume_grid(machine, points_per_axis)
    positions = grid.positions()
    n = len(machine.actuator_names)
    if n == len(index):
        # Each actuator drives one derived axis: its own worst acceleration from standstill.
        single = _single_actuator_accelerations(machine, grid.poses(positions))
        if np.any(single <= 0) or not np.all(np.isfinite(single)):
            raise ConfigurationError(f"{machine.name}: some actuator cannot accelerate from standstill everywhere in "
                                     "the working volume; shrink working_volume")
    else:
        # Coupled actuators (a PKM): one actuator cannot move alone; the shape is 1 m/s^2 times
        # the force limit relative to the strongest drive (equal for identical drives).
        single = machine.limits.force / np.max(machine.limits.force)

    def scale(p: FloatArray) -> FloatArray:
        return _actuator_acceleration_scale(machine, grid.poses(p), index, single)

    mu, worst = refine_minimum(scale, positions, scale(positions), grid.lower, grid.upper, grid.step,
                                keep=ACTUATOR_ZOOM[0], levels=ACTUATOR_ZOOM[1])
    if not mu > 0:
        raise ConfigurationError(
            f"{machine.name}: at {_mm(worst)} the velocity terms and friction at the actuator speed limits alone "
            "reach the force limit: no constant actuator acceleration limit is safe")
    return ActuatorConstantLimits(np.array(machine.limits.speed, float), mu * single, "derived",
                                  tuple(machine.actuator_names), single, float(mu), grid, worst,
                                  "".join(AXES[j] for j in index))


__all__ = ["AXES", "ActuatorConstantLimits", "ToolLimits", "actuator_limits", "derive_actuator_limits",
           "derive_tool_limits", "tool_limits"]
