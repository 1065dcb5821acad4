"""Reduction of a machine's dynamics to the path parameter (the paper's eq. 4-6).

Along a path x(s) with x' = dx/ds and x'' = d2x/ds2, the pose velocity is ``x' sd`` and the
acceleration ``x'' sd^2 + x' sdd``. Inverse dynamics is linear in the acceleration and
quadratic in the velocity, so the actuator forces are

    tau = m(s) sdd + b(s) sd^2 + c(s) sd + g(s) + w(s)

with, from three inverse-dynamics evaluations without friction (DESIGN.md, toppra's trick):
``g = ID(x, 0, 0)``, ``m = ID(x, 0, x') - g``, ``b = ID(x, x', x'') - g`` (the velocity terms
are even in the velocity, so one evaluation at ``sd = +1`` gives b). Friction is added
analytically: viscous ``c = viscous * q'`` and Coulomb ``w = coulomb * sign(q')`` (a compiled
``path_terms`` may return both, computed with q'; numpy's sign, 0 where q' = 0). Coulomb
friction acts only where the path moves: **w applies where sd > 0 and is zero at sd = 0**
(eq. 6 of the paper), as :meth:`PathDynamics.force` does. The caller may give the sign of
the motion per sample (``friction_sign``): the solver evaluates both ends of a grid interval
with the sign of q' inside the interval.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contourfeed.errors import ConfigurationError, KinematicsError, SourceLocation
from contourfeed.machines.base import FloatArray, Machine, format_pose
from contourfeed.machines.linalg import jacobian_condition

#: Default bound on the Jacobian's condition number (Frobenius norm, SI units; the twist
#: Jacobian where the machine has one, see ``machines.linalg.jacobian_condition``): beyond it
#: a pose is treated as near-singular and every limit there as meaningless.
JACOBIAN_CONDITION_LIMIT = 1e4

#: Grid points per vectorised chunk of the generic route (bounds the scratch memory; keeps it
#: in cache). A machine's compiled ``path_terms`` (the Hexaglide's) runs on all points at once.
CHUNK = 2048


@dataclass(frozen=True)
class SampleContext:
    """Where each sample lies, to name the place in errors.

    Parameters
    ----------
    block : (N,) int array, optional
        Index of the motion (block) in the program.
    line : (N,) int array, optional
        Source line of the block.
    s : (N,) float array, optional
        Path parameter, m.
    file : str, optional
        The NC program's file name.
    """

    block: np.ndarray | None = None
    line: np.ndarray | None = None
    s: np.ndarray | None = None
    file: str | None = None

    def describe(self, k: int) -> str:
        parts = []
        if self.block is not None:
            parts.append(f"block {int(self.block[k])}")
        if self.line is not None:
            parts.append(f"line {int(self.line[k])}")
        if self.s is not None:
            parts.append(f"s = {float(self.s[k]):.6g} m")
        parts.append(f"sample {k}")
        return ", ".join(parts)

    def location(self, k: int) -> SourceLocation | None:
        if self.line is None and self.file is None:
            return None
        return SourceLocation(self.file, None if self.line is None else int(self.line[k]))


@dataclass(frozen=True)
class PathDynamics:
    """Actuator kinematics and the force reduction at N path samples (n actuators).

    Attributes
    ----------
    q, dq, ddq : (N, n) arrays
        Actuator positions q (m), q' = dq/ds (m/m), q'' = d2q/ds2 (1/m); rad for rotary axes.
    m, b, c, g, w : (N, n) arrays
        The reduction ``tau = m sdd + b sd^2 + c sd + g + w`` in N s^2/m, N s^2/m^2, N s/m, N, N
        (s in m): inertia along the path, centripetal/Coriolis, viscous friction
        (``viscous * q'``), gravity, Coulomb friction (applies where sd > 0 only).
    condition : (N,) array
        Condition number of the Jacobian (Frobenius norm) at each sample
        (:func:`contourfeed.machines.linalg.jacobian_condition`).
    actuator_names : tuple of str
    """

    q: FloatArray
    dq: FloatArray
    ddq: FloatArray
    m: FloatArray
    b: FloatArray
    c: FloatArray
    g: FloatArray
    w: FloatArray
    condition: FloatArray
    actuator_names: tuple[str, ...]

    def __post_init__(self) -> None:
        for name in ("q", "dq", "ddq", "m", "b", "c", "g", "w", "condition"):
            getattr(self, name).setflags(write=False)

    def force(self, sdd: FloatArray, sd: FloatArray) -> FloatArray:
        """Actuator forces (N, n) for path accelerations sdd (N,) (m/s^2) and speeds sd >= 0 (N,) (m/s).

        Coulomb friction w is applied where sd > 0 only (the paper's eq. 6).
        """
        sdd, sd = np.asarray(sdd, float)[:, None], np.asarray(sd, float)[:, None]
        return self.m * sdd + self.b * sd * sd + self.c * sd + self.g + np.where(sd > 0, self.w, 0.0)


def _check_inputs(x: FloatArray, dx: FloatArray, ddx: FloatArray) -> tuple[FloatArray, ...]:
    arrays = []
    for name, value in (("x", x), ("dx", dx), ("ddx", ddx)):
        value = np.asarray(value, dtype=float)
        if value.ndim != 2 or value.shape[1] != 6:
            raise ConfigurationError(f"path_dynamics: {name} must have shape (N, 6), got {value.shape}")
        if arrays and value.shape != arrays[0].shape:
            raise ConfigurationError(f"path_dynamics: {name} has shape {value.shape}, x has {arrays[0].shape}")
        if not np.isfinite(value).all():  # locate only on failure: one pass in the common case
            bad = ~np.isfinite(value).all(axis=1)
            raise ConfigurationError(f"path_dynamics: {name} is not finite at sample {int(np.argmax(bad))}")
        arrays.append(value)
    return tuple(arrays)


def _unreachable(machine: Machine, x: FloatArray, context: SampleContext, k: int) -> KinematicsError:
    """The error for sample k, naming the place, the pose and the actuator (with the model's reason)."""
    actuator = machine.actuator_names[int(np.argmin(machine.reachable(x[k:k + 1])[0]))]
    reason = ""
    try:
        machine.inverse_kinematics(x[k:k + 1])
    except KinematicsError as error:
        actuator = getattr(error, "actuator", actuator)
        reason = getattr(error, "reason", error.message)
    return KinematicsError(f"{context.describe(k)}: pose {format_pose(x[k])} is unreachable for actuator "
                           f"{actuator!r}{': ' + reason if reason else ''}", location=context.location(k))


def terms_from_inverse_dynamics(
    machine: Machine, x: FloatArray, dx: FloatArray, ddx: FloatArray
) -> dict[str, FloatArray]:
    """q, dq, ddq, m, b, g (N, n), condition (N,) and reachable (N, n) by the generic route.

    Three inverse-dynamics evaluations without friction, in one stacked call where the machine
    accepts (K, N, 6) motions: ``g = ID(x, 0, 0)``, ``m = ID(x, 0, x') - g``,
    ``b = ID(x, x', x'') - g``. Returns early (only ``reachable``) if a pose is unreachable.
    """
    reachable = machine.reachable(x)
    if not reachable.all():
        return {"reachable": reachable}
    zero = np.zeros_like(x)
    if getattr(machine, "accepts_stacked_motion", False):
        g, mg, bg = machine.inverse_dynamics(x, np.stack((zero, zero, dx)), np.stack((zero, dx, ddx)), friction=False)
    else:
        g, mg, bg = (machine.inverse_dynamics(x, v, a, friction=False) for v, a in ((zero, zero), (zero, dx), (dx, ddx)))
    q, dq, ddq = machine.actuator_motion(x, dx, ddx)
    return {"q": q, "dq": dq, "ddq": ddq, "m": mg - g, "b": bg - g, "g": g,
            "condition": jacobian_condition(machine, x), "reachable": reachable}


def path_dynamics(
    machine: Machine,
    x: FloatArray,
    dx: FloatArray,
    ddx: FloatArray,
    *,
    friction_sign: FloatArray | None = None,
    jacobian_condition_limit: float = JACOBIAN_CONDITION_LIMIT,
    context: SampleContext | None = None,
) -> PathDynamics:
    """The path dynamics at N samples of the path's geometry.

    Parameters
    ----------
    machine : Machine
    x, dx, ddx : (N, 6) arrays
        Pose x(s) (m, rad), x' = dx/ds and x'' = d2x/ds2 (s in m).
    friction_sign : (N, n) array of -1, 0, +1, optional
        Sign of the actuator motion for the Coulomb term; default ``sign(q')``.
    jacobian_condition_limit : float
        Largest admissible condition number of the Jacobian (Frobenius norm).
    context : SampleContext, optional
        Block, source line and s per sample, for error messages.

    Raises
    ------
    KinematicsError
        An unreachable pose or a near-singular Jacobian, naming the block, source line, s,
        the pose and (when unreachable) the actuator.
    """
    x, dx, ddx = _check_inputs(x, dx, ddx)
    context = context or SampleContext()
    n = len(machine.actuator_names)
    if friction_sign is not None:
        friction_sign = np.asarray(friction_sign, dtype=float)
        if friction_sign.shape != (len(x), n) or not np.isin(friction_sign, (-1.0, 0.0, 1.0)).all():
            raise ConfigurationError(f"path_dynamics: friction_sign must be an ({len(x)}, {n}) array of "
                                     f"-1, 0, +1, got shape {friction_sign.shape}")
    out = {name: np.empty((len(x), n)) for name in ("q", "dq", "ddq", "m", "b", "g")}
    condition = np.empty(len(x))
    compiled = getattr(machine, "path_terms", None)
    terms_of = compiled or (lambda *a: terms_from_inverse_dynamics(machine, *a))
    chunk = max(len(x), 1) if compiled else CHUNK  # compiled terms need no scratch arrays
    for start in range(0, len(x), chunk):
        part = slice(start, start + chunk)
        terms = terms_of(x[part], dx[part], ddx[part])
        if not terms["reachable"].all():  # whole-array test first: the common case is one pass
            ok = terms["reachable"].all(axis=1)
            raise _unreachable(machine, x, context, start + int(np.argmin(ok)))
        condition[part] = terms["condition"]
        if not np.all(condition[part] <= jacobian_condition_limit):
            k = start + int(np.argmax(~(condition[part] <= jacobian_condition_limit)))
            raise KinematicsError(f"{context.describe(k)}: pose {format_pose(x[k])} is near-singular "
                                  f"(Jacobian condition number {condition[k]:.4g} > {jacobian_condition_limit:g})",
                                  location=context.location(k))
        if chunk >= len(x):
            out = terms  # one chunk: no copy
            break
        for name in out:
            out[name][part] = terms[name]
    # A compiled path_terms may give the friction terms with the rest (each array written once).
    c = out["c"] if "c" in out else machine.friction.viscous * out["dq"]
    if friction_sign is not None:
        w = machine.friction.coulomb * friction_sign
    else:
        w = out["w"] if "w" in out else machine.friction.coulomb * np.sign(out["dq"])
    return PathDynamics(
        q=out["q"], dq=out["dq"], ddq=out["ddq"], m=out["m"], b=out["b"], c=c, g=out["g"], w=w,
        condition=out.get("condition", condition), actuator_names=tuple(machine.actuator_names),
    )
