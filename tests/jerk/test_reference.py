"""Ours against the cvxpy + Clarabel SCP reference on 30 seeded small problems.

Lines and arcs (stops at every block end under G61.1, tangent joins with curvature jumps
under G64 P0), the Hexaglide (jerk limit) and the frictionless Cartesian machine (jerk and
force-rate limits). Both solve the same discretised problem (the rows of
:func:`contourfeed.planning.third_order.third_order_problem` on the optimisation's grid):
ours must be within 1 % of the best of the reference's starts and never infeasible where
the reference finds a feasible profile, and its profile must meet the nonlinear rows.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from contourfeed.planning.third_order import jerk_start_indices
from contourfeed.topp.solver import FEASIBILITY_RTOL
from contourfeed.topp.third_order import profile_time

from .problems import make_case
from .scp_reference import scp_best

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("seed", range(30))
def test_within_one_percent_of_the_scp_reference(seed: int) -> None:
    case = make_case(seed)
    p = case.problem
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cvxpy's "solution may be inaccurate" (checked below)
        # the reference times the same intervals as the jerk-limited start as ours ended with
        jerk_start = jerk_start_indices(case.ours.third_order) if case.ours.third_order else None
        t_ref, v_ref = scp_best(p.s, p.rows, p.product, p.boundary, case.second.profile.sd**2, factors=(1.0, 0.6),
                                jerk_start=jerk_start)
    cap = p.boundary.caps(p.s.size)
    assert np.all(v_ref <= cap) and np.max(p.product.utilisation(v_ref)) <= 1 + 1e-12
    assert np.isfinite(t_ref)
    ours = case.ours
    assert ours.success, ours.message
    v = ours.profile.sd**2
    assert ours.profile.duration == pytest.approx(profile_time(p.s, v, jerk_start)[-1], rel=1e-12)
    # the nonlinear discretised rows, evaluated afresh
    u = np.diff(v) / (2 * np.diff(p.s))
    assert np.max(p.rows.violation(u, v)) <= FEASIBILITY_RTOL
    assert np.max(p.product.utilisation(v)) <= 1 + 1e-12
    assert v[0] == 0 and v[-1] == 0 and np.all(v <= cap)
    # the second-order optimum bounds both from below
    assert ours.profile.duration >= case.second.profile.duration * (1 - 1e-12)
    assert ours.profile.duration <= 1.01 * t_ref, (ours.profile.duration, t_ref)
    print(f"seed {seed} {case.machine}: ours {ours.profile.duration:.9f} s, reference {t_ref:.9f} s, "
          f"ratio {ours.profile.duration / t_ref:.7f}")
