"""Synthetic time-optimal problems with exactly solvable optima, for the fit and executor tests.

Two families, both machine-independent:

* acceleration bound: |sddot| <= A and sdot^2 <= vmax(s). Its discrete optimum is the minimum of
  the forward pass v_k+1 = min(vmax_k+1, v_k + 2 A h) and the backward pass (exact: the
  solution of the continuous problem on the grid nodes).
* force-like rows: |m(s) u + b(s) v + g(s)| <= F and v <= vcap with smooth random m > 0, b, g.
  The reference is the discrete optimum with rows at both ends of every interval (u constant
  on an interval): a backward pass of controllable sets (a 2-variable LP per interval) and a
  greedy forward pass, as in TOPP-RA.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import linprog


@dataclass(frozen=True)
class Problem:
    s: np.ndarray
    v: np.ndarray
    boundary: np.ndarray
    check: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

    @property
    def u(self) -> np.ndarray:
        return np.diff(self.v) / (2 * np.diff(self.s))


def _smooth(rng: np.random.Generator, length: float, n_terms: int = 4):
    freq = rng.uniform(0.5, 4.0, n_terms) * 2 * np.pi / length
    phase = rng.uniform(0, 2 * np.pi, n_terms)
    amp = rng.uniform(0.2, 1.0, n_terms) / np.arange(1, n_terms + 1)
    amp /= amp.sum()

    def f(x):
        x = np.asarray(x, dtype=float)
        return np.sum(amp[:, None] * np.sin(freq[:, None] * x[None, :] + phase[:, None]), axis=0).reshape(x.shape)

    return f  # values in [-1, 1]


def acceleration_problem(seed: int, n: int = 300, length: float = 0.4, accel: float = 2.0) -> Problem:
    rng = np.random.default_rng(seed)
    shape = _smooth(rng, length)
    vtop = rng.uniform(0.01, 0.04)

    def vmax(x):
        return vtop * (1.0 + 0.6 * shape(x))

    s = np.linspace(0.0, length, n + 1)
    h = np.diff(s)
    vm = vmax(s)
    fwd = np.empty(n + 1)
    fwd[0] = 0.0
    for k in range(n):
        fwd[k + 1] = min(vm[k + 1], fwd[k] + 2 * accel * h[k])
    v = np.empty(n + 1)
    v[-1] = 0.0
    for k in range(n - 1, -1, -1):
        v[k] = min(fwd[k], v[k + 1] + 2 * accel * h[k])

    def check(x, vv, u):
        return np.maximum(np.abs(u) / accel, vv / vmax(x))

    return Problem(s, v, vm, check)


def force_problem(seed: int, n: int = 250, length: float = 0.3, n_rows: int = 3) -> Problem:
    rng = np.random.default_rng(seed)
    force = 100.0
    vcap = rng.uniform(0.08, 0.2)
    shapes = [[_smooth(rng, length) for _ in range(3)] for _ in range(n_rows)]
    offsets = rng.uniform(-0.6, 0.6, n_rows)

    def coefficients(x):
        # per row: m (may change sign, like an actuator reversing), b, g; shape (R, M)
        m = np.array([40.0 * (offsets[j] + fm(x)) for j, (fm, _, _) in enumerate(shapes)])
        b = np.array([300.0 * fb(x) for _, fb, _ in shapes])
        g = np.array([30.0 * fg(x) for _, _, fg in shapes])
        return m, b, g

    s = np.linspace(0.0, length, n + 1)
    h = np.diff(s)
    M, B, Gr = coefficients(s)

    def rows(k):
        """A_ub, b_ub over (v_k, v_k+1) for interval k: every row at both ends, u = (v1 - v0) / 2h."""
        c2 = 1.0 / (2 * h[k])
        r0 = np.stack([B[:, k] - M[:, k] * c2, M[:, k] * c2], axis=1)
        r1 = np.stack([-M[:, k + 1] * c2, M[:, k + 1] * c2 + B[:, k + 1]], axis=1)
        A = np.vstack([r0, -r0, r1, -r1])
        bb = np.concatenate([force - Gr[:, k], force + Gr[:, k], force - Gr[:, k + 1], force + Gr[:, k + 1]])
        return A, bb

    # backward: K_k = largest v_k from which the end can still be reached at rest
    K = np.empty(n + 1)
    K[-1] = 0.0
    for k in range(n - 1, -1, -1):
        A, bb = rows(k)
        res = linprog([-1.0, 0.0], A_ub=A, b_ub=bb, bounds=[(0, vcap), (0, K[k + 1])], method="highs")
        assert res.status == 0
        K[k] = res.x[0]
    # forward: greedy largest v_k+1 inside the controllable set
    v = np.empty(n + 1)
    v[0] = 0.0
    for k in range(n):
        A, bb = rows(k)
        res = linprog([0.0, -1.0], A_ub=A, b_ub=bb, bounds=[(v[k], v[k]), (0, K[k + 1])], method="highs")
        assert res.status == 0
        v[k + 1] = min(res.x[1], K[k + 1])
    # step-1 boundary: the largest v at a node for which some u keeps every row
    boundary = np.empty(n + 1)
    for k in range(n + 1):
        A = np.vstack([np.stack([M[:, k], B[:, k]], axis=1), -np.stack([M[:, k], B[:, k]], axis=1)])
        bb = np.concatenate([force - Gr[:, k], force + Gr[:, k]])
        res = linprog([0.0, -1.0], A_ub=A, b_ub=bb, bounds=[(None, None), (0, vcap)], method="highs")
        boundary[k] = res.x[1] if res.status == 0 else vcap

    def check(x, vv, u):
        m, b, g = coefficients(x)
        return np.maximum(np.max(np.abs(m * u + b * vv + g), axis=0) / force, vv / vcap)

    return Problem(s, v, boundary, check)


def dense_sample(s: np.ndarray, per_interval: int = 37) -> tuple[np.ndarray, np.ndarray]:
    """Points strictly inside every interval (a count unrelated to the fit's own sampling)
    and the interval index of each."""
    frac = (np.arange(per_interval) + 0.31) / per_interval
    h = np.diff(s)
    x = (s[:-1, None] + h[:, None] * frac[None, :]).ravel()
    k = np.repeat(np.arange(h.size), per_interval)
    return x, k
