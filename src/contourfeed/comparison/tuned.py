"""``conventional_tool_tuned``: the conventional tool-space box scaled up as far as one program allows.

The certified box of ``conventional_tool`` (:func:`contourfeed.conventional.tool_limits`) is
safe for every motion in the working volume, which is what makes it slow. On one given program
a constant-limit controller could run faster: the box ``factor * (V, A)`` (one common factor
on every single-axis velocity and acceleration limit) is safe *for this program* as long as the
time-optimal feed under it, executed at the servo period against the exact model, keeps every
limit of the machine. :func:`tune_factor` finds the largest such factor by bisection on a
bracket (doubling or halving from the certified factor 1, then a safeguarded interpolation step
inside the bracket, the midpoint when one side stalls; each candidate is solved and executed
by the caller); the resulting feed is the best any
constant-limit controller could do on that program, so the model-based method's gain over it
is a lower bound nobody can argue away.

A candidate is accepted when its largest utilisation is at most 1 (:data:`TARGET`). The search
stops when the accepted factor's largest utilisation is within :data:`CLOSE` of 1, when the
bracket is narrower than ``rtol``, or when even :data:`MAX_FACTOR` keeps every limit (the
programmed feed then bounds the program everywhere).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from contourfeed.conventional import ToolLimits

#: Largest utilisation a tuned candidate may reach (every limit, executed against the model).
TARGET = 1.0
#: The search stops once an accepted candidate's largest utilisation is >= TARGET - CLOSE.
CLOSE = 2e-4
#: The largest factor tried (a program bounded by its programmed feed everywhere reaches it).
MAX_FACTOR = 1024.0


@dataclass(frozen=True)
class Tuning:
    """The result of :func:`tune_factor`.

    Attributes
    ----------
    factor : float
        The largest accepted common factor on the certified box (dimensionless, > 0).
    peak : float
        Largest utilisation of the accepted candidate (dimensionless).
    rejected : float
        The smallest factor found to break a limit (``inf`` if none did).
    candidates : int
        Candidates solved and executed.
    reason : str
        Why the search stopped.
    """

    factor: float
    peak: float
    rejected: float
    candidates: int
    reason: str

    def to_json_dict(self) -> dict[str, object]:
        return {"factor": self.factor, "peak_utilization": self.peak,
                "smallest_rejected_factor": self.rejected if math.isfinite(self.rejected) else None,
                "candidates": self.candidates, "reason": self.reason}


def scaled_tool_limits(limits: ToolLimits, factor: float) -> ToolLimits:
    """The box ``factor * (velocity, acceleration)``; an axis with limit 0 stays 0."""
    return replace(limits, velocity=limits.velocity * factor, acceleration=limits.acceleration * factor,
                   source=f"{limits.source}, x{factor:.6g} tuned to the program")


def tune_factor(peak_of: Callable[[float], float], *, rtol: float = 1e-5, max_candidates: int = 48,
                max_factor: float = MAX_FACTOR) -> Tuning:
    """The largest common factor whose candidate keeps every limit.

    Parameters
    ----------
    peak_of : callable
        ``peak_of(factor)`` solves the program under the scaled box, executes the feed against
        the exact model and returns its largest utilisation (``inf`` if no feed was found).
    rtol : float
        Relative width of the bracket at which the bisection stops.
    max_candidates : int
        Bound on the calls of ``peak_of``.
    max_factor : float
        The largest factor tried.

    Returns
    -------
    Tuning
        ``factor`` 0 when even a vanishing box breaks a limit (never for a certified box).
    """
    calls = 0

    def peak(f: float) -> float:
        nonlocal calls
        calls += 1
        value = float(peak_of(f))
        return value if math.isfinite(value) else math.inf

    lo, hi = 0.0, math.inf
    lo_peak = hi_peak = math.nan
    f = 1.0
    p = peak(f)
    # bracket: double while accepted, halve while rejected
    while calls < max_candidates:
        if p <= TARGET:
            lo, lo_peak = f, p
            if f >= max_factor:
                return Tuning(lo, lo_peak, hi, calls, "the programmed feed bounds the program: the largest factor "
                                                      "tried keeps every limit")
            if math.isfinite(hi):
                break
            f = min(2.0 * f, max_factor)
        else:
            hi, hi_peak = f, p
            if lo > 0.0:
                break
            f = 0.5 * f
            if f < 1e-6:
                return Tuning(0.0, math.nan, hi, calls, "even a vanishing box breaks a limit")
        p = peak(f)
    reason = "candidate limit reached"
    kept = 0  # > 0: accepted candidates in a row, < 0: rejected ones in a row
    while calls < max_candidates:
        if lo_peak >= TARGET - CLOSE:
            reason = f"the largest utilisation is within {CLOSE:g} of {TARGET:g}"
            break
        if hi - lo <= rtol * lo:
            reason = f"bracket narrower than {rtol:g} (relative)"
            break
        f = _next_candidate(lo, lo_peak, hi, hi_peak, kept)
        p = peak(f)
        if p <= TARGET:
            kept = kept + 1 if kept > 0 else 1
            lo, lo_peak = f, p
        else:
            kept = kept - 1 if kept < 0 else -1
            hi, hi_peak = f, p
    return Tuning(lo, lo_peak, hi, calls, reason)


def _next_candidate(lo: float, lo_peak: float, hi: float, hi_peak: float, kept: int) -> float:
    """The next factor inside (lo, hi): a linear-interpolation step aimed just below the target,
    kept inside the bracket's inner 80 %; the midpoint after two steps on the same side."""
    mid = 0.5 * (lo + hi)
    if abs(kept) >= 2 or not (math.isfinite(hi_peak) and math.isfinite(lo_peak)) or hi_peak <= lo_peak:
        return mid
    aim = TARGET - 0.5 * CLOSE
    f = lo + (aim - lo_peak) / (hi_peak - lo_peak) * (hi - lo)
    return min(max(f, lo + 0.1 * (hi - lo)), hi - 0.1 * (hi - lo))
