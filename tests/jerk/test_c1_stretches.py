"""The fit with continuous acceleration is one LP per stretch between stops (at a stop P = 0
and its in- and out-slopes are unknowns of their own, so the LP of the whole path is the sum of
theirs): the stretches give the whole path's LP optimum, on any number of workers the same."""

from __future__ import annotations

import numpy as np
import pytest

import contourfeed.output.c1_fit as c1
import contourfeed.output.program_fit as program_fit
from contourfeed.execution.feedpoly import part_duration
from contourfeed.output.program_fit import fit_program_feed
from contourfeed.planning.optimize import optimize_program
from tests.conftest import REPO


@pytest.fixture(scope="module")
def captured(tmp_path_factory):  # noqa: ANN001, ANN201
    """The arguments fit_c1 gets for the paper's path under G61.1 (a stop at every block end)
    with jerk and force-rate limits."""
    program = tmp_path_factory.mktemp("c1") / "paper_G611.ngc"
    program.write_text((REPO / "examples" / "paper_path.ngc").read_text().replace("G64", "G61.1"))
    result = optimize_program(program, "hexaglide", jerk=500.0, force_rate=3e5)
    calls = []

    def spy(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        calls.append((args, kwargs))
        return c1.fit_c1(*args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(program_fit, "fit_c1", spy)
        fit_program_feed(result)
    (args, kwargs), = calls
    return args, kwargs


def _duration(s: np.ndarray, nodes: np.ndarray, coef: np.ndarray) -> float:
    return float(sum(part_duration(c, float(b - a)) for c, a, b in zip(coef, s[nodes[:-1]], s[nodes[1:]])))


def test_the_stretches_give_the_whole_paths_lp_optimum(captured) -> None:  # noqa: ANN001
    (s, v, forced, problem, util_tol), _ = captured
    nodes, coef, worst = c1.fit_c1(s, v, forced, problem, util_tol)
    inner_stops = np.flatnonzero(v[nodes[1:-1]] == 0.0)
    assert inner_stops.size >= 3  # G61.1: the block ends
    # the reference: the whole path as one LP (the stretch fit with the path's own two ends)
    whole, worst_whole = c1._fit_stretch(s, v, nodes, problem, util_tol, (True, True))
    assert coef.shape == whole.shape
    # the same optimum: durations to 1e-9 (HiGHS holds the scaled rows to 1e-9), same check
    assert _duration(s, nodes, coef) == pytest.approx(_duration(s, nodes, whole), rel=1e-9)
    assert worst == pytest.approx(worst_whole, abs=1e-6)
    assert worst <= 1.0 + util_tol


def test_workers_give_the_serial_result(captured, monkeypatch) -> None:  # noqa: ANN001
    (s, v, forced, problem, util_tol), _ = captured
    monkeypatch.setattr(c1, "PARALLEL_NODES", 0)
    one = c1.fit_c1(s, v, forced, problem, util_tol, jobs=1)
    two = c1.fit_c1(s, v, forced, problem, util_tol, jobs=2)
    assert np.array_equal(one[0], two[0]) and np.array_equal(one[1], two[1]) and one[2] == two[2]
