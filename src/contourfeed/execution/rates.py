"""Third-order utilisations of an executed feed: tool jerk and actuator force rate.

The executed profile is that of the interpolator (:mod:`contourfeed.execution.interpolator`):
on every piece a squared-feed polynomial P(s), so that (with ' = d/ds)

    sd = sqrt(P),    sdd = P' / 2,    sddd = sd * P'' / 2,

and the path x(s) has analytic x', x'' (the segments) and x'''
(:func:`contourfeed.path.third_derivative.path_third_derivative`).

Inside a piece the quantities are analytic:

- tool jerk per axis ``d3x/dt3 = x' sddd + 3 x'' sd sdd + x''' sd^3
  = sqrt(P) (x' P''/2 + 3/2 x'' P' + x''' P)``; utilisation ``|jerk_i| / J_i`` on the axes
  with a finite limit;
- actuator force rate ``d tau / dt`` of ``tau = m sdd + b sd^2 + c sd + g`` (c = viscous q',
  the reduction of :mod:`contourfeed.dynamics`): ``m sddd + (m' + 2 b) sd sdd + b' sd^3 + g' sd
  + c sdd + c' sd^2`` with ``c' = viscous q''`` and m', b', g' by three-point differences of
  the exact path dynamics along the segment
  (:func:`contourfeed.dynamics.third_order.term_derivatives`).

They are sampled at every servo step and at :data:`SAMPLES_PER_PIECE` points of every piece
(both ends included, each with the piece's own polynomial and segment), vectorised over all
pieces.

At every boundary of two pieces (a piece boundary inside a segment, or a segment join such as
a line meeting an arc, where x'' jumps) the tool acceleration ``x' sdd + x'' sd^2`` and the
actuator force without Coulomb friction may jump; so may they at the start and the end of
the path, from and to rest (acceleration 0, force g). A jump Delta is an infinite jerk; it is
measured as the jerk a difference over :data:`STEP_TIME` would see, utilisation
``|Delta| / (limit * STEP_TIME)``, independent of the servo period. The place of each such
peak says which kind of boundary it is (:data:`contourfeed.execution.peaks.PLACES`):
``piece`` (the path's x' and x'' are continuous there: a boundary of the feed's pieces alone,
e.g. a block split into parts), ``join`` (x' or x'' jumps: a line meeting an arc, a corner),
``stop`` (either, with the feed at rest on both sides), ``start``, ``end``.

The Coulomb term ``coulomb sign(q')`` is constant between reversals; its step where an
actuator reverses, starts or stops cannot be avoided by any feed and is excluded from the
force rate, and counted apart (:class:`CoulombSteps`: the sign of q' changes between
consecutive piece samples, or at the path's ends from and to rest).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.dynamics.intervals import evaluate_points
from contourfeed.dynamics.third_order import AXES, ThirdOrderLimits, term_derivatives
from contourfeed.execution.feedpoly import PiecewiseFeed, polyder_sigma, polyval_sigma
from contourfeed.execution.interpolator import Execution
from contourfeed.execution.peaks import PLACES, LimitPeak, largest
from contourfeed.machines.base import Machine
from contourfeed.path import Path
from contourfeed.path.third_derivative import path_third_derivative

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Time (s) over which a step (a jump of the tool acceleration or of the actuator force at a
#: boundary of two pieces) is measured: the jerk or force rate a difference over 10 us sees,
#: ``|Delta| / STEP_TIME``. Fixed, so the verdict does not depend on the servo period.
STEP_TIME = 1e-5

#: Samples of every piece (equally spaced in its normalised parameter, both ends included).
SAMPLES_PER_PIECE = 21

#: Samples per evaluation of the path dynamics (bounds the scratch memory).
CHUNK = 32768

#: |q'| at or below this (m/m, rad/m) counts as no motion for the Coulomb steps.
MOTION_THRESHOLD = 1e-12

#: A boundary where x' and x'' agree on both sides within this (relative, plus as much
#: absolute in 1/m) is a ``piece`` boundary (the feed's alone), else a ``join`` (the path's).
GEOMETRY_TOLERANCE = 1e-7

#: P at or below this share of the largest P bound (sum |c_k|) counts as rest (a ``stop``).
REST_TOLERANCE = 1e-12

TOOL_JERK, FORCE_RATE = "tool_jerk", "actuator_force_rate"

__all__ = ["SAMPLES_PER_PIECE", "STEP_TIME", "CoulombSteps", "ThirdOrderMeasurement", "feed_derivatives",
           "force_rate", "measure_third_order", "tool_jerk"]


@dataclass(frozen=True)
class CoulombSteps:
    """The steps of the Coulomb friction (excluded from the force rate).

    Attributes
    ----------
    count : int
        Steps (actuator reversals, starts and stops) over the path, all actuators.
    largest : float
        The largest step |Delta coulomb sign(q')|, N (N m for rotary actuators).
    line : int
        Line of the block of the largest step.
    s, t : float
        Its place, m and s.
    actuator : str or None
        Its actuator (None when there is no step).
    """

    count: int
    largest: float
    line: int
    s: float
    t: float
    actuator: str | None

    def to_json_dict(self) -> dict[str, object]:
        return {"count": self.count, "largest_N": self.largest, "line": self.line, "s_m": self.s, "t_s": self.t,
                "actuator": self.actuator}


@dataclass(frozen=True)
class ThirdOrderMeasurement:
    """What :func:`measure_third_order` found.

    Attributes
    ----------
    limits : ThirdOrderLimits
        The limits measured against (jerk (6,) m/s^3, rad/s^3; force rate (n,) N/s).
    peaks : dict of str to LimitPeak
        ``tool_jerk`` and/or ``actuator_force_rate``: the largest utilisation, inside a piece
        or a step, whichever is larger (its ``place`` says which).
    by_place : dict of str to dict of str to LimitPeak
        The largest utilisation of each limit per place (``inside``, ``piece``, ``join``,
        ``stop``, ``start``, ``end``).
    coulomb : CoulombSteps or None
        With a force-rate limit: the Coulomb steps, excluded from it.
    sources : dict of str to str
        Where each limit came from (``"option"``, ``"header"``, ``"machine"``).
    """

    limits: ThirdOrderLimits
    peaks: dict[str, LimitPeak]
    by_place: dict[str, dict[str, LimitPeak]]
    coulomb: CoulombSteps | None
    sources: dict[str, str]

    def to_json_dict(self) -> dict[str, object]:
        """The ``"third_order"`` entry of the verification's JSON."""
        listed = lambda a: None if a is None else [float(x) if np.isfinite(x) else None for x in a]  # noqa: E731
        return {"jerk_limit": listed(self.limits.jerk), "force_rate_limit": listed(self.limits.force_rate),
                "sources": dict(self.sources), "step_time_s": STEP_TIME, "samples_per_piece": SAMPLES_PER_PIECE,
                "peaks_by_place": {place: {name: peak.to_json_dict() for name, peak in peaks.items()}
                                   for place, peaks in self.by_place.items()},
                **({} if self.coulomb is None else {"coulomb_steps": self.coulomb.to_json_dict()})}


def _column(a: FloatArray) -> FloatArray:
    """A per-sample scalar (N,) as a column (N, 1), to scale rows of axes or actuators."""
    return a[:, None]


def tool_jerk(path: Path, s: FloatArray, segment: IntArray, p: FloatArray, dp: FloatArray,
              ddp: FloatArray) -> FloatArray:
    """Tool jerk d3x/dt3 (N, 6) (m/s^3, rad/s^3) of the squared feed P along the path.

    Parameters
    ----------
    path : Path
    s : ndarray (N,)
        Global path parameter (m).
    segment : ndarray of int (N,)
        Segment of every sample.
    p, dp, ddp : ndarray (N,)
        P (m/s)^2 (>= 0), P' = dP/ds (m/s^2) and P'' (1/s^2) at the samples.

    Returns
    -------
    ndarray (N, 6)
        ``x' sddd + 3 x'' sd sdd + x''' sd^3 = sqrt(P) (x' P''/2 + 3/2 x'' P' + x''' P)``.
    """
    _, dx, ddx = path.evaluate(s, segment)
    dddx = path_third_derivative(path, s, segment)
    col = _column
    return col(np.sqrt(p)) * (dx * col(0.5 * ddp) + ddx * col(1.5 * dp) + dddx * col(p))


def force_rate(machine: Machine, path: Path, s: FloatArray, segment: IntArray, p: FloatArray, dp: FloatArray,
               ddp: FloatArray, source: str | None = None) -> tuple[FloatArray, FloatArray]:
    """Actuator force rate d tau/dt without Coulomb friction (N, n) (N/s) and q' (N, n).

    Parameters are those of :func:`tool_jerk` (plus the machine and a file name for errors).

    Returns
    -------
    rate : ndarray (N, n)
        ``m sddd + (m' + 2 b) sd sdd + b' sd^3 + g' sd + c sdd + c' sd^2`` (c = viscous q',
        c' = viscous q''; m', b', g' by differences,
        :func:`contourfeed.dynamics.third_order.term_derivatives`).
    dq : ndarray (N, n)
        q' at the samples (the direction of every actuator's motion).
    """
    d = term_derivatives(machine, path, s, segment, source, np.inf)
    viscous = np.asarray(machine.friction.viscous, dtype=float)
    sd = np.sqrt(p)
    sdd, sddd = 0.5 * dp, 0.5 * sd * ddp
    col = _column
    rate = (d["m"] * col(sddd) + (d["dm"] + 2.0 * d["b"]) * col(sd * sdd) + d["db"] * col(sd**3)
            + d["dg"] * col(sd) + viscous * d["dq"] * col(sdd) + viscous * d["ddq"] * col(p))
    return rate, d["dq"]


def feed_derivatives(feed: PiecewiseFeed, k: IntArray, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """P (clipped at 0), P' and P'' (d/ds) of pieces k (N,) of ``feed`` at s (N,) (m)."""
    breaks = np.asarray(feed.breaks, dtype=float)
    c0 = np.asarray(feed.coefficients, dtype=float)[k]
    c1 = polyder_sigma(c0)
    length = breaks[k + 1] - breaks[k]
    sigma = np.clip((s - breaks[k]) / length, 0.0, 1.0)
    return (np.maximum(polyval_sigma(c0, sigma), 0.0), polyval_sigma(c1, sigma) / length,
            polyval_sigma(polyder_sigma(c1), sigma) / length**2)


class _Worst:
    """The largest peak of every limit, per place and overall."""

    def __init__(self) -> None:
        self.by_place: dict[str, dict[str, LimitPeak]] = {}

    def keep(self, name: str, peak: LimitPeak) -> None:
        place = self.by_place.setdefault(peak.place or "inside", {})
        if name not in place or peak.value > place[name].value:
            place[name] = peak

    def overall(self) -> dict[str, LimitPeak]:
        out: dict[str, LimitPeak] = {}
        for peaks in self.by_place.values():
            for name, peak in peaks.items():
                if name not in out or peak.value > out[name].value:
                    out[name] = peak
        return {name: out[name] for name in (TOOL_JERK, FORCE_RATE) if name in out}


class _Coulomb:
    """Counts the sign changes of q' along the ordered piece samples (chunk by chunk)."""

    def __init__(self, coulomb: FloatArray, names: tuple[str, ...]) -> None:
        self.coulomb = coulomb
        self.names = names
        self.last = np.zeros(coulomb.size)  # at rest before the start
        self.count = 0
        self.best = CoulombSteps(0, 0.0, 0, 0.0, 0.0, None)

    def _record(self, jump: FloatArray, lines: IntArray, s: FloatArray, t: FloatArray) -> None:
        self.count += int(np.count_nonzero(jump > 0.0))
        peak = largest(jump, self.names, lines, s, t)
        if peak.value > self.best.largest:
            self.best = CoulombSteps(0, peak.value, peak.line, peak.s, peak.t, peak.actuator)

    def feed(self, dq: FloatArray, lines: IntArray, s: FloatArray, t: FloatArray) -> None:
        sign = np.sign(np.where(np.abs(dq) > MOTION_THRESHOLD, dq, 0.0))
        steps = np.diff(np.vstack([self.last[None], sign]), axis=0)
        self._record(np.abs(steps) * self.coulomb, lines, s, t)
        self.last = sign[-1]

    def finish(self, line: int, s: float, t: float) -> CoulombSteps:
        self._record((np.abs(self.last) * self.coulomb)[None], np.array([line]), np.array([s]), np.array([t]))
        b = self.best
        return CoulombSteps(self.count, b.largest, b.line, b.s, b.t, b.actuator)


class _Measure:
    """The executed feed and path with the limits: evaluates samples and boundaries."""

    def __init__(self, machine: Machine, path: Path, run: Execution, feed: PiecewiseFeed,
                 piece_segment: IntArray, piece_line: IntArray, limits: ThirdOrderLimits,
                 source: str | None) -> None:
        self.machine, self.path, self.run, self.source = machine, path, run, source
        self.breaks = np.asarray(feed.breaks, dtype=float)
        self.c0 = np.asarray(feed.coefficients, dtype=float)
        self.c1 = polyder_sigma(self.c0)
        self.c2 = polyder_sigma(self.c1)
        self.segment = np.asarray(piece_segment, dtype=np.int64)
        self.line = np.asarray(piece_line, dtype=np.int64)
        jerk = limits.jerk
        self.jerk = None if jerk is None or not np.isfinite(jerk).any() else np.asarray(jerk, dtype=float)
        rate = limits.force_rate
        self.rate = None if rate is None or not np.isfinite(rate).any() else np.asarray(rate, dtype=float)
        self.viscous = np.asarray(machine.friction.viscous, dtype=float)
        self.names = tuple(machine.actuator_names)
        self.worst = _Worst()
        self.coulomb = None if self.rate is None else _Coulomb(np.asarray(machine.friction.coulomb, float), self.names)

    def time_at(self, s: FloatArray) -> FloatArray:
        """Time (s) at s: linear between the servo steps."""
        return np.interp(s, self.run.s, self.run.t)

    def squared_feed(self, k: IntArray, sigma: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """P (clipped at 0), P' and P'' (d/ds) of pieces k at their normalised parameter sigma."""
        length = self.breaks[k + 1] - self.breaks[k]
        p = np.maximum(polyval_sigma(self.c0[k], sigma), 0.0)
        return p, polyval_sigma(self.c1[k], sigma) / length, polyval_sigma(self.c2[k], sigma) / length**2

    def interior(self, s: FloatArray, k: IntArray, t: FloatArray, coulomb: bool = False) -> None:
        """The analytic jerk and force rate at samples s (N,) of pieces k (N,)."""
        sigma = np.clip((s - self.breaks[k]) / (self.breaks[k + 1] - self.breaks[k]), 0.0, 1.0)
        p, dp, ddp = self.squared_feed(k, sigma)
        seg, lines = self.segment[k], self.line[k]
        if self.jerk is not None:
            jerk = tool_jerk(self.path, s, seg, p, dp, ddp)
            self.worst.keep(TOOL_JERK, largest(np.abs(jerk) / self.jerk, AXES, lines, s, t, "inside"))
        if self.rate is not None:
            rate, dq = force_rate(self.machine, self.path, s, seg, p, dp, ddp, self.source)
            self.worst.keep(FORCE_RATE, largest(np.abs(rate) / self.rate, self.names, lines, s, t, "inside"))
            if coulomb and self.coulomb is not None:
                self.coulomb.feed(dq, lines, s, t)

    def _end_states(self, s: FloatArray, k: IntArray, sigma: float) -> tuple[FloatArray, ...]:
        """P, tool acceleration (N, 6), force without Coulomb (N, n), gravity (N, n) and the
        geometry x', x'' (N, 12) at one end (sigma 0 or 1) of pieces k, with their own
        polynomial and segment."""
        p, dp, _ = self.squared_feed(k, np.full(k.size, sigma))
        seg = self.segment[k]
        _, dx, ddx = self.path.evaluate(s, seg)
        acc = dx * (0.5 * dp)[:, None] + ddx * p[:, None]
        geometry = np.hstack([dx, ddx])
        if self.rate is None:
            return p, acc, np.zeros((k.size, 0)), np.zeros((k.size, 0)), geometry
        f = evaluate_points(self.machine, self.path, s, seg, source=self.source, jacobian_condition_limit=np.inf)
        force = (f["m"] * (0.5 * dp)[:, None] + f["b"] * p[:, None] + self.viscous * f["dq"] * np.sqrt(p)[:, None]
                 + f["g"])
        return p, acc, force, f["g"], geometry

    def steps(self) -> None:
        """The jumps at every piece boundary and at the path's ends (from and to rest)."""
        n_pieces = self.c0.shape[0]
        pieces = np.arange(n_pieces)
        p0, acc0, force0, g0, geometry0 = self._end_states(self.breaks[:-1], pieces, 0.0)
        p1, acc1, force1, g1, geometry1 = self._end_states(self.breaks[1:], pieces, 1.0)
        # boundary b = 0..K: before = end of piece b-1 (rest at b = 0), after = start of piece b
        # (rest at b = K); rest: no acceleration, the force of gravity alone
        acc_before = np.vstack([np.zeros((1, 6)), acc1])
        acc_after = np.vstack([acc0, np.zeros((1, 6))])
        force_before = np.vstack([g0[:1], force1])
        force_after = np.vstack([force0, g1[-1:]])
        s = self.breaks
        t = self.time_at(s)
        lines = np.concatenate([self.line, self.line[-1:]])
        place = np.full(n_pieces + 1, "join", dtype=object)
        jump = np.abs(geometry0[1:] - geometry1[:-1])
        scale = 1.0 + np.abs(geometry1[:-1])
        place[1:-1][np.all(jump <= GEOMETRY_TOLERANCE * scale, axis=1)] = "piece"
        rest = REST_TOLERANCE * float(np.abs(self.c0).sum(axis=1).max())  # P within rounding of 0
        place[1:-1][(p1[:-1] <= rest) & (p0[1:] <= rest)] = "stop"
        place[0], place[-1] = "start", "end"
        for kind in PLACES[1:]:
            chosen = np.flatnonzero(place == kind)
            if not chosen.size:
                continue
            if self.jerk is not None:
                jump = np.abs(acc_after[chosen] - acc_before[chosen]) / (self.jerk * STEP_TIME)
                self.worst.keep(TOOL_JERK, largest(jump, AXES, lines[chosen], s[chosen], t[chosen], kind))
            if self.rate is not None:
                jump = np.abs(force_after[chosen] - force_before[chosen]) / (self.rate * STEP_TIME)
                self.worst.keep(FORCE_RATE, largest(jump, self.names, lines[chosen], s[chosen], t[chosen], kind))


def measure_third_order(machine: Machine, path: Path, run: Execution, feed: PiecewiseFeed,
                        piece_segment: IntArray, piece_line: IntArray, limits: ThirdOrderLimits, *,
                        source: str | None = None, sources: dict[str, str] | None = None) -> ThirdOrderMeasurement:
    """The largest tool-jerk and actuator force-rate utilisations of an executed feed.

    Parameters
    ----------
    machine : Machine
    path : Path
        The path the feed runs along.
    run : Execution
        The servo steps of ``feed`` (:func:`contourfeed.execution.interpolator.execute`).
    feed : PiecewiseFeed
        The squared feed (K pieces; each inside one path segment).
    piece_segment, piece_line : ndarray of int (K,)
        Path segment and source line of every piece.
    limits : ThirdOrderLimits
        Tool jerk (6,) m/s^3, rad/s^3 and force rate (n,) N/s; ``inf`` or None: none.
    source : str, optional
        File name for error messages.
    sources : dict, optional
        Where each limit came from (reported as is).

    Returns
    -------
    ThirdOrderMeasurement
        Peaks inside the pieces and steps (see the module docstring); the Coulomb steps with
        a force-rate limit.
    """
    m = _Measure(machine, path, run, feed, piece_segment, piece_line, limits, source)
    n_pieces = m.c0.shape[0]
    sigma = np.linspace(0.0, 1.0, SAMPLES_PER_PIECE)
    per_chunk = max(1, CHUNK // SAMPLES_PER_PIECE)
    for first in range(0, n_pieces, per_chunk):
        k = np.repeat(np.arange(first, min(first + per_chunk, n_pieces)), SAMPLES_PER_PIECE)
        s = m.breaks[k] + np.tile(sigma, k.size // SAMPLES_PER_PIECE) * (m.breaks[k + 1] - m.breaks[k])
        m.interior(s, k, m.time_at(s), coulomb=True)
    for first in range(0, run.s.size, CHUNK):
        part = slice(first, first + CHUNK)
        m.interior(run.s[part], np.minimum(run.part[part], n_pieces - 1).astype(np.int64), run.t[part])
    m.steps()
    coulomb = None if m.coulomb is None else m.coulomb.finish(int(m.line[-1]), float(m.breaks[-1]),
                                                              float(run.t[-1]))
    return ThirdOrderMeasurement(limits, m.worst.overall(), m.worst.by_place, coulomb, dict(sources or {}))
