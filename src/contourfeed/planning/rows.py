"""The constraint rows of a whole program on its grid.

- Tool feed: sd <= the programmed feed of the interval's block (m/s; rad/s on a rotary-only
  segment, whose s is in rad, as :mod:`contourfeed.path` documents; none for a rapid, which
  runs as fast as the machine allows). A smoothing block carries the lower feed of its
  neighbours.
- Actuator speed |q'_j| sd <= speed_j is a bound on v alone, so it is folded into the same row
  (v <= min(feed^2, min_j speed_j^2 / q'_j^2)): one row instead of n + 1, exactly the same set.
- Actuator force with friction: |m sdd + b sd^2 + c sd + g + w| <= force with viscous
  c = viscous q' and Coulomb w = coulomb sign(q') with the sign inside the interval.
- Actuator acceleration |q' sdd + q'' sd^2| <= acceleration, when the machine has such limits.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.dynamics.intervals import IntervalTerms
from contourfeed.machines.base import Machine
from contourfeed.topp import (
    ConstraintRows,
    actuator_acceleration_rows,
    actuator_force_rows,
    coulomb_terms,
    tool_feed_rows,
)

FloatArray = NDArray[np.float64]

#: Name of the folded row (reported as the active limit where the feed or a drive's speed binds).
FEED_ROW = "feed_or_speed"


def speed_cap(feed: FloatArray, dq: FloatArray, speed: FloatArray) -> FloatArray:
    """Largest sd at both ends of every interval from the feed and the actuator speeds (N, 2).

    Parameters
    ----------
    feed : ndarray (N,)
        Programmed feed per interval (m/s), ``inf`` for a rapid.
    dq : ndarray (N, 2, n)
        q' at both ends.
    speed : ndarray (n,)
        Actuator speed limits.
    """
    with np.errstate(divide="ignore"):
        by_actuator = np.min(np.asarray(speed)[None, None, :] / np.abs(dq), axis=2)
    return np.minimum(feed[:, None], by_actuator)


def program_rows(machine: Machine, terms: IntervalTerms, feed: FloatArray) -> ConstraintRows:
    """All rows of the program: folded feed/speed, force with friction, acceleration.

    Parameters
    ----------
    machine : Machine
    terms : IntervalTerms
        The path dynamics at both ends of every interval.
    feed : ndarray (N,)
        Programmed feed per interval (m/s), ``inf`` for rapids.
    """
    limits, friction = machine.limits, machine.friction
    names = list(machine.actuator_names)
    folded = tool_feed_rows(speed_cap(feed, terms.dq, limits.speed))
    rows = [ConstraintRows(folded.a, folded.b, folded.c, folded.d, folded.lower, folded.upper,
                           (FEED_ROW,), folded.actuator)]
    rows.append(actuator_force_rows(terms.m, terms.b, terms.g, limits.force,
                                    c=friction.viscous * terms.dq,
                                    coulomb=coulomb_terms(terms.dq, friction.coulomb), names=names))
    if limits.acceleration is not None:
        rows.append(actuator_acceleration_rows(terms.dq, terms.ddq, limits.acceleration, names=names))
    return ConstraintRows.stack(rows)
