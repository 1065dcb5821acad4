"""The compiled per-constraint certificate against its numpy formulation (reference_certificate).

Both answer, per interval, whether some constraint meets none of the certificate's three
conditions. Compared bitwise on random constraint arrays (zeros, infinite bounds and
controllable tops, stops) and on every call the solver makes while it certifies seeded
problems with viscous rows (the real inputs, with certified and uncertified intervals).
"""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.topp import solve, viscous_sets

from .problems import random_problem
from .reference_certificate import uncertified_intervals as reference


@pytest.mark.parametrize("seed", range(40))
def test_random_constraints_as_the_numpy_formulation(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(1, 80)), int(rng.integers(1, 14))
    al, be = rng.normal(size=(n, m)), rng.normal(size=(n, m))
    cs = rng.normal(size=(n, m)) * (rng.random((n, m)) < 0.5)
    ga = rng.normal(size=(n, m)) + 2.0
    ga[rng.random((n, m)) < 0.1] = np.inf
    al[rng.random((n, m)) < 0.2] = 0.0
    be[rng.random((n, m)) < 0.2] = 0.0
    end = rng.integers(0, 2, m)
    v = np.abs(rng.normal(size=n + 1))
    v[rng.random(n + 1) < 0.15] = 0.0
    klo = v * rng.random(n + 1)
    khi = v + np.abs(rng.normal(size=n + 1)) * (rng.random(n + 1) < 0.7)
    khi[rng.random(n + 1) < 0.1] = np.inf
    some = np.sort(rng.choice(n, size=max(1, n // 2), replace=False))
    for intervals in (None, some):
        want = reference(al, be, cs, ga, end, v, klo, khi, intervals)
        got = viscous_sets.uncertified_intervals(al, be, cs, ga, end, v, klo, khi, intervals)
        assert got.dtype == bool and np.array_equal(got, want)


def test_the_solvers_certificate_calls_as_the_numpy_formulation(monkeypatch) -> None:  # noqa: ANN001
    """Every certificate call of seeded viscous solves: the same answer as numpy, and both
    outcomes occur (certified and uncertified intervals)."""
    calls = []
    compiled = viscous_sets.uncertified_intervals

    def both(*args):  # noqa: ANN002, ANN202
        got = compiled(*args)
        calls.append((got, reference(*args)))
        return got

    monkeypatch.setattr(viscous_sets, "uncertified_intervals", both)
    for seed in range(8):
        s, rows = random_problem(seed, n=150, viscous=True)
        solve(s, rows, curves=False)
    assert calls
    assert all(np.array_equal(got, want) for got, want in calls)
    flags = np.concatenate([want for _, want in calls])
    assert flags.any() and not flags.all()


def test_linear_relaxation_as_the_numpy_formulation(monkeypatch) -> None:  # noqa: ANN001
    """Every relaxation the certificate builds on seeded viscous problems (with and without
    chords), and one with zero and infinite speed bounds: the numpy arrays, bitwise."""
    from contourfeed.topp import solver

    from .reference_certificate import linear_relaxation_arrays

    calls = []
    compiled = solver._linear_relaxation

    def both(rows, v, top=None):  # noqa: ANN001, ANN202
        got = compiled(rows, v, top)
        calls.append((got, linear_relaxation_arrays(rows, v, top), top is None))
        return got

    monkeypatch.setattr(solver, "_linear_relaxation", both)
    for seed in range(6):
        s, rows = random_problem(seed, n=120, viscous=True)
        solve(s, rows, curves=False)
        v = np.abs(np.random.default_rng(seed).normal(size=s.size))
        v[::7] = 0.0
        top = v + 1.0
        top[::5], top[1::9] = np.inf, 0.0
        both(rows, v, top)
    assert {without for *_, without in calls} == {True, False}
    names = ("a", "b", "c", "d", "lower", "upper")
    for got, want, _ in calls:
        for name, array in zip(names, want):
            assert np.array_equal(getattr(got, name), array), name


def test_the_certificates_time_is_part_of_the_solve() -> None:
    """FeedProfile.certificate_s: within the solve's wall time where there are viscous rows,
    0 without them."""
    import time

    s, rows = random_problem(3, n=150, viscous=True)
    started = time.perf_counter()
    profile = solve(s, rows, curves=False)
    wall = time.perf_counter() - started
    assert 0.0 < profile.certificate_s <= wall
    s, rows = random_problem(3, n=150, viscous=False)
    assert solve(s, rows, curves=False).certificate_s == 0.0
