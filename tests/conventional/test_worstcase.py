"""The exact worst cases behind the derivation, against sampling and a local optimiser."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from contourfeed import load_machine
from contourfeed.conventional.worstcase import quadratic_box_extrema, quadratic_slab_extrema, velocity_quadratic


def test_box_extrema_match_a_multistart_optimiser() -> None:
    rng = np.random.default_rng(0)
    k, count = 3, 15
    h = rng.normal(size=(count, k, k))
    h = h + np.swapaxes(h, 1, 2)
    linear = rng.normal(size=(count, k))
    half = np.array([1.0, 2.0, 0.5])
    high, low = quadratic_box_extrema(h, linear, half)
    starts = rng.uniform(-1, 1, (8, k)) * half
    for i in range(count):
        def f(a, sign):
            return sign * (a @ h[i] @ a + linear[i] @ a)
        best_high = max(-minimize(f, s, args=(-1.0,), bounds=list(zip(-half, half))).fun for s in starts)
        best_low = min(minimize(f, s, args=(1.0,), bounds=list(zip(-half, half))).fun for s in starts)
        assert high[i] == pytest.approx(best_high, rel=1e-6, abs=1e-9)
        assert low[i] == pytest.approx(best_low, rel=1e-6, abs=1e-9)


def test_slab_extrema_match_a_constrained_optimiser() -> None:
    rng = np.random.default_rng(1)
    k = 3
    for trial in range(10):
        h = rng.normal(size=(k, k))
        h = h + h.T
        linear = rng.normal(size=k)
        rows = rng.normal(size=(6, k))
        bound = rng.uniform(0.5, 1.5, 6)
        high, low = quadratic_slab_extrema(h[None], linear[None], rows, bound)
        constraints = [{"type": "ineq", "fun": lambda a: bound - rows @ a},
                       {"type": "ineq", "fun": lambda a: bound + rows @ a}]
        found = []
        for sign in (-1.0, 1.0):
            values = [sign * minimize(lambda a: sign * (a @ h @ a + linear @ a), rng.uniform(-3.0, 3.0, k),
                                      method="SLSQP", constraints=constraints).fun for _ in range(30)]
            found.append(max(values) if sign < 0 else min(values))
        assert high[0] == pytest.approx(found[0], rel=1e-6, abs=1e-8)
        assert low[0] == pytest.approx(found[1], rel=1e-6, abs=1e-8)


def test_hexaglide_velocity_terms_are_exactly_quadratic() -> None:
    """The polarisation recovers ID(x, xd, 0) - ID(x, 0, 0) for any xd (the derivation's premise)."""
    machine = load_machine("hexaglide")
    rng = np.random.default_rng(2)
    x = np.zeros((50, 6))
    x[:, :3] = rng.uniform(machine.working_volume.lower, machine.working_volume.upper, (50, 3))
    basis = np.broadcast_to(np.eye(6), (50, 6, 6))
    zero = np.zeros_like(x)
    g = machine.inverse_dynamics(x, zero, zero, friction=False)
    h = velocity_quadratic(lambda xd: machine.inverse_dynamics(x, xd, np.zeros_like(xd), friction=False) - g, basis)
    xd = rng.normal(size=(50, 6))
    direct = machine.inverse_dynamics(x, xd, zero, friction=False) - g
    np.testing.assert_allclose(np.einsum("nj,nijl,nl->ni", xd, h, xd), direct, rtol=1e-9, atol=1e-9)
