"""The product rows against the jerk and force rate of a smooth feed, computed independently.

Along a line and an arc on the Hexaglide (Coulomb and viscous friction) a smooth squared
feed v(s) is given in closed form. At every grid point inside a segment the rows' value
``sqrt(v_p) L(v) + M(v)`` must approach:

- the tool jerk ``x' sddd + 3 x'' sd sdd + x''' sd^3`` with sd, sdd, sddd from v(s) exactly
  and x''' by differences of the segments' exact x'' (not :mod:`contourfeed.path.third_derivative`);
- the force rate ``sd * d tau / ds`` with ``tau = m sdd + b sd^2 + c sd + g`` (no Coulomb
  term) from the exact path dynamics at shifted points, differentiated by differences
  (not the rows' P..W terms),

with an error of second order in the grid spacing.
"""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.dynamics.reduction import path_dynamics
from contourfeed.machines import load_machine
from contourfeed.nc import interpret
from contourfeed.path.build import build_path
from contourfeed.path.grid import build_grid
from contourfeed.planning.third_order import ThirdOrderLimits, product_rows

PROGRAM = "G21 G90 G17 G64 P0\nG1 X-20 Y-10 F30000\nG1 X10 Y-10\nG3 X30 Y10 I0 J20\nM2\n"


@pytest.fixture(scope="module")
def setting():
    machine = load_machine("hexaglide")
    box = machine.working_volume
    path = build_path(interpret(PROGRAM), 0.5 * (np.asarray(box.lower) + np.asarray(box.upper)))
    return machine, path


def _feed(s: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """v, v', v'' of v = 0.04 (0.3 + sin^2(pi s / L)) (m/s)^2."""
    w = np.pi / length
    return 0.04 * (0.3 + np.sin(w * s) ** 2), 0.04 * w * np.sin(2 * w * s), 0.08 * w * w * np.cos(2 * w * s)


def _difference(f, s: np.ndarray, h: float) -> np.ndarray:
    return (-f(s + 2 * h) + 8 * f(s + h) - 8 * f(s - h) + f(s - 2 * h)) / (12 * h)


def _errors(setting, spacing: float) -> tuple[float, float]:
    machine, path = setting
    grid = build_grid(path, spacing=spacing)
    s = grid.s
    v, dv, ddv = _feed(s, path.length)
    limits = ThirdOrderLimits(jerk=np.ones(6), force_rate=np.ones(6))
    rest = np.zeros(s.size, bool)
    rows = product_rows(machine, path, grid, limits, rest)
    inner = np.ones(s.size, bool)
    inner[[0, -1]] = False
    inner[grid.segment_start[1:-1]] = False  # joins: one row per side, checked apart
    sd, sdd, sddd = np.sqrt(v), dv / 2, np.sqrt(v) * ddv / 2
    seg = np.concatenate([grid.segment, grid.segment[-1:]])
    h = 1e-5

    def geometry(t: np.ndarray, k: np.ndarray) -> np.ndarray:
        return path.evaluate(t, seg[k])[2]

    def tau(t: np.ndarray, k: np.ndarray) -> np.ndarray:
        x, dx, ddx = path.evaluate(t, seg[k])
        vt, dvt, _ = _feed(t, path.length)
        terms = path_dynamics(machine, x, dx, ddx)
        return terms.m * (dvt / 2)[:, None] + terms.b * vt[:, None] + terms.c * np.sqrt(vt)[:, None] + terms.g

    k = np.flatnonzero(inner)
    _, dx, ddx = path.evaluate(s[k], seg[k])
    dddx = _difference(lambda t: geometry(t, k), s[k], h)
    jerk = dx * sddd[k, None] + 3 * ddx * (sd * sdd)[k, None] + dddx * sd[k, None] ** 3
    rate = sd[k, None] * _difference(lambda t: tau(t, k), s[k], h)
    value = rows.evaluate(v)
    out = []
    for truth, offset in ((jerk[:, :3], 0), (rate, 6)):
        got = np.full(truth.shape, np.nan)
        for j in range(truth.shape[1]):
            chosen = (rows.kind == offset + j) & (rows.p == rows.node) & inner[rows.node]
            position = np.searchsorted(k, rows.node[chosen])
            got[position, j] = value[chosen]
        assert not np.isnan(got).any()
        out.append(float(np.max(np.abs(got - truth)) / np.max(np.abs(truth))))
    joins = grid.segment_start[1:-1]
    for j in joins:  # two rows per quantity at a join, each with its own side's geometry
        assert np.sum((rows.node == j) & (rows.kind == 0)) == 2
    return out[0], out[1]


def test_rows_converge_to_the_exact_jerk_and_force_rate(setting) -> None:
    coarse = _errors(setting, 2e-3)
    fine = _errors(setting, 1e-3)
    print(f"relative errors, spacing 2 mm: jerk {coarse[0]:.3g}, force rate {coarse[1]:.3g}; "
          f"1 mm: jerk {fine[0]:.3g}, force rate {fine[1]:.3g}")
    for c, f in zip(coarse, fine):
        assert f < 1e-3 and f < 0.35 * c  # second order: a quarter per halving
