"""Execute a piecewise-polynomial squared feed at the servo period, as an interpolator would.

The interpolator's law is sdot = sqrt(P(s)) and sddot = dP/ds / 2. Integrating
ds/dt = sqrt(P(s)) directly is singular at a stop (P = 0 is a fixed point of that equation), so
the state is integrated in second-order form, which is regular there:

    ds/dt = w,    dw/dt = P'(s) / 2,

by one classical Runge-Kutta (RK4) step per servo period, after which w is projected back onto
the law, w = sqrt(P(s)) (the exact solution keeps w^2 = P(s), since d(w^2)/dt = w P'(s)).
From a stop (w = 0, P' > 0) the stages see sddot = P'/2, so the motion leaves it; for linear P
(constant acceleration) RK4 is exact, s(t) = s0 + u t^2 / 2. Within a part the error is that of
RK4, 4th order in the period T.

Where a step would reach the end of a part (or the feed would reach zero), the time to the end
is not extrapolated but computed exactly: tau = integral from s to the end of ds / sqrt(P), by a
16-point Gauss-Legendre rule after the substitution sigma = 1 - (1 - sigma_s) x^2, which makes
the integrand smooth even when the part ends at a stop (P(1) = 0). The step then continues in
the next part with the rest of the period. The last sample is the end of the path at
t = duration (a partial period). Measured: the executed duration matches the analytic time
integral to about 1e-9 relative at T = 1 ms on fitted profiles, and to rounding for
constant-acceleration profiles.

The stepping loop is sequential and compiled with numba.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numba
import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import FeedProfileError
from contourfeed.execution.feedpoly import PiecewiseFeed

DEFAULT_PERIOD = 1e-3
"""Servo period in s."""


class PiecewiseSquaredFeed(Protocol):
    """Anything with ``breaks`` (K+1,) in m and ``coefficients`` (K, D+1) of P(sigma) in (m/s)^2,
    e.g. :class:`contourfeed.execution.feedpoly.PiecewiseFeed` or :class:`contourfeed.output.fit.FeedFit`."""

    @property
    def breaks(self) -> NDArray[np.float64]: ...

    @property
    def coefficients(self) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class Execution:
    """Samples of an executed feed.

    Parameters
    ----------
    t : (M,) array
        Time in s: 0, T, 2T, ..., and the end time ``duration`` as the last sample.
    s : (M,) array
        Path parameter in m.
    sd : (M,) array
        Feed sqrt(P(s)) in m/s.
    sdd : (M,) array
        Path acceleration P'(s)/2 in m/s^2 (of the part the sample lies in; at a part boundary,
        of the part that starts there).
    part : (M,) int array
        Part of each sample.
    duration : float
        Executed duration in s.
    period : float
        Servo period T in s.
    """

    t: NDArray[np.float64]
    s: NDArray[np.float64]
    sd: NDArray[np.float64]
    sdd: NDArray[np.float64]
    part: NDArray[np.intp]
    duration: float
    period: float


@numba.njit(cache=True, inline="always")
def _horner(c: NDArray[np.float64], x: float) -> float:
    out = 0.0
    for k in range(c.size - 1, -1, -1):
        out = out * x + c[k]
    return out


@numba.njit(cache=True, inline="always")
def _horner_d(c: NDArray[np.float64], x: float) -> float:
    out = 0.0
    for k in range(c.size - 1, 0, -1):
        out = out * x + k * c[k]
    return out


_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


@numba.njit(cache=True)
def _time_between(c, sigma0, sigma1, length, gl_x, gl_w):
    """Time from sigma0 to sigma1 (> sigma0) along a part, integral of ds / sqrt(P), with the
    substitution sigma = sigma1 - (sigma1 - sigma0) x^2, smooth even when P(sigma1) = 0 (a
    stop); inf when P is not positive on the way."""
    span = sigma1 - sigma0
    if span <= 0.0:
        return 0.0
    total = 0.0
    for j in range(gl_x.size):
        p = _horner(c, sigma1 - span * gl_x[j] * gl_x[j])
        if p <= 0.0:
            return np.inf
        total += gl_w[j] * 2.0 * span * gl_x[j] / np.sqrt(p)
    return length * total


@numba.njit(cache=True)
def _rk4(c, a, length, s, w, dt):
    """One RK4 step of ds/dt = w, dw/dt = P'(s)/2; returns (s, w)."""
    k1s = w
    k1w = 0.5 * _horner_d(c, (s - a) / length) / length
    k2s = w + 0.5 * dt * k1w
    k2w = 0.5 * _horner_d(c, (s + 0.5 * dt * k1s - a) / length) / length
    k3s = w + 0.5 * dt * k2w
    k3w = 0.5 * _horner_d(c, (s + 0.5 * dt * k2s - a) / length) / length
    k4s = w + dt * k3w
    k4w = 0.5 * _horner_d(c, (s + dt * k3s - a) / length) / length
    return (s + dt / 6.0 * (k1s + 2.0 * k2s + 2.0 * k3s + k4s),
            w + dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w))


