"""Both orders of the defect resolution give the optimum: the relaxation's certificate first
(grids of RELAX_FIRST_INTERVALS and more) and the box search directly (smaller grids)."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.topp import lattice_defects, solve
from contourfeed.topp import solver as solver_module

from .problems import clarabel_duration, random_problem

#: seeds whose greedy profile meets non-lattice rows (both resolution orders run)
SEEDS = (7, 9, 17, 23, 40)


@pytest.mark.parametrize("seed", SEEDS)
def test_relaxation_first_and_box_search_first_are_optimal(seed: int, monkeypatch) -> None:
    s, rows = random_problem(seed, n=150)
    assert lattice_defects(s, rows).any()
    direct = solve(s, rows, curves=False)
    monkeypatch.setattr(solver_module, "RELAX_FIRST_INTERVALS", 0)
    relaxations = []
    rerun = solver_module.kernels.rerun_passes

    def counted(*args):
        relaxations.append(args[-1])
        return rerun(*args)

    monkeypatch.setattr(solver_module.kernels, "rerun_passes", counted)
    relaxed_first = solve(s, rows, curves=False)
    assert True in relaxations  # the certificate was tried
    reference = clarabel_duration(s, rows)
    for result in (direct, relaxed_first):
        assert result.status == "optimal", result.message
        assert abs(result.duration - reference) <= 1e-4 * reference
        assert rows.violation(result.sdd, result.sd**2).max() <= 1e-9
