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


def force_problem(seed: int, n: int = 250, length: float = 0.3) -> Problem:
    rng = np.random.default_rng(seed)
    fm, fb, fg = _smooth(rng, length), _smooth(rng, length), _smooth(rng, length)
    force = 100.0
    vcap = rng.uniform(0.05, 0.1)

    def m(x):
        return 40.0 * (1.0 + 0.4 * fm(x))

    def b(x):
        return 300.0 * fb(x)

    def g(x):
        return 30.0 * fg(x)

    s = np.linspace(0.0, length, n + 1)
    h = np.diff(s)
    M, B, Gr = m(s), b(s), g(s)
    # backward: K_k = max v0 s.t. rows at both ends with v1 in [0, K_k+1]
    K = np.empty(n + 1)
    K[-1] = 0.0
    for k in range(n - 1, -1, -1):
        c2 = 1.0 / (2 * h[k])
        # variables (v0, v1); row_k = M_k c2 (v1 - v0) + B_k v0 + G_k ; row_k+1 = M_k+1 c2 (v1 - v0) + B_k+1 v1 + G_k+1
        r0 = np.array([B[k] - M[k] * c2, M[k] * c2])
        r1 = np.array([-M[k + 1] * c2, M[k + 1] * c2 + B[k + 1]])
        A_ub = np.vstack([r0, -r0, r1, -r1])
        b_ub = np.array([force - Gr[k], force + Gr[k], force - Gr[k + 1], force + Gr[k + 1]])
        res = linprog([-1.0, 0.0], A_ub=A_ub, b_ub=b_ub, bounds=[(0, vcap), (0, K[k + 1])], method="highs")
        assert res.status == 0
        K[k] = res.x[0]
    v = np.empty(n + 1)
    v[0] = 0.0
    for k in range(n):
        c2 = 1.0 / (2 * h[k])
        v0 = v[k]
        hi = K[k + 1]
        # row k: M_k c2 v1 <= F - G_k - (B_k - M_k c2) v0
        hi = min(hi, (force - Gr[k] - (B[k] - M[k] * c2) * v0) / (M[k] * c2))
        a1 = M[k + 1] * c2 + B[k + 1]
        assert a1 > 0
        hi = min(hi, (force - Gr[k + 1] + M[k + 1] * c2 * v0) / a1)
        v[k + 1] = max(hi, 0.0)

    def check(x, vv, u):
        return np.maximum(np.abs(m(x) * u + b(x) * vv + g(x)) / force, vv / vcap)

    return Problem(s, v, np.full(n + 1, vcap), check)


def dense_sample(s: np.ndarray, per_interval: int = 37) -> tuple[np.ndarray, np.ndarray]:
    """Points strictly inside every interval (a count unrelated to the fit's own sampling)
    and the interval index of each."""
    frac = (np.arange(per_interval) + 0.31) / per_interval
    h = np.diff(s)
    x = (s[:-1, None] + h[:, None] * frac[None, :]).ravel()
    k = np.repeat(np.arange(h.size), per_interval)
    return x, k
