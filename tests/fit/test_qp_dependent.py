"""The active-set QP on linearly dependent and nearly dependent rows, against cvxpy + Clarabel.

Rows that duplicate an active row, scale it, or combine active rows (exactly or to a few ulps)
are where a solver that re-solves N H^-1 N' breaks down (a singular system, or a dependent row
taken into the active set). The references: Clarabel (interior point, tight tolerances, on the
row-normalised problem) for the optimum, and the construction itself for feasibility.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np
import pytest

from contourfeed.output.qp import DualActiveSetQP, solve_qp
from tests.conftest import REPO

#: normalised row violation allowed for our solution (the solver's own tolerance is 1e-12)
FEASIBLE = 1e-11


TIGHT = dict(tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12, tol_ktratio=1e-10, max_iter=500)


def clarabel(H, f, G, h) -> tuple[str, float, np.ndarray | None, float]:
    """Status, optimum, minimiser and relative accuracy of Clarabel (rows normalised).

    Tight tolerances first; where redundant rows active at the optimum (no strictly feasible
    direction through them) make Clarabel stop short of those, its default ones with more
    iterations (accuracy 1e-8
    on the gap, so the comparison is looser: ``accuracy`` 1e-6 instead of 1e-8)."""
    norms = np.linalg.norm(G, axis=1)
    for settings, accuracy in ((TIGHT, 1e-8), ({"max_iter": 2000}, 1e-6)):
        y = cp.Variable(H.shape[0])  # a fresh problem: cvxpy keeps state from a failed solve
        problem = cp.Problem(cp.Minimize(0.5 * cp.quad_form(y, cp.psd_wrap(H)) + f @ y),
                             [(G / norms[:, None]) @ y <= h / norms])
        try:
            with warnings.catch_warnings(record=True) as caught:  # "may be inaccurate": status says so
                warnings.simplefilter("always")
                problem.solve(solver=cp.CLARABEL, **settings)
        except cp.error.SolverError:
            continue
        del caught
        if problem.status in ("optimal", "infeasible"):
            return problem.status, float(problem.value), y.value, accuracy
    return str(problem.status), float("nan"), None, float("nan")


def assert_matches_reference(H, f, G, h, y: np.ndarray) -> None:
    status, value, ref, accuracy = clarabel(H, f, G, h)
    assert status == "optimal"
    norms = np.linalg.norm(G, axis=1)
    assert np.max((G @ y - h) / norms) <= FEASIBLE
    objective = 0.5 * y @ H @ y + f @ y
    assert abs(objective - value) <= accuracy * (1.0 + abs(value))
    # strictly convex: |y - y*|_H^2 <= 2 (objective gap), so y is near the minimiser too
    np.testing.assert_allclose(y, ref, rtol=0.0, atol=1e2 * accuracy * (1.0 + np.abs(ref).max()))


def _base(n: int, seed: int):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    H = A @ A.T + 0.5 * np.eye(n)
    return rng, H


# -- constructed cases ---------------------------------------------------------------------------

def _active_rows(rng, H, n: int, k: int):
    """k rows active at y_star with positive multipliers, f chosen to make y_star optimal."""
    y_star = rng.normal(size=n)
    N = rng.normal(size=(k, n))
    hN = N @ y_star
    mu = rng.uniform(0.5, 2.0, k)
    f = -H @ y_star - N.T @ mu
    return y_star, N, hN, f


@pytest.mark.parametrize("scale", [1.0, 1.0 + 1e-15, 1.0 - 1e-15, 1e3, 1e-3])
@pytest.mark.parametrize("seed", range(3))
def test_duplicated_active_rows(scale: float, seed: int) -> None:
    n = 4
    rng, H = _base(n, seed)
    _, N, hN, f = _active_rows(rng, H, n, n)
    # every active row twice, the copy scaled (to an ulp or by decades), its bound scaled alike
    G = np.vstack([N, scale * N, N])
    h = np.concatenate([hN, scale * hN, hN])
    res = solve_qp(H, f, G, h)
    assert res.status == "optimal"
    assert_matches_reference(H, f, G, h, res.y)


@pytest.mark.parametrize("noise", [0.0, 1e-15, 1e-13])
@pytest.mark.parametrize("seed", range(4))
def test_combination_of_active_rows(noise: float, seed: int) -> None:
    """Rows combining the n active rows (weights up to 1e2, entries off by ~noise relative), each
    either exactly implied or tighter by 1e-4 (then an active row must leave the set)."""
    n = 4
    rng, H = _base(n, 10 + seed)
    _, N, hN, f = _active_rows(rng, H, n, n)
    N[1:] = N[0] + 0.05 * N[1:]  # nearly parallel active rows: large combination weights
    a = rng.normal(size=(6, n)) * 1e2
    C = (a @ N) * (1.0 + noise * rng.normal(size=(6, n)))
    cnorm = np.linalg.norm(C, axis=1)
    tighter = np.where(np.arange(6) % 2 == 0, 0.0, 1e-4)
    G = np.vstack([N, C])
    h = np.concatenate([hN, a @ hN - tighter * cnorm])
    res = solve_qp(H, f, G, h)
    status = clarabel(H, f, G, h)[0]
    if status == "infeasible":
        assert res.status == "infeasible"
    else:
        assert res.status == "optimal"
        assert_matches_reference(H, f, G, h, res.y)


@pytest.mark.parametrize("seed", range(4))
def test_contradicting_parallel_rows_are_infeasible(seed: int) -> None:
    """g y <= c and -(1 + 1e-15) g y <= -(c + 1e-6): infeasible by construction, also when g
    is a combination of the active rows."""
    n = 4
    rng, H = _base(n, 20 + seed)
    _, N, hN, f = _active_rows(rng, H, n, n)
    a = rng.uniform(0.5, 2.0, n)
    g = a @ N
    c = a @ hN
    G = np.vstack([N, g, -(1.0 + 1e-15) * g])
    h = np.concatenate([hN, [c, -(1.0 + 1e-15) * (c + 1e-6 * np.linalg.norm(g))]])
    assert solve_qp(H, f, G, h).status == "infeasible"
    assert clarabel(H, f, G, h)[0] == "infeasible"


def test_recorded_fit_problem_with_a_dependent_row() -> None:
    """A QP of the feed fit (a Hexaglide part, inputs 1 ulp off) whose last round brings a row
    dependent on the n active ones: it is resolved row round by row as the fit does, every
    optimal round matches Clarabel on the rows so far and the last round is infeasible (the fit
    then splits the part)."""
    data = np.load(REPO / "tests" / "data" / "qp_fit_dependent_rows.npz")
    H, f, G, h, rounds = data["H"], data["f"], data["G"], data["h"], data["rounds"]
    qp = DualActiveSetQP(H, f)
    ends = np.cumsum(rounds)
    statuses = []
    for start, end in zip(np.concatenate([[0], ends[:-1]]), ends):
        qp.add(G[start:end], h[start:end])
        res = qp.solve()
        statuses.append(res.status)
        if res.status == "optimal":
            assert_matches_reference(H, f, G[:end], h[:end], res.y)
    assert statuses == ["optimal"] * (len(rounds) - 1) + ["infeasible"]
    assert clarabel(H, f, G, h)[0] == "infeasible"


# -- seeded fuzz -----------------------------------------------------------------------------

def fuzz_problem(rng: np.random.Generator):
    """A strictly convex QP (n in 2..6, cond(H) up to 1e4) whose rows include duplicates, scaled
    copies and combinations of other rows (exact or a few ulps off), with a known feasible point
    y_in (each row holds there with a random slack, often zero); a quarter of them get a
    contradicting pair (infeasible by a margin of 1e-6). Returns H, f, G, h, feasible."""
    n = int(rng.integers(2, 7))
    U, _ = np.linalg.qr(rng.normal(size=(n, n)))
    H = (U * np.geomspace(1.0, 10 ** rng.uniform(0, 4), n)) @ U.T
    y_in = rng.normal(size=n)
    base = rng.normal(size=(int(rng.integers(1, 2 * n)), n))
    if base.shape[0] > 1 and rng.uniform() < 0.5:
        base[1:] = base[0] + 10 ** rng.uniform(-3, -1) * base[1:]  # nearly parallel rows
    rows = [base]
    for _ in range(int(rng.integers(1, 3 * n + 2))):
        kind = int(rng.integers(0, 3))
        if kind == 0:  # duplicate, ulp-scaled
            rows.append(base[[rng.integers(base.shape[0])]] * (1.0 + rng.choice([-1, 0, 1]) * 1e-15))
        elif kind == 1:  # scaled copy
            rows.append(base[[rng.integers(base.shape[0])]] * 10 ** rng.uniform(-3, 3))
        else:  # combination, entries a few ulps off
            w = rng.normal(size=base.shape[0]) * 10 ** rng.uniform(0, 2)
            rows.append((w @ base * (1.0 + 1e-15 * rng.normal(size=n)))[None, :])
    G = np.vstack(rows)
    slack = np.where(rng.uniform(size=G.shape[0]) < 0.5, 0.0, rng.uniform(0, 1, G.shape[0]))
    h = G @ y_in + slack * np.linalg.norm(G, axis=1)
    feasible = rng.uniform() >= 0.25
    if not feasible:
        g = G[rng.integers(G.shape[0])]
        c = g @ y_in
        G = np.vstack([G, g, -g])
        h = np.concatenate([h, [c, -c - 1e-6 * np.linalg.norm(g)]])
    # the unconstrained minimiser far outside: most rows are violated at the start
    f = -H @ (y_in + 10.0 * rng.normal(size=n))
    perm = rng.permutation(G.shape[0])
    return H, f, G[perm], h[perm], feasible


@pytest.mark.parametrize("block", range(6))
def test_fuzz_dependent_rows(block: int) -> None:
    """300 seeded problems in 6 blocks: no exception, status by construction, optimum as
    Clarabel's."""
    for seed in range(50 * block, 50 * (block + 1)):
        H, f, G, h, feasible = fuzz_problem(np.random.default_rng(seed))
        res = solve_qp(H, f, G, h)
        if not feasible:
            assert res.status == "infeasible", seed
            continue
        assert res.status == "optimal", seed
        assert_matches_reference(H, f, G, h, res.y)



