"""Rows whose u coefficient is tiny next to their v coefficient (found by the unstructured fuzz).

At end 0 of an interval a row ``a u + b v_k + d <= upper`` is the constraint
``(b - a / 2Δ) v_k + (a / 2Δ) v_k+1 <= upper - d``; with a = 1.9e-3, b = -7.7e7 and
Δ = 15.8 m its v_k+1 coefficient is 8e-16 of the v_k one, and the kernels used to round it to
0 (a bound on v_k alone).  Where v_k = 0 that coefficient alone bounds v_k+1: the dropped row
was broken by 65 times its slack.  Both recorded problems start and stop at rest.
"""

from pathlib import Path

import numpy as np
import pytest

from contourfeed.topp import ConstraintRows, solve
from tests.robust.test_fuzz_stages import assert_rows_hold

DATA = Path(__file__).with_name("data") / "small_u_coefficient.npz"


def _problem(name: str):
    data = np.load(DATA)
    arrays = [data[f"{name}_{k}"] for k in ("a", "b", "c", "d", "lower", "upper")]
    names = tuple(f"row{r}" for r in range(arrays[0].shape[2]))
    return data[f"{name}_s"], ConstraintRows(*arrays, names=names)


@pytest.mark.parametrize("name", ["n13", "n2"])
def test_rows_with_a_tiny_u_coefficient_hold(name: str) -> None:
    s, rows = _problem(name)
    result = solve(s, rows)
    assert result.status == "optimal"
    assert_rows_hold(s, rows, result.sdd, result.sd**2)


def test_two_intervals_against_the_closed_form() -> None:
    """N = 2 from rest to rest: T = 2 (Δ_0 + Δ_1) / sd_1 decreases in v_1, and every row is
    linear in v_1 (u_0 = v_1 / 2Δ_0, u_1 = -v_1 / 2Δ_1): the optimum is the largest v_1 that
    meets every row's two sides, in closed form."""
    s, rows = _problem("n2")
    delta = np.diff(s)
    du = np.array([1.0 / (2 * delta[0]), -1.0 / (2 * delta[1])])  # d u_k / d v_1
    dv = np.array([[0.0, 1.0], [1.0, 0.0]])  # d v / d v_1 at the ends of each interval
    top = np.inf
    for k in range(2):
        for e in range(2):
            for r in range(rows.n_rows):
                slope = rows.a[k, e, r] * du[k] + rows.b[k, e, r] * dv[k, e]
                d = rows.d[k, e, r]
                if slope > 0:
                    top = min(top, (rows.upper[k, e, r] - d) / slope)
                elif slope < 0:
                    top = min(top, (rows.lower[k, e, r] - d) / slope)
                else:
                    assert rows.lower[k, e, r] <= d <= rows.upper[k, e, r]
    assert 0 < top < np.inf
    result = solve(s, rows)
    assert result.sd[1] ** 2 == pytest.approx(top, rel=1e-9)
    assert result.duration == pytest.approx(2 * (s[-1] - s[0]) / np.sqrt(top), rel=1e-9)
