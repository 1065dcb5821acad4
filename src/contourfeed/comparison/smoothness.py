"""The cost of smoothness: cycle time against tool-jerk and actuator force-rate limits.

The paper's feed is bang-bang: the actuator forces jump between their limits. A jerk limit
(tool, per axis) or a force-rate limit (per actuator) makes the forces continuous in time at
the price of cycle time. :func:`smoothness_cost` optimises one program under a series of
such limits (:func:`contourfeed.planning.optimize.optimize_program`, ``jerk=`` and
``force_rate=``) and tabulates the durations against the unlimited optimum;
:func:`actuator_forces` gives the actuator forces along a result against time, for the
figure of force with and without the limits.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.dynamics.intervals import interval_terms
from contourfeed.files import write_text
from contourfeed.machines.base import Machine
from contourfeed.nc.program import Program
from contourfeed.planning.optimize import OptimizationResult, optimize_program
from contourfeed.topp import coulomb_terms

FloatArray = NDArray[np.float64]

#: Tool jerk limits of the table (m/s^3, the same for X, Y and Z).
JERKS = (100.0, 200.0, 500.0, 1000.0, 5000.0)

#: Actuator force-rate limits of the table (N/s, the same for every actuator).
FORCE_RATES = (1e5, 3e5, 1e6)

#: The pair of the force figure (and of issue's acceptance): jerk 500 m/s^3, force rate 3e5 N/s.
FIGURE_LIMITS = (500.0, 3e5)


@dataclass(frozen=True)
class SmoothnessRow:
    """One optimisation of the table.

    Attributes
    ----------
    jerk : float or None
        Tool jerk limit (m/s^3; None: none).
    force_rate : float or None
        Actuator force-rate limit (N/s; None: none).
    status : str
        The optimisation's status ("optimal", "feasible", "infeasible").
    duration_s : float or None
        Cycle time (s), None when infeasible.
    ratio : float or None
        ``duration_s`` over the unlimited optimum's.
    """

    jerk: float | None
    force_rate: float | None
    status: str
    duration_s: float | None
    ratio: float | None

    def to_json_dict(self) -> dict[str, object]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class SmoothnessCost:
    """The table and the two results of the force figure (unlimited and ``FIGURE_LIMITS``)."""

    rows: tuple[SmoothnessRow, ...]
    unlimited: OptimizationResult
    limited: OptimizationResult

    def to_json_dict(self) -> dict[str, object]:
        return {"rows": [row.to_json_dict() for row in self.rows],
                "figure_limits": {"jerk_m_per_s3": FIGURE_LIMITS[0], "force_rate_n_per_s": FIGURE_LIMITS[1]}}

    def write_csv(self, path: str | os.PathLike[str], *, force: bool = False) -> os.PathLike[str]:
        """The table as CSV: jerk_m_per_s3, force_rate_n_per_s, status, duration_s, ratio."""
        buffer = io.StringIO()
        writer = csv.writer(buffer)
        writer.writerow(["jerk_m_per_s3", "force_rate_n_per_s", "status", "duration_s", "ratio"])
        for row in self.rows:
            writer.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v)
                             for v in (row.jerk, row.force_rate, row.status, row.duration_s, row.ratio)])
        return write_text(path, buffer.getvalue(), force=force)


def smoothness_cost(program: Program, machine: Machine, *, origin: tuple[float, float, float] | None = None,
                    jerks: tuple[float, ...] = JERKS, force_rates: tuple[float, ...] = FORCE_RATES,
                    unlimited: OptimizationResult | None = None) -> SmoothnessCost:
    """Optimise ``program`` under each jerk limit, each force-rate limit and ``FIGURE_LIMITS``.

    Parameters
    ----------
    program : Program
    machine : Machine
    origin : tuple of 3 float, optional
        Program zero in machine coordinates (m), as for :func:`optimize_program`.
    jerks, force_rates : tuple of float
        The limits of the table (m/s^3, N/s).
    unlimited : OptimizationResult, optional
        The optimum without third-order limits, if already computed (same program and origin).
    """
    base = unlimited if unlimited is not None else optimize_program(program, machine, origin=origin)

    def row(jerk: float | None, force_rate: float | None) -> tuple[SmoothnessRow, OptimizationResult]:
        result = optimize_program(program, machine, origin=origin, jerk=jerk, force_rate=force_rate)
        duration = result.duration if result.success else None
        return SmoothnessRow(jerk, force_rate, result.status, duration,
                             None if duration is None else duration / base.duration), result

    rows = [SmoothnessRow(None, None, base.status, base.duration, 1.0)]
    rows += [row(j, None)[0] for j in jerks]
    rows += [row(None, r)[0] for r in force_rates]
    both, limited = row(*FIGURE_LIMITS)
    rows.append(both)
    return SmoothnessCost(tuple(rows), base, limited)


def actuator_forces(result: OptimizationResult) -> tuple[FloatArray, FloatArray]:
    """Actuator forces along the optimum against time, at both ends of every grid interval.

    tau = m sdd + b sd^2 + viscous q' sd + g + coulomb sign(q') with the interval's constant
    sdd (the solver's model), so a jump of sdd at a grid point shows as a vertical step.

    Returns
    -------
    t : ndarray (2N,)
        Time at both ends of every interval, s.
    tau : ndarray (2N, n)
        Forces, N (or N m).
    """
    machine, grid, profile = result.machine, result.grid, result.profile
    terms = interval_terms(machine, result.path, grid, source=result.program.source)
    sd = np.asarray(profile.sd, dtype=float)
    h = np.diff(grid.s)
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * h)  # (N,)
    ends = np.stack([sd[:-1], sd[1:]], axis=1)  # (N, 2)
    friction = machine.friction
    coulomb = coulomb_terms(terms.dq, friction.coulomb)
    tau = (terms.m * sdd[:, None, None] + terms.b * ends[:, :, None] ** 2
           + np.asarray(friction.viscous) * terms.dq * ends[:, :, None] + terms.g + coulomb)
    t = np.asarray(profile.t, dtype=float)
    times = np.stack([t[:-1], t[1:]], axis=1)
    return times.reshape(-1), tau.reshape(-1, tau.shape[-1])