@pytest.mark.parametrize("block", range(3))
def test_a_single_feasible_point_held_by_a_dependent_row(block: int) -> None:
    """300 seeded problems whose feasible set is one point: n orthonormal rows N y <= N y0 and
    the row -(sum of them) y <= -(sum of their bounds), which the others imply only to rounding
    (at |y0| up to 1e5 that rounding exceeds the feasibility tolerance of 1e-12). The dependent
    row is no proof of infeasibility: the solution is y0 (analytic reference) to 1e-12
    relative."""
    for seed in range(100 * block, 100 * (block + 1)):
        rng = np.random.default_rng(2000 + seed)
        n = int(rng.integers(2, 7))
        Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
        A = rng.normal(size=(n, n))
        H = A @ A.T + 0.1 * np.eye(n)
        y0 = rng.normal(size=n) * 10 ** rng.uniform(2, 5)
        hN = Q @ y0
        G = np.vstack([Q, -Q.sum(axis=0)])
        h = np.concatenate([hN, [-hN.sum()]])
        f = -H @ (y0 + rng.normal(size=n) * 10 ** rng.uniform(0, 1) * np.abs(y0).max())
        res = solve_qp(H, f, G, h)
        assert res.status == "optimal", seed
        np.testing.assert_allclose(res.y, y0, rtol=0.0, atol=1e-12 * np.abs(y0).max())
