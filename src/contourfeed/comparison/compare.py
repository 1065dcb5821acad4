"""The comparison of the model-based method with the conventional ones on one program.

Every method runs on the same smoothed path with the same corner and stop policy
(:mod:`contourfeed.planning.corner_policy`); each method's feed is then executed at the servo period
against the exact model (:func:`contourfeed.execution.check.check_execution`), so the report
shows what each method really demands of the machine:

``model_based``
    the time-optimal feed under the model's actuator speed and force limits
    (:func:`contourfeed.planning.optimize.optimize_program`);
``conventional_tool``, ``conventional_actuator``
    the same solver under constant tool-space axis or actuator limits
    (:mod:`contourfeed.comparison.solved`);
``trapezoid_tool``, ``sin2_tool``
    the classical per-block velocity profiles under the constant tool-space limits
    (:mod:`contourfeed.comparison.classical`);
``conventional_tool_tuned``
    ``conventional_tool`` with its box scaled up by the largest common factor this program
    allows (:mod:`contourfeed.comparison.tuned`): the best any constant-limit controller could
    do on it, so the model-based gain over it is a lower bound.

A method whose feed exceeds a limit somewhere is reported with a utilisation above 1 and
``within_limits = false``: never clipped, never dropped.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from contourfeed.planning.block_times import handovers
from contourfeed.comparison.classical import ClassicalProfile, classical_profile
from contourfeed.comparison.tuned import Tuning, scaled_tool_limits, tune_factor
from contourfeed.comparison.solved import (
    conventional_actuator_rows,
    conventional_tool_rows,
    solve_with_rows,
)
from contourfeed.conventional import ActuatorConstantLimits, ToolLimits, actuator_limits, tool_limits
from contourfeed.errors import InfeasibleError
from contourfeed.execution.interpolator import DEFAULT_PERIOD
from contourfeed.execution.check import ExecutionCheck, check_execution, feed_from_profile
from contourfeed.execution.feedpoly import PiecewiseFeed, restrict
from contourfeed.path.grid import DEFAULT_SPACING
from contourfeed.nc.program import Motion, Program
from contourfeed.planning.optimize import OptimizationResult, optimize_program
from contourfeed.dynamics.intervals import interval_terms
from contourfeed.machines import load_machine
from contourfeed.machines.base import Machine
from contourfeed.planning.rows import program_rows
from contourfeed.topp import BoundaryConditions, FeedProfile, solve

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Methods in report order.
METHODS = ("model_based", "conventional_tool", "conventional_actuator", "trapezoid_tool", "sin2_tool",
           "conventional_tool_tuned")
LABELS = {
    "model_based": "model-based (speed and force limits of the model)",
    "conventional_tool": "conventional: constant tool-space axis limits, time-optimal",
    "conventional_actuator": "conventional: constant actuator speed/acceleration limits, time-optimal",
    "trapezoid_tool": "classical per-block trapezoidal profile, tool-space limits",
    "sin2_tool": "classical per-block sin^2 profile, tool-space limits",
    "conventional_tool_tuned": "conventional: the tool-space box scaled up as far as this program allows, time-optimal",
}
#: Methods that use the constant tool-space limits.
TOOL_METHODS = ("conventional_tool", "trapezoid_tool", "sin2_tool", "conventional_tool_tuned")
#: A utilisation up to 1 + this counts as within the limits (the rows hold at grid points; in
#: between, the discretisation leaves a small excess).
TOLERANCE = 1e-3

Progress = Callable[[str], None]


@dataclass(frozen=True)
class MethodResult:
    """One method's feed and what it demands of the machine.

    Attributes
    ----------
    name, label : str
    status : str
        ``"ok"`` or ``"infeasible"`` (the method found no feed: e.g. a path that moves an
        axis its constant limits do not cover).
    message : str
    feed : PiecewiseFeed or None
        sd^2 over global s.
    part_segment : ndarray of int (K,) or None
    check : ExecutionCheck or None
        The execution against the exact model.
    duration, feed_duration : float
        Whole program (motion and dwells) and G1/G2/G3 blocks only, s: the feed's exact time
        integral (of ds / sd, per part).
    executed_duration : float
        Whole program as the interpolator ran it at the servo period, s (equal to ``duration``
        up to the interpolator's integration error).
    block_durations : tuple of float
        Per motion block, s.
    profile : FeedProfile or None
        The solver's result (solved methods).
    """

    name: str
    label: str
    status: str
    message: str = ""
    feed: PiecewiseFeed | None = None
    part_segment: IntArray | None = None
    check: ExecutionCheck | None = None
    duration: float = math.inf
    feed_duration: float = math.inf
    executed_duration: float = math.inf
    block_durations: tuple[float, ...] = ()
    profile: FeedProfile | None = None
    tuning: Tuning | None = None

    @property
    def max_utilization(self) -> dict[str, float]:
        return {} if self.check is None else self.check.max_utilization

    @property
    def within_limits(self) -> bool:
        return self.check is not None and self.check.within_limits(TOLERANCE)


@dataclass(frozen=True)
class Comparison:
    """All methods on one program (see the module docstring)."""

    optimization: OptimizationResult
    tool_limits: ToolLimits | None
    actuator_limits: ActuatorConstantLimits | None
    methods: dict[str, MethodResult]
    period: float
    timing: dict[str, float] = field(default_factory=dict)
    curves: FeedProfile | None = None

    @property
    def reference(self) -> MethodResult:
        return self.methods["model_based"]

    def speedup(self, name: str, feed_blocks: bool = False) -> float:
        """How many times faster the model-based method is than ``name`` (duration ratio)."""
        key = "feed_duration" if feed_blocks else "duration"
        ref = getattr(self.reference, key)
        other = getattr(self.methods[name], key)
        return other / ref if ref > 0 else math.nan

    def report(self) -> dict[str, object]:
        """The report JSON's content."""
        opt = self.optimization
        methods = {}
        for name, m in self.methods.items():
            methods[name] = {
                "label": m.label,
                "status": m.status,
                "message": m.message,
                "duration_s": _finite(m.duration),
                "feed_duration_s": _finite(m.feed_duration),
                "executed_duration_s": _finite(m.executed_duration),
                "model_based_speedup": _finite(self.speedup(name)),
                "model_based_feed_speedup": _finite(self.speedup(name, feed_blocks=True)),
                "max_utilization": m.max_utilization,
                "within_limits": m.within_limits,
                "peaks": {} if m.check is None else {k: w.to_json_dict() for k, w in m.check.peaks.items()},
                "block_durations": [{"line": motion.line, "kind": motion.kind, "duration_s": t}
                                    for motion, t in zip(opt.program.motions, m.block_durations)],
            }
            if m.tuning is not None:
                methods[name]["tuning"] = m.tuning.to_json_dict()
        tl, al = self.tool_limits, self.actuator_limits
        return {
            "program": opt.program.source,
            "machine": opt.machine.name,
            "servo_period_s": self.period,
            "utilization_tolerance": TOLERANCE,
            "methods": methods,
            "conventional_limits": {
                "tool": None if tl is None else {
                    "source": tl.source, "axes": "XYZABC", "velocity": tl.velocity.tolist(),
                    "acceleration": tl.acceleration.tolist(), "description": tl.describe()},
                "actuator": None if al is None else {
                    "source": al.source, "actuators": list(al.actuator_names), "speed": al.speed.tolist(),
                    "acceleration": al.acceleration.tolist(), "description": al.describe()},
            },
            "optimization": opt.report(),
            "timing": dict(self.timing),
        }

    def table(self) -> str:
        """The comparison table as text."""
        head = (f"{'method':24s} {'duration':>10s} {'feed blocks':>12s} {'speed-up':>9s} {'(feed)':>7s} "
                f"{'force':>7s} {'speed':>7s}  verdict")
        lines = [head, "-" * len(head)]
        for name, m in self.methods.items():
            use = m.max_utilization
            verdict = ("infeasible: " + m.message[:60]) if m.check is None else (
                "within limits" if m.within_limits else "EXCEEDS " + ", ".join(
                    k for k, v in use.items() if v > 1 + TOLERANCE))
            lines.append(f"{name:24s} {_s(m.duration):>10s} {_s(m.feed_duration):>12s} "
                         f"{_x(self.speedup(name)):>9s} {_x(self.speedup(name, True)):>7s} "
                         f"{_u(use.get('actuator_force')):>7s} {_u(use.get('actuator_speed')):>7s}  {verdict}")
        tuned = self.methods.get("conventional_tool_tuned")
        if tuned is not None and tuned.tuning is not None:
            t = tuned.tuning
            lines.append(f"conventional_tool_tuned: the certified box x{t.factor:.4f} ({t.candidates} candidates "
                         f"executed; largest utilisation {t.peak:.4f}); model-based gain {_x(self.speedup('conventional_tool'))} "
                         f"over the certified box, {_x(self.speedup('conventional_tool_tuned'))} over the tuned one "
                         "(a lower bound)")
        lines.append("speed-up: a method's duration / the model-based duration (whole program; feed blocks "
                     "G1/G2/G3 only); force, speed: largest utilisation of the actuator limits, executed at "
                     f"{self.period * 1e3:g} ms against the exact model")
        return "\n".join(lines)


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _s(value: float) -> str:
    return f"{value:.4f} s" if math.isfinite(value) else "-"


def _x(value: float) -> str:
    return f"{value:.2f}" if math.isfinite(value) else "-"


def _u(value: float | None) -> str:
    return "-" if value is None else f"{value:.4f}"


def _dwell_time(program: Program) -> float:
    return float(sum(item.seconds for item in program.items if not isinstance(item, Motion) and item.kind == "dwell"))


def _evaluate(name: str, opt: OptimizationResult, feed: PiecewiseFeed, part_segment: IntArray, period: float,
              profile: FeedProfile | None = None) -> MethodResult:
    """Execute a method's feed, measure it and split its time per block."""
    check = check_execution(opt.machine, opt.path, feed, part_segment, period=period)
    cumulative = np.concatenate([[0.0], np.cumsum(feed.part_durations())])
    per_block = feed_block_durations(opt, feed, cumulative)
    kinds = np.array([m.kind in ("line", "arc", "nurbs") for m in opt.program.motions])
    dwell = _dwell_time(opt.program)
    return MethodResult(name=name, label=LABELS[name], status="ok", feed=feed, part_segment=part_segment,
                        check=check, duration=float(cumulative[-1]) + dwell, executed_duration=check.duration + dwell,
                        feed_duration=float(np.sum(per_block[kinds])),
                        block_durations=tuple(float(v) for v in per_block), profile=profile)


def feed_block_durations(opt: OptimizationResult, feed: PiecewiseFeed, cumulative: FloatArray) -> FloatArray:
    """Time (s) in every motion block of a method's feed (len(program.motions),).

    The path is cut where one block hands over to the next
    (:func:`contourfeed.planning.block_times.handovers`); the time at a cut inside a part is the exact
    time integral over the part's polynomial restricted to the part's share before the cut.
    """
    s, blocks = handovers(opt.path, opt.program)
    k = feed.part_index(s)
    sigma = np.clip((s - feed.breaks[k]) / feed.lengths[k], 0.0, 1.0)
    times = cumulative[k].copy()
    for i in np.flatnonzero(sigma > 1e-12):
        c = restrict(feed.coefficients[k[i]], 0.0, float(sigma[i]))
        sub = PiecewiseFeed(np.array([0.0, sigma[i] * feed.lengths[k[i]]]), c[None, :])
        times[i] += sub.duration()
    times = np.append(times, cumulative[-1])
    return np.bincount(blocks, weights=np.diff(times), minlength=len(opt.program.motions))


def _solved(name: str, opt: OptimizationResult, profile: FeedProfile, period: float) -> MethodResult:
    if not profile.success:
        return MethodResult(name=name, label=LABELS[name], status="infeasible", message=profile.message,
                            profile=profile)
    return _evaluate(name, opt, feed_from_profile(profile.s, profile.sd), opt.grid.segment, period, profile)


def _derive_limits(machine: Machine, want_tool: bool, want_actuator: bool
                   ) -> tuple[ToolLimits | None, ActuatorConstantLimits | None]:
    return (tool_limits(machine) if want_tool else None,
            actuator_limits(machine) if want_actuator else None)


class _Pending:
    """The constant limits, derived in a forked process where the platform forks, else here.

    Any failure of the helper process (or none available) falls back to deriving here, which
    raises the proper error if the derivation itself fails.
    """

    def __init__(self, machine: Machine, want_tool: bool, want_actuator: bool) -> None:
        self.args = (machine, want_tool, want_actuator)
        self.pool = None
        self.job = None
        if (want_tool or want_actuator) and "fork" in multiprocessing.get_all_start_methods():
            try:
                self.pool = multiprocessing.get_context("fork").Pool(1)
                self.job = self.pool.apply_async(_derive_limits, self.args)
            except (OSError, RuntimeError):
                self.close()

    def result(self) -> tuple[ToolLimits | None, ActuatorConstantLimits | None]:
        if self.job is not None:
            try:
                return self.job.get()
            except Exception:  # noqa: BLE001 - derive here instead, with its own errors
                pass
        return _derive_limits(*self.args)

    def close(self) -> None:
        """Stop the helper process (at once: its result is either taken or not wanted)."""
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None


def _derive_in_background(machine: Machine, want_tool: bool, want_actuator: bool) -> _Pending:
    return _Pending(machine, want_tool, want_actuator)


def model_based_curves(opt: OptimizationResult) -> FeedProfile:
    """The model-based problem on its final grid with the solver's step-1 curves (for the feed plot).

    :func:`~contourfeed.planning.optimize.optimize_program` solves in chunks without the curves; this
    rebuilds the same rows on the same (refined) grid and solves once with them.
    """
    terms = interval_terms(opt.machine, opt.path, opt.grid, source=opt.program.source)
    rows = program_rows(opt.machine, terms, opt.path.segment_feeds[opt.grid.segment])
    return solve(opt.grid.s, rows, _boundary(opt), curves=True)


def _boundary(opt: OptimizationResult) -> BoundaryConditions:
    """The model-based method's corner and stop bounds on its grid."""
    return BoundaryConditions(sd_start=0.0, sd_end=0.0,
                              sd_max={int(opt.grid.segment_start[c.point]): c.sd_max for c in opt.corners})


def compare_program(
    program: Program | str | os.PathLike[str],
    machine: object = "hexaglide",
    *,
    origin: FloatArray | tuple[float, float, float] | None = None,
    corner_feed: float | None = None,
    blend_tolerance: float | None = None,
    exact_stop: bool = False,
    blend_rapids: bool = False,
    grid_spacing: float = DEFAULT_SPACING,
    period: float = DEFAULT_PERIOD,
    tool: ToolLimits | None = None,
    actuator: ActuatorConstantLimits | None = None,
    methods: tuple[str, ...] = METHODS,
    progress: Progress | None = None,
    optimization: OptimizationResult | None = None,
    curves: bool = True,
) -> Comparison:
    """Run every method on ``program`` and execute each against the exact model.

    Parameters
    ----------
    program, machine, origin, corner_feed, blend_tolerance, exact_stop, blend_rapids, grid_spacing
        As for :func:`contourfeed.planning.optimize.optimize_program` (SI units).
    period : float
        Servo period of the execution (s).
    tool, actuator : optional
        The conventional constant limits; default :func:`contourfeed.conventional.tool_limits`
        and :func:`~contourfeed.conventional.actuator_limits` of the machine.
    methods : tuple of str
        Which of :data:`METHODS` to run (``model_based`` always runs). Only the constant limits
        the chosen methods use are derived (the others are ``None`` in the result).
    progress : callable, optional
        Called with each step's name as it starts.
    optimization : OptimizationResult, optional
        The model-based result of this program on this machine, if already computed (e.g. by
        :func:`contourfeed.output.emit.optimize_and_emit`); then ``program`` and the optimisation
        keywords are not used again.
    curves : bool
        Re-solve the model-based rows with the step-1 curves (for the feed plot).

    Returns
    -------
    Comparison

    Raises
    ------
    InfeasibleError
        When the model-based problem itself is infeasible.
    """
    tick = progress or (lambda step: None)
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ValueError(f"unknown methods {unknown}; choose from {METHODS}")
    timing: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timing[f"{name}_s"] = now - clock
        clock = now

    machine_obj = load_machine(machine)
    # The constant limits' derivation (numpy, seconds) does not depend on the program: derive
    # them in a second process while this one optimises (and compiles its kernels).
    want_tool = tool is None and any(m in methods for m in TOOL_METHODS)
    pending = _derive_in_background(machine_obj, want_tool, actuator is None and "conventional_actuator" in methods)
    try:
        tick("model_based")
        if optimization is None:
            opt = optimize_program(program, machine_obj, origin=origin, corner_feed=corner_feed,
                                   blend_tolerance=blend_tolerance, exact_stop=exact_stop, blend_rapids=blend_rapids,
                                   grid_spacing=grid_spacing).raise_for_status()
        else:
            opt = optimization.raise_for_status()
        results = {"model_based": _solved("model_based", opt, opt.profile, period)}
        feed_curves = model_based_curves(opt) if curves else None
        lap("model_based")
        tick("conventional limits")
        derived_tool, derived_actuator = pending.result()
    finally:
        pending.close()
    tool = derived_tool if tool is None else tool
    actuator = derived_actuator if actuator is None else actuator
    lap("conventional_limits")
    boundary = _boundary(opt)
    source = opt.program.source
    for name in METHODS[1:]:
        if name not in methods:
            continue
        tick(name)
        if name == "conventional_tool":
            results[name] = _solved(name, opt, solve_with_rows(opt.grid, conventional_tool_rows(opt.path, opt.grid, tool),
                                                               boundary), period)
        elif name == "conventional_tool_tuned":
            results[name] = _tuned(opt, tool, boundary, period)
        elif name == "conventional_actuator":
            rows = conventional_actuator_rows(machine_obj, opt.path, opt.grid, actuator)
            results[name] = _solved(name, opt, solve_with_rows(opt.grid, rows, boundary), period)
        else:
            shape = "trapezoid" if name == "trapezoid_tool" else "sin2"
            try:
                classical: ClassicalProfile = classical_profile(opt.path, tool, opt.corners, shape, source)
            except InfeasibleError as error:
                results[name] = MethodResult(name=name, label=LABELS[name], status="infeasible", message=str(error))
            else:
                results[name] = _evaluate(name, opt, classical.feed, classical.part_segment, period)
        lap(name)
    return Comparison(optimization=opt, tool_limits=tool, actuator_limits=actuator, methods=results,
                      period=period, timing=timing, curves=feed_curves)


def _tuned(opt: OptimizationResult, tool: ToolLimits, boundary: BoundaryConditions, period: float) -> MethodResult:
    """``conventional_tool_tuned``: the certified box times the largest factor this program allows."""
    tried: dict[float, MethodResult] = {}

    def peak_of(factor: float) -> float:
        rows = conventional_tool_rows(opt.path, opt.grid, scaled_tool_limits(tool, factor))
        tried[factor] = result = _solved("conventional_tool_tuned", opt, solve_with_rows(opt.grid, rows, boundary),
                                         period)
        return max(result.max_utilization.values()) if result.check is not None else math.inf

    tuning = tune_factor(peak_of)
    if tuning.factor <= 0.0:
        return MethodResult(name="conventional_tool_tuned", label=LABELS["conventional_tool_tuned"],
                            status="infeasible", message=tuning.reason, tuning=tuning)
    return replace(tried[tuning.factor], tuning=tuning)
