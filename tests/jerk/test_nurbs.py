"""Jerk and force-rate limits on exact NURBS (G5.2/G5.3): x''' of the rational curve
(tests/jerk/test_third_derivative.py), the curve cut at its knots, where a quadratic's curvature
jumps (a transition under G64 P, a stop under G61), and the written output verified within 1.001."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.execution.verify import TOLERANCE, verify_program
from contourfeed.nc import interpret, interpret_file
from contourfeed.output.emit import optimize_and_emit
from contourfeed.path import build_path, classify_joins
from contourfeed.path.nurbs import Nurbs
from contourfeed.planning.corner_policy import nurbs_knot_spans
from tests.conftest import REPO

PROGRAM = REPO / "examples" / "nurbs_path.ngc"  # a cubic (L4), 6 control points with the start


def _program(tmp_path, order: int, control: str):  # noqa: ANN001, ANN202
    path = tmp_path / f"nurbs_L{order}_{control.split()[0]}.ngc"
    text = PROGRAM.read_text().replace("L4", f"L{order}").replace("G64", control)
    path.write_text(text)
    return path


def _nurbs(order: int) -> Nurbs:
    path = build_path(interpret(PROGRAM.read_text().replace("L4", f"L{order}")))
    return next(seg for seg in path.segments if isinstance(seg, Nurbs))


@pytest.mark.parametrize("order", [3, 4])
def test_knot_spans_are_the_curve_one_sided(order: int) -> None:
    """The parts are the same curve (1e-12 m, x' and x'' to rounding) and each evaluates its own
    span's polynomial up to its ends: at a knot the quadratic's (L3) curvature jumps, which the
    joins classify as "c2", the cubic's (L4) does not."""
    curve = _nurbs(order)
    spans = curve.knot_spans()
    inner = np.unique(curve.knots)[1:-1]
    assert len(spans) == inner.size + 1
    assert sum(part.length for part in spans) == pytest.approx(curve.length, rel=1e-14)
    offset = 0.0
    for part in spans:
        s = np.linspace(0.0, part.length, 11)[1:-1]  # inside: the parent gives the same values
        for mine, theirs, tol in zip(part.evaluate(s), curve.evaluate(s + offset), (1e-12, 1e-10, 1e-6)):
            assert np.abs(mine - theirs).max() <= tol * max(1.0, np.abs(theirs).max())
        t = part.parameter(np.array([0.0, part.length]))
        assert part._span[0] <= t[0] and t[1] <= part._span[1]
        offset += part.length
    from contourfeed.path.path import Path

    joins = classify_joins(Path(spans, np.zeros(3), (), None))
    assert [join.kind for join in joins] == (["c2"] * inner.size if order == 3 else ["smooth"] * inner.size)


def test_nurbs_are_cut_only_under_third_order_limits() -> None:
    from contourfeed.planning.corner_policy import CornerPolicy, smooth_program_path

    program = interpret_file(PROGRAM)
    path = build_path(program)
    plain = smooth_program_path(path, program, CornerPolicy())
    limited = smooth_program_path(path, program, CornerPolicy(curvature_continuous=True))
    curve = [seg for seg in plain.segments if isinstance(seg, Nurbs)]
    assert len(curve) == 1
    inner = np.unique(curve[0].knots).size - 2  # 6 control points (the start one too), order 4: 2
    assert inner == 2
    assert sum(isinstance(seg, Nurbs) for seg in limited.segments) == 1 + inner
    assert len(nurbs_knot_spans(plain)) == len(plain) + inner


@pytest.mark.parametrize("order, control, transitions, stops", [
    (4, "G64", 0, 0),  # the cubic is curvature-continuous at its knot
    (3, "G64 P0.05", 3, 0),  # the quadratic's three knots: curvature-continuous transitions
    (3, "G61", 0, 3),  # ... or, on the exact path, stops
])
def test_the_output_keeps_jerk_and_force_rate_on_nurbs(tmp_path, order: int, control: str, transitions: int,
                                                        stops: int) -> None:
    program = _program(tmp_path, order, control)
    out = tmp_path / "out.ngc"
    emitted = optimize_and_emit(program, out, "hexaglide", jerk=500.0, force_rate=3e5)
    assert emitted.verification.ok
    joins = emitted.result.curvature_joins()
    assert (len(joins["transitions"]), len(joins["stops"])) == (transitions, stops)
    assert all(stop["reason"] == "curvature jump" for stop in joins["stops"])
    check = verify_program(out, "hexaglide")  # the limits from the header, the exact curve
    peaks = check.max_utilization
    assert {"tool_jerk", "actuator_force_rate"} <= set(peaks)
    assert max(peaks.values()) <= TOLERANCE
    assert peaks["tool_jerk"] >= 0.99  # the jerk limit is what binds
    assert check.duration_s >= emitted.result.duration  # never faster than the optimum
