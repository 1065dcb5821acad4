"""Analytic test machine and path: a point mass in the vertical x-y plane along line and arc.

Actuators are the two forces on the mass, F = M xdd + M g e_y + coulomb * sign(xdot); along a
path x(s): F = M x' sdd + M x'' sd^2 + M g e_y + coulomb * sign(x'), i.e. m = M x',
b = M x'', g = M g e_y (closed-form inverse dynamics).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contourfeed.topp import ConstraintRows, actuator_force_rows, coulomb_terms, tool_feed_rows


@dataclass(frozen=True)
class LineArcPath:
    """A line along +x of length ``line``, then a counter-clockwise arc of radius ``radius``
    and angle ``angle`` (tangent-continuous; the curvature jumps from 0 to 1/radius)."""

    line: float = 0.3
    radius: float = 0.05
    angle: float = 1.5 * np.pi

    @property
    def length(self) -> float:
        return self.line + self.radius * self.angle

    def evaluate(self, s: np.ndarray, segment: np.ndarray):
        """x, x', x'' (each (n, 2)) at global s with an explicit segment per sample (0/1)."""
        s = np.asarray(s, float)
        x = np.zeros((s.size, 2))
        dx = np.zeros((s.size, 2))
        ddx = np.zeros((s.size, 2))
        on_line = segment == 0
        x[on_line, 0] = s[on_line]
        dx[on_line, 0] = 1.0
        arc = ~on_line
        phi = (s[arc] - self.line) / self.radius
        x[arc, 0] = self.line + self.radius * np.sin(phi)
        x[arc, 1] = self.radius * (1 - np.cos(phi))
        dx[arc, 0] = np.cos(phi)
        dx[arc, 1] = np.sin(phi)
        ddx[arc, 0] = -np.sin(phi) / self.radius
        ddx[arc, 1] = np.cos(phi) / self.radius
        return x, dx, ddx

    def segment_of(self, s: np.ndarray, side: int) -> np.ndarray:
        """Segment index of samples; at the join the left (side 0) or right (side 1) one."""
        s = np.asarray(s, float)
        if side == 0:
            return (s > self.line).astype(int)
        return (s >= self.line).astype(int)

    def grid(self, n: int) -> np.ndarray:
        """About n intervals, with grid points at the join and where an actuator reverses."""
        special = [0.0, self.line, self.length]
        # x' = (cos phi, sin phi) on the arc: x'_x reverses at pi/2, 3pi/2; x'_y at pi
        for phi in (np.pi / 2, np.pi, 3 * np.pi / 2):
            if phi < self.angle:
                special.append(self.line + self.radius * phi)
        special = np.unique(special)
        pieces = []
        for a, b in zip(special[:-1], special[1:]):
            k = max(2, int(round(n * (b - a) / self.length)))
            pieces.append(np.linspace(a, b, k + 1)[:-1])
        return np.concatenate(pieces + [[self.length]])


@dataclass(frozen=True)
class PointMass:
    mass: float = 5.0
    gravity: float = 9.81
    coulomb: tuple[float, float] = (3.0, 4.0)
    force: tuple[float, float] = (60.0, 90.0)

    def coefficients(self, dx: np.ndarray, ddx: np.ndarray):
        """m, b, g of F = m sdd + b sd^2 + g (no friction), each (n, 2)."""
        g = np.zeros_like(dx)
        g[:, 1] = self.mass * self.gravity
        return self.mass * dx, self.mass * ddx, g

    def force_along(self, dx, ddx, sdd, sd2):
        """Exact actuator forces for given x', x'', sdd and sd^2 (friction with sign of x')."""
        m, b, g = self.coefficients(dx, ddx)
        friction = np.sign(dx) * np.asarray(self.coulomb)
        return m * sdd[:, None] + b * sd2[:, None] + g + friction


def rows_for(path: LineArcPath, machine: PointMass, s: np.ndarray, feed: float,
             one_sided: bool = True) -> ConstraintRows:
    """Force + tool-feed rows at both ends of every interval, each with its own segment.

    ``one_sided=False`` instead evaluates only the left end of every interval, with the
    geometry of the grid point itself (the left segment at the join): the naive scheme.
    """
    n = s.size - 1
    mids = 0.5 * (s[:-1] + s[1:])
    seg = path.segment_of(mids, 0)
    ends = []
    for e, pts in ((0, s[:-1]), (1, s[1:])):
        _, dx, ddx = path.evaluate(pts, seg)
        ends.append((dx, ddx))
    dx = np.stack([ends[0][0], ends[1][0]], axis=1)
    ddx = np.stack([ends[0][1], ends[1][1]], axis=1)
    m, b, g = (np.stack([x0, x1], axis=1) for x0, x1 in
               zip(machine.coefficients(ends[0][0], ends[0][1]),
                   machine.coefficients(ends[1][0], ends[1][1])))
    w = coulomb_terms(dx, machine.coulomb)
    force = actuator_force_rows(m, b, g, machine.force, coulomb=w, names=["x", "y"])
    if not one_sided:
        _, dxp, ddxp = path.evaluate(s[:-1], path.segment_of(s[:-1], 0))
        mp, bp, gp = machine.coefficients(dxp, ddxp)
        wp = np.sign(dxp) * np.asarray(machine.coulomb)
        rep = lambda x: np.stack([x, x], axis=1)  # noqa: E731
        force = actuator_force_rows(rep(mp), rep(bp), rep(gp), machine.force,
                                    coulomb=rep(wp), names=["x", "y"])
        upper = force.upper.copy()
        lower = force.lower.copy()
        upper[:, 1, :] = np.inf
        lower[:, 1, :] = -np.inf
        force = ConstraintRows(force.a, force.b, force.c, force.d, lower, upper, force.names,
                               force.actuator)
    return force + tool_feed_rows(np.full(n, feed))


def fine_force_overshoot(path: LineArcPath, machine: PointMass, s, sd, sdd, refine: int = 10):
    """Largest relative force overshoot max(|F| / F_max - 1) on a grid `refine` times finer,
    with the exact dynamics (v = sd^2 linear on each interval, sdd constant)."""
    v = sd**2
    frac = (np.arange(refine + 1) / refine)[None, :]
    delta = np.diff(s)[:, None]
    ss = (s[:-1, None] + frac * delta).ravel()
    vv = (v[:-1, None] + frac * (v[1:] - v[:-1])[:, None]).ravel()
    uu = np.repeat(sdd, refine + 1)
    mids = np.repeat(0.5 * (s[:-1] + s[1:]), refine + 1)
    _, dx, ddx = path.evaluate(ss, path.segment_of(mids, 0))
    # friction sign inside the interval (exact away from the ends, which are grid points)
    inner = np.repeat(0.5 * (s[:-1] + s[1:]), refine + 1)
    _, dx_mid, _ = path.evaluate(inner, path.segment_of(inner, 0))
    m, b, g = machine.coefficients(dx, ddx)
    force = m * uu[:, None] + b * vv[:, None] + g + np.sign(dx_mid) * np.asarray(machine.coulomb)
    return float(np.max(np.abs(force) / np.asarray(machine.force) - 1.0))