@numba.njit(cache=True)
def _step_kernel(breaks, coefficients, period, max_samples, gl_x, gl_w, t_out, s_out, w_out, a_out, part_out):
    """Returns (samples, duration, status, s); status 0 ok, 1 buffer full, 2 stall at s."""
    n_parts = coefficients.shape[0]
    i = 0
    a = breaks[0]
    length = breaks[1] - breaks[0]
    c = coefficients[0]
    s = a
    w = np.sqrt(max(_horner(c, 0.0), 0.0))
    if w == 0.0 and _horner_d(c, 0.0) <= 0.0:
        return 0, 0.0, 2, s
    t = 0.0
    t_out[0] = 0.0
    s_out[0] = s
    w_out[0] = w
    a_out[0] = 0.5 * _horner_d(c, 0.0) / length
    part_out[0] = 0
    n = 1
    while True:
        rem = period
        while rem > 0.0:
            b = breaks[i + 1]
            s_new, w_new = _rk4(c, a, length, s, w, rem)
            p_new = _horner(c, (s_new - a) / length)
            # accept only a forward step: over a step much longer than a short decelerating
            # part, RK4's extrapolation can land behind the start (then the exact time decides)
            if s <= s_new < b and w_new > 0.0 and p_new > 0.0:
                s = s_new
                w = np.sqrt(p_new)
                break
            # the step would reach the end of the part (or zero feed): the exact time to the end
            sigma = (s - a) / length
            d = b - s
            if d <= 1e-12 * length:
                # within rounding of the end (where P may round to <= 0 at a stop)
                acc = 0.5 * _horner_d(c, sigma) / length
                disc = max(w * w + 2.0 * acc * d, 0.0)
                tau = 2.0 * d / (w + np.sqrt(disc)) if w + np.sqrt(disc) > 0.0 else 0.0
            else:
                tau = _time_between(c, sigma, 1.0, length, gl_x, gl_w)
            if tau > rem:
                if not np.isfinite(tau):
                    return n, t + period - rem, 2, s  # zero feed before the end: a stall
                # RK4 overshot near the end: find where the exact motion is after rem
                lo, hi = sigma, 1.0
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if _time_between(c, sigma, mid, length, gl_x, gl_w) <= rem:
                        lo = mid
                    else:
                        hi = mid
                s = a + lo * length
                w = np.sqrt(max(_horner(c, lo), 0.0))
                break
            rem -= tau
            i += 1
            if i == n_parts:
                duration = t + period - rem
                if n >= max_samples:
                    return n, duration, 1, s
                t_out[n] = duration
                s_out[n] = b
                w_out[n] = np.sqrt(max(_horner(c, 1.0), 0.0))
                a_out[n] = 0.5 * _horner_d(c, 1.0) / length
                part_out[n] = n_parts - 1
                return n + 1, duration, 0, b
            a = b
            length = breaks[i + 1] - breaks[i]
            c = coefficients[i]
            s = a
            w = np.sqrt(max(_horner(c, 0.0), 0.0))
            if w == 0.0 and _horner_d(c, 0.0) <= 0.0:
                return n, t + period - rem, 2, s
        t += period
        if n >= max_samples:
            return n, t, 1, s
        t_out[n] = t
        s_out[n] = s
        w_out[n] = w
        a_out[n] = 0.5 * _horner_d(c, (s - a) / length) / length
        part_out[n] = i
        n += 1


def execute(feed: PiecewiseSquaredFeed, period: float = DEFAULT_PERIOD) -> Execution:
    """Step a squared feed at the servo period from the start of its first part to the end.

    Parameters
    ----------
    feed : PiecewiseSquaredFeed
        The polynomials (e.g. a :class:`~contourfeed.output.fit.FeedFit`).
    period : float
        Servo period T in s (default 1 ms).

    Returns
    -------
    Execution

    Raises
    ------
    FeedProfileError
        When the feed stalls (P reaches zero inside a part, or a part starts at a stop with
        P' <= 0), naming the s position.
    """
    if not (np.isfinite(period) and period > 0):
        raise FeedProfileError(f"servo period must be positive and finite, got {period!r} s")
    pf = PiecewiseFeed(np.asarray(feed.breaks), np.asarray(feed.coefficients))
    breaks = np.ascontiguousarray(pf.breaks)
    coefficients = np.ascontiguousarray(pf.coefficients)
    estimate = pf.duration()
    if not np.isfinite(estimate):
        durations = pf.part_durations()
        k = int(np.flatnonzero(~np.isfinite(durations))[0])
        raise FeedProfileError(
            f"the feed is not positive inside part {k} [{float(breaks[k])!r}, {float(breaks[k + 1])!r}] m: the interpolator stalls"
        )
    capacity = int(estimate / period * 1.05) + pf.n_parts + 16
    while True:
        t = np.empty(capacity)
        s = np.empty(capacity)
        w = np.empty(capacity)
        acc = np.empty(capacity)
        part = np.empty(capacity, dtype=np.intp)
        n, duration, status, s_last = _step_kernel(breaks, coefficients, float(period), capacity, _GL_X, _GL_W,
                                                   t, s, w, acc, part)
        if status == 1:
            if capacity > 2.5 * (estimate / period) + pf.n_parts + 16:
                raise FeedProfileError(
                    f"the interpolator did not reach the end: at s = {float(s_last)!r} m after {float(duration)!r} s, "
                    f"more than twice the feed's duration {float(estimate)!r} s"
                )
            capacity *= 2
            continue
        if status == 2:
            raise FeedProfileError(f"the interpolator stalls at s = {float(s_last)!r} m (t = {float(duration)!r} s): zero feed")
        return Execution(t=t[:n], s=s[:n], sd=w[:n], sdd=acc[:n], part=part[:n], duration=float(duration),
                         period=float(period))
