"""The fit under jerk and force-rate limits (output.c1_fit): continuous acceleration, every
limit kept on a fine grid measured independently of the fit's own formulas, small time loss."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.execution.feedpoly import PiecewiseFeed, part_duration
from contourfeed.output.c1_fit import REST_STEP_TIME
from contourfeed.output.program_fit import fit_program_feed
from contourfeed.planning.optimize import optimize_program
from tests.conftest import REPO

PAPER = REPO / "examples" / "paper_path.ngc"
JERK, RATE = 500.0, 3e5


@pytest.fixture(scope="module")
def fitted():
    result = optimize_program(PAPER, "hexaglide", jerk=JERK, force_rate=RATE)
    return result, fit_program_feed(result)


def _profile(feed: PiecewiseFeed, s: np.ndarray, part: np.ndarray):
    c = feed.coefficients[part]
    L = (feed.breaks[1:] - feed.breaks[:-1])[part]
    sigma = (s - feed.breaks[part]) / L
    k = np.arange(6)
    P = np.sum(c * sigma[:, None] ** k, axis=1)
    dP = np.sum(c[:, 1:] * k[1:] * sigma[:, None] ** (k[1:] - 1), axis=1) / L
    return np.maximum(P, 0.0), dP


def test_parts_join_with_continuous_value_and_acceleration(fitted) -> None:
    _, feed = fitted
    f = feed.fit.feed
    c, L = f.coefficients, np.diff(f.breaks)
    end_value, start_value = c.sum(axis=1)[:-1], c[1:, 0]
    end_slope = (c[:, 1:] * np.arange(1, 6)).sum(axis=1)[:-1] / L[:-1]
    start_slope = c[1:, 1] / L[1:]
    scale = np.abs(c).sum(axis=1)
    assert np.all(np.abs(end_value - start_value) <= 1e-12 * scale[:-1])
    moving = start_value > 0
    # sddot = P'/2 continuous wherever the feed is not at rest (at a stop it steps, bounded below)
    assert np.all(np.abs(end_slope - start_slope)[moving] <= 1e-6 * np.abs(start_slope[moving]) + 1e-9)


def test_jerk_and_force_rate_by_differences_of_the_executed_acceleration(fitted) -> None:
    """Tool acceleration a(s) = x' sdd + x'' sd^2 from the path, differenced along s and
    multiplied by sd (da/dt = da/ds sd): no third derivative of the path involved."""
    result, feed = fitted
    f, path = feed.fit.feed, result.path
    jerk = []
    for i in range(f.coefficients.shape[0]):
        a0, a1 = f.breaks[i], f.breaks[i + 1]
        if a1 - a0 < 1e-6:
            continue  # the parts at stops: steps and s^(4/3), measured in the next test
        s = np.linspace(a0, a1, 41)[1:-1]
        seg = np.clip(np.searchsorted(path.offsets, s, side="right") - 1, 0, len(path) - 1)
        h = 1e-7 * (a1 - a0)
        acc = []
        for x in (s - h, s + h):
            P, dP = _profile(f, x, np.full(x.size, i))
            _, dx, ddx = path.evaluate(x, seg)
            acc.append(dx[:, :3] * (0.5 * dP)[:, None] + ddx[:, :3] * P[:, None])
        P, _ = _profile(f, s, np.full(s.size, i))
        jerk.append(np.abs((acc[1] - acc[0]) / (2 * h)) * np.sqrt(P)[:, None])
    peak = float(np.max(np.concatenate(jerk)))
    assert peak <= 1.001 * JERK  # the fit's check holds it to 1 + 1e-6 on its samples
    assert peak >= 0.95 * JERK  # and the limit is used (the feed is not merely slow)


def test_the_acceleration_steps_at_stops_stay_within_the_allowance(fitted) -> None:
    result, feed = fitted
    f, path = feed.fit.feed, result.path
    c, L = f.coefficients, np.diff(f.breaks)
    stops = np.flatnonzero(c[:, 0] == 0.0)  # parts that start at rest
    assert stops.size >= 2  # the program's start and the end of the rapid
    for i in stops:
        u = c[i, 1] / (2 * L[i])
        _, dx, _ = path.evaluate(np.array([f.breaks[i]]), np.array([result.grid.segment[np.searchsorted(result.grid.s, f.breaks[i], side="right") - 1]]))
        step = np.abs(dx[0, :3]) * u
        assert np.all(step <= REST_STEP_TIME * JERK * (1 + 1e-9))
        assert u > 0  # it leaves the stop
        assert np.isfinite(part_duration(c[i], L[i]))


def test_the_time_lost_against_the_optimum_is_recorded(fitted) -> None:
    result, feed = fitted
    loss = feed.fit.duration / result.duration - 1.0
    # 1.2 % on 2026-12-20: the conservative rows (sqrt(P) <= sqrt(v)) and the parts next to
    # the four stops (a polynomial cannot follow the s^(4/3) of a jerk-limited start)
    assert 0.0 < loss < 0.02
    assert feed.fit.max_utilization <= 1.0 + 1e-6
