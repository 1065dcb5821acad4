"""The jerk-limited start from rest: rows, stencils and time model exact for ``s = j t^3 / 6``.

At constant jerk j from rest, ``sd = j t^2 / 2``, ``v = sd^2 = c d^(4/3)`` with
``c = (j^2 / 4) (6 / j)^(4/3)`` (d the distance from the rest point) and ``t = (6 d / j)^(1/3)``.
On any grid the rows (:func:`contourfeed.topp.third_order_rows.third_order_rows`) must give
``sddd = j`` at the rest point and at the inner points near it, and the time model
(:func:`contourfeed.topp.third_order.profile_time` with those intervals as ``jerk_start``) the
exact time; :func:`contourfeed.topp.third_order._jerk_runs` must find the runs.
"""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.topp.third_order import _jerk_runs, profile_time
from contourfeed.topp.third_order_rows import third_order_rows

J = 500.0  # m/s^3


def _start(d: np.ndarray) -> np.ndarray:
    """v (m^2/s^2) of the constant-jerk start at the distances d (m) from rest."""
    return 0.25 * J**2 * (6.0 * np.abs(d) / J) ** (4.0 / 3.0)


def _grid() -> tuple[np.ndarray, np.ndarray]:
    """A stop in the middle of [0, 2e-3] m: points growing by 1.3 from 1e-7 m on both sides of it."""
    side = 1e-7 * (1.3 ** np.arange(20) - 1) / 0.3
    side = side[side < 1e-3]
    s = np.unique(np.concatenate([1e-3 - side, 1e-3 + side]))
    rest = np.zeros(s.size, bool)
    rest[np.argmin(np.abs(s - 1e-3))] = True
    return s, rest


def _rows(s: np.ndarray, rest: np.ndarray):
    terms = {"P": np.ones((s.size, 2, 1))}  # y = sddd
    return third_order_rows(s, terms, np.array([J]), rest, np.zeros(s.size, bool), ("jerk",))


def test_rest_rows_and_stencils_are_exact_for_the_constant_jerk_start() -> None:
    s, rest = _grid()
    r = int(np.flatnonzero(rest)[0])
    v = _start(s - s[r])
    rows = _rows(s, rest)
    y = rows.evaluate(v)
    # every row (the two rest rows and the inner points on both sides) gives sddd = j
    near = np.abs(s[rows.node] - s[r]) < 2e-4
    assert near.sum() > 10
    np.testing.assert_allclose(np.abs(y[near]), J, rtol=1e-9)
    assert set(rows.rest_intervals.tolist()) == {r - 1, r}


def test_the_time_model_times_the_start_exactly() -> None:
    s, rest = _grid()
    r = int(np.flatnonzero(rest)[0])
    v = _start(s - s[r])
    intervals = np.arange(s.size - 1)
    t = profile_time(s, v, intervals)
    exact = np.cbrt(6.0 * np.abs(s - s[r]) / J)  # time from (or to) rest
    exact = np.where(s <= s[r], exact[0] - exact, exact[0] + exact)
    np.testing.assert_allclose(t, exact, rtol=1e-12, atol=1e-15)
    # constant sdd next to the rest point: the jerk-unlimited start, a third of that interval too fast
    gain = profile_time(s, v, np.array([r - 1, r]))[-1] - profile_time(s, v)[-1]
    assert gain == pytest.approx((exact[r + 1] - exact[r - 1]) / 3, rel=1e-12)


def test_the_runs_end_where_the_jerk_limit_stops_binding() -> None:
    s, rest = _grid()
    r = int(np.flatnonzero(rest)[0])
    rows = _rows(s, rest)
    v = _start(s - s[r])
    # the limit binds everywhere: one run each side, up to the grid's ends (without rows)
    runs = _jerk_runs(rows, v, rest)
    assert runs[1:-1].all() and not runs[[0, -1]].any()
    # beyond 3e-4 m on the right the feed no longer follows the start (the jerk drops)
    far = s - s[r] > 3e-4
    w = v.copy()
    w[far] = _start(3e-4) + (s[far] - s[r] - 3e-4) * (4.0 / 3.0) * _start(3e-4) / 3e-4
    runs = _jerk_runs(rows, w, rest)
    last = int(np.flatnonzero(~far)[-1])
    assert runs[1:r].all() and runs[r:last - 1].all() and not runs[last + 1:].any()
    # no run where the rest row does not bind (a start below the limit)
    assert not _jerk_runs(rows, 0.5 * v, rest).any()
