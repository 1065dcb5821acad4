"""Execute a piecewise-polynomial squared feed at the servo period, as an interpolator would.

The interpolator's law is sdot = sqrt(P(s)) and sddot = dP/ds / 2. Integrating
ds/dt = sqrt(P(s)) directly is singular at a stop (P = 0 is a fixed point of that equation), so
the state is integrated in second-order form, which is regular there:

    ds/dt = w,    dw/dt = P'(s) / 2,

by one classical Runge-Kutta (RK4) step per servo period, after which w is projected back onto
the law, w = sqrt(max(P(s), 0)) (the exact solution keeps w^2 = P(s): d(w^2)/dt = w P'(s)).
From a stop (w = 0, P' > 0) the first stages see sddot = P'/2 and the step is exact for linear
P, i.e. s(t) = s0 + u t^2 / 2 under constant acceleration. Within a part the error is that of
RK4 (4th order in the period T). Where a step would cross the end of a part (or the feed would
reach zero before it), the remaining time tau to the part's end is taken from the local
constant-acceleration model, s_end - s = w tau + a tau^2 / 2 (exact for constant
acceleration; an O(T^3) error otherwise), and the step continues in the next part with the
rest of the period. The last sample is the end of the path at t = duration (a partial period).
For profiles made of constant-acceleration pieces (P linear) the scheme is exact to rounding.

The stepping loop is sequential and compiled with numba.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numba
import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import FeedProfileError
from contourfeed.feedpoly import PiecewiseFeed

DEFAULT_PERIOD = 1e-3
"""Servo period in s."""


class PiecewiseSquaredFeed(Protocol):
    """Anything with ``breaks`` (K+1,) in m and ``coefficients`` (K, D+1) of P(sigma) in (m/s)^2,
    e.g. :class:`contourfeed.feedpoly.PiecewiseFeed` or :class:`contourfeed.fit.FeedFit`."""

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


@numba.njit(cache=True)
def _step_kernel(breaks, coefficients, period, max_samples, t_out, s_out, w_out, a_out, part_out):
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
    n = 0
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
            # RK4 on (s, w), acceleration P'(s)/2
            s1, w1 = s, w
            k1s = w1
            k1w = 0.5 * _horner_d(c, (s1 - a) / length) / length
            s2 = s + 0.5 * rem * k1s
            w2 = w + 0.5 * rem * k1w
            k2s = w2
            k2w = 0.5 * _horner_d(c, (s2 - a) / length) / length
            s3 = s + 0.5 * rem * k2s
            w3 = w + 0.5 * rem * k2w
            k3s = w3
            k3w = 0.5 * _horner_d(c, (s3 - a) / length) / length
            s4 = s + rem * k3s
            w4 = w + rem * k3w
            k4s = w4
            k4w = 0.5 * _horner_d(c, (s4 - a) / length) / length
            s_new = s + rem / 6.0 * (k1s + 2.0 * k2s + 2.0 * k3s + k4s)
            w_new = w + rem / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
            p_new = _horner(c, (s_new - a) / length)
            if s_new < b and w_new > 0.0 and p_new > 0.0:
                s = s_new
                w = np.sqrt(p_new)
                rem = 0.0
                break
            # the step reaches the end of the part (or the feed would reach zero first): the
            # time to the end from the constant-acceleration model at the step's start
            acc = k1w
            d = b - s
            tau = np.inf
            if d <= 0.0:
                tau = 0.0
            elif abs(acc) * d <= 1e-12 * w * w:
                if w > 0.0:
                    tau = d / w
            else:
                disc = w * w + 2.0 * acc * d
                if disc >= 0.0 and w + np.sqrt(disc) > 0.0:
                    tau = 2.0 * d / (w + np.sqrt(disc))
                elif acc < 0.0 and -disc <= 1e-3 * (w * w + 2.0 * abs(acc) * d):
                    tau = -w / acc  # the feed reaches zero at the part end: a stop there
            if tau > rem:
                if s_new >= b and s_new > s:
                    tau = rem * d / (s_new - s)  # the model and RK4 disagree at the end
                else:
                    return n, t + period - rem, 2, s  # zero feed before the end: a stall
            rem -= tau
            i += 1
            if i == n_parts:
                duration = t + period - rem
                if n >= max_samples:
                    return n, duration, 1, s
                t_out[n] = duration
                s_out[n] = b
                w_out[n] = np.sqrt(max(_horner(coefficients[n_parts - 1], 1.0), 0.0))
                a_out[n] = 0.5 * _horner_d(coefficients[n_parts - 1], 1.0) / length
                part_out[n] = n_parts - 1
                return n + 1, duration, 0, s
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
        The polynomials (e.g. a :class:`~contourfeed.fit.FeedFit`).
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
            f"the feed is not positive inside part {k} [{breaks[k]!r}, {breaks[k + 1]!r}] m: the interpolator stalls"
        )
    capacity = int(estimate / period * 1.05) + pf.n_parts + 16
    while True:
        t = np.empty(capacity)
        s = np.empty(capacity)
        w = np.empty(capacity)
        acc = np.empty(capacity)
        part = np.empty(capacity, dtype=np.intp)
        n, duration, status, s_last = _step_kernel(breaks, coefficients, float(period), capacity, t, s, w, acc, part)
        if status == 1:
            capacity *= 2
            continue
        if status == 2:
            raise FeedProfileError(f"the interpolator stalls at s = {s_last!r} m (t = {duration!r} s): zero feed")
        return Execution(t=t[:n], s=s[:n], sd=w[:n], sdd=acc[:n], part=part[:n], duration=float(duration),
                         period=float(period))
