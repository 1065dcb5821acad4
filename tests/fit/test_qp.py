"""The small active-set QP against cvxpy + Clarabel on random feasible and infeasible problems."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from contourfeed.output.qp import solve_qp


def random_problem(rng: np.random.Generator, n: int, m: int, feasible: bool = True):
    A = rng.normal(size=(n, n))
    H = A @ A.T + 0.1 * np.eye(n)
    f = rng.normal(size=n) * 5
    G = rng.normal(size=(m, n))
    y_in = rng.normal(size=n)
    h = G @ y_in + rng.uniform(0.0, 1.0, m)  # y_in is feasible
    if not feasible:
        # two opposite rows that cannot both hold
        G = np.vstack([G, G[0], -G[0]])
        h = np.concatenate([h, [0.0, -1.0]])
    return H, f, G, h


@pytest.mark.parametrize("seed", range(12))
def test_matches_clarabel(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 4
    m = int(rng.integers(5, 3000))
    H, f, G, h = random_problem(rng, n, m)
    res = solve_qp(H, f, G, h)
    assert res.status == "optimal"
    y = cp.Variable(n)
    prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(y, H) + f @ y), [G @ y <= h])
    prob.solve(solver=cp.CLARABEL)
    ref = y.value
    objective = 0.5 * res.y @ H @ res.y + f @ res.y
    assert objective <= prob.value + 1e-7 * (1 + abs(prob.value))
    np.testing.assert_allclose(res.y, ref, rtol=1e-5, atol=1e-6)
    norms = np.linalg.norm(G, axis=1)
    assert np.all((G @ res.y - h) / norms <= 1e-11)


def test_unconstrained_minimiser_returned_when_feasible() -> None:
    H = np.diag([1.0, 2.0])
    f = np.array([-1.0, -2.0])
    res = solve_qp(H, f, np.array([[1.0, 0.0]]), np.array([5.0]))
    np.testing.assert_allclose(res.y, [1.0, 1.0])


@pytest.mark.parametrize("seed", range(4))
def test_infeasible_detected(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    H, f, G, h = random_problem(rng, 4, 200, feasible=False)
    assert solve_qp(H, f, G, h).status == "infeasible"


@pytest.mark.parametrize(
    ("H", "f", "G", "h", "message"),
    [
        (np.diag([1.0, -1.0]), np.zeros(2), np.eye(2), np.ones(2), "positive definite"),
        (np.diag([1.0, np.nan]), np.zeros(2), np.eye(2), np.ones(2), "finite"),
        (np.eye(2), np.array([0.0, np.inf]), np.eye(2), np.ones(2), "finite"),
        (np.eye(2), np.zeros(2), np.array([[1.0, np.nan]]), np.ones(1), "finite"),
        (np.eye(2), np.zeros(2), np.eye(2), np.array([1.0, np.inf]), "finite"),
    ],
)
def test_bad_input_is_a_value_error_not_a_numpy_error(H, f, G, h, message) -> None:
    with pytest.raises(ValueError, match=message) as raised:
        solve_qp(H, f, G, h)
    assert not isinstance(raised.value, np.linalg.LinAlgError)  # a subclass of ValueError
