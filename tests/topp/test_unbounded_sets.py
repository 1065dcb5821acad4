"""Controllable sets that are unbounded above before the interval's own bounds on v' apply."""

import numpy as np

from contourfeed.topp import ConstraintRows, solve


def test_bound_on_next_speed_limits_an_unbounded_controllable_set() -> None:
    """Three unit intervals, rows on the middle one only: |u| <= 1 at its start and v' <= 1
    at its end. Nothing bounds v_2 from interval 2, so K_2 is unbounded and K_1 must come
    from interval 1's bound on v': v_1 <= v_2 + 2 <= 3, hence v = (0, 3, 1, 0) by hand."""
    n, r = 3, 2
    a = np.zeros((n, 2, r))
    b = np.zeros((n, 2, r))
    lower = np.full((n, 2, r), -np.inf)
    upper = np.full((n, 2, r), np.inf)
    a[1, 0, 0] = 1.0
    lower[1, 0, 0], upper[1, 0, 0] = -1.0, 1.0
    b[1, 1, 1] = 1.0
    upper[1, 1, 1] = 1.0
    rows = ConstraintRows(a=a, b=b, c=np.zeros_like(a), d=np.zeros_like(a), lower=lower,
                          upper=upper, names=("acc", "speed"))
    result = solve(np.arange(4.0), rows)
    assert result.success
    np.testing.assert_allclose(result.sd**2, [0.0, 3.0, 1.0, 0.0], rtol=1e-12, atol=1e-12)
