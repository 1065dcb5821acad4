"""The polar feed's force limit at sdd = 0, checked by inverse dynamics along the feed range."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed import load_machine
from contourfeed.analysis import polar_feed
from contourfeed.analysis.polar import _first_crossing
from contourfeed.conventional import tool_limits
from contourfeed.errors import KinematicsError


@pytest.fixture(scope="module")
def hexaglide():
    return load_machine("hexaglide")


@pytest.fixture(scope="module")
def limits(hexaglide):
    return tool_limits(hexaglide)


def forces(machine, x, e, sd):
    """Actuator forces (K, S, n) at constant feeds sd (S,) along straight lines e (K, 6), friction on."""
    k, s = len(e), len(sd)
    xs = np.repeat(x[None], k * s, axis=0)
    xd = (e[:, None, :] * sd[None, :, None]).reshape(-1, 6)
    return machine.inverse_dynamics(xs, xd, np.zeros_like(xd), friction=True).reshape(k, s, -1)


@pytest.mark.parametrize("position", [(0.0, 0.3, -0.6), (0.0, 0.6, -0.75)])
def test_force_limited_feed_is_where_a_force_reaches_its_limit(hexaglide, limits, position) -> None:
    result = polar_feed(hexaglide, np.array(position), plane="yz", angles=72, conventional=limits)
    force_limited = (result.force_feed < result.speed_feed) & (result.feed > 0.01)
    stuck = result.feed == 0.0
    assert force_limited.sum() >= 3
    x = np.r_[position, 0.0, 0.0, 0.0]
    e = np.zeros((len(result.angle), 6))
    e[:, 1], e[:, 2] = np.cos(result.angle), np.sin(result.angle)
    e = e[force_limited]
    feed = result.feed[force_limited]
    # Every feed from 0+ up to the limit keeps every force ...
    fractions = np.linspace(1e-6, 1.0 - 1e-9, 200)
    for j, sd in enumerate(feed):
        tau = forces(hexaglide, x, e[j:j + 1], fractions * sd)
        assert np.all(np.abs(tau) <= hexaglide.limits.force * (1 + 1e-9))
    # ... and a slightly larger one does not.
    tau = np.stack([forces(hexaglide, x, e[j:j + 1], np.array([sd * (1 + 1e-4)]))[0, 0] for j, sd in enumerate(feed)])
    assert np.all(np.any(np.abs(tau) > hexaglide.limits.force, axis=1))
    # Where the feed is 0, gravity and break-away friction exceed a limit as soon as it moves.
    everywhere = np.zeros((len(result.angle), 6))
    everywhere[:, 1], everywhere[:, 2] = np.cos(result.angle), np.sin(result.angle)
    if stuck.any():
        tau = forces(hexaglide, x, everywhere[stuck], np.array([1e-6]))[:, 0]
        assert np.all(np.any(np.abs(tau) > hexaglide.limits.force, axis=1))


def test_first_crossing_against_numpy_roots() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=500), rng.normal(size=500)
    c = -rng.uniform(0.0, 2.0, 500)
    a[:50] = 0.0
    got = _first_crossing(a, b, c)
    for ai, bi, ci, g in zip(a, b, c, got):
        roots = np.roots([ai, bi, ci]) if ai != 0 else (np.array([-ci / bi]) if bi != 0 else np.array([]))
        real = [r.real for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 and r.real > 0]
        assert g == pytest.approx(min(real) if real else np.inf, rel=1e-9)
    assert _first_crossing(np.array([1.0]), np.array([1.0]), np.array([0.5]))[0] == 0.0


def test_unreachable_point_names_the_actuator(hexaglide, limits) -> None:
    with pytest.raises(KinematicsError, match="unreachable for actuator 'slider 1'"):
        polar_feed(hexaglide, np.array([0.0, 0.9, -1.0]), conventional=limits)
