"""The grid: per-block density, exact joins, and points where an actuator reverses."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.path.grid import build_grid, insert_reversals
from contourfeed.dynamics.intervals import evaluate_points, interval_terms
from contourfeed.machines import load_machine
from contourfeed.nc import interpret
from contourfeed.path import build_path

CENTRE = (0.0, 0.0, -1.0)


@pytest.fixture(scope="module")
def hexaglide():  # noqa: ANN201
    return load_machine("hexaglide")


def test_density_per_block() -> None:
    text = "G21 G90\nG1 X0 Y0 F1000\nG1 X0.01\nG1 X100\nG1 X900\nG2 X900 Y20 R10\nM2\n"
    path = build_path(interpret(text, filename="d.ngc"), CENTRE)
    grid = build_grid(path, spacing=2e-3, max_turn=0.1, min_intervals=2, max_intervals=300)
    counts = np.diff(grid.segment_start)
    # 0.01 mm -> minimum 2; 99.99 mm / 2 mm -> 50; 800 mm -> capped at 300; half circle R10:
    # by length 31.4 mm / 2 mm -> 16, by turn pi / 0.1 -> 32.
    assert counts.tolist() == [2, 50, 300, 32]
    assert np.array_equal(grid.s[grid.segment_start], path.offsets)
    assert np.all(np.diff(grid.s) > 0)
    capped = build_grid(path, spacing=2e-3, max_points=200)
    assert capped.s.size <= 200 and np.all(np.diff(capped.segment_start) >= 2)


def test_reversal_points_are_roots_and_friction_sign_is_constant(hexaglide) -> None:  # noqa: ANN001
    # A circle in the X-Y plane: every slider reverses somewhere.
    text = "G21 G90\nG1 X50 Y0 F3000\nG3 X50 Y0 I-50 J0\nM2\n"
    path = build_path(interpret(text, filename="circle.ngc"), CENTRE)
    grid = build_grid(path, spacing=10e-3, max_turn=0.3)
    terms = interval_terms(hexaglide, path, grid)

    def slopes(s, segment):  # noqa: ANN001, ANN202
        values = evaluate_points(hexaglide, path, s, segment)
        return values["dq"], values["ddq"]

    refined, split, roots = insert_reversals(grid, terms.dq, slopes)
    assert refined.reversals == roots.size >= 6
    dq_roots = evaluate_points(hexaglide, path, roots, grid.segment[split])["dq"]
    # At each root one actuator's q' vanishes (to near machine precision relative to |q'| ~ 1).
    assert np.min(np.abs(dq_roots), axis=1).max() < 1e-12
    # Dense samples inside every refined interval: no actuator changes sign inside any.
    t = np.linspace(0.0, 1.0, 41)[1:-1]
    k = np.repeat(np.arange(refined.n_intervals), t.size)
    s = refined.s[k] + np.tile(t, refined.n_intervals) * np.diff(refined.s)[k]
    dq = evaluate_points(hexaglide, path, s, refined.segment[k])["dq"].reshape(refined.n_intervals, t.size, -1)
    signs = np.sign(dq)
    assert np.all((signs == signs[:, :1, :]) | (np.abs(dq) < 1e-12))
    # The split terms agree with a fresh evaluation on the refined grid.
    fresh = interval_terms(hexaglide, path, refined)
    split_terms = terms.split(split, evaluate_points(hexaglide, path, roots, grid.segment[split]))
    for name in ("dq", "m", "b", "g"):
        assert np.allclose(getattr(split_terms, name), getattr(fresh, name), rtol=1e-12, atol=1e-12)


def test_join_points_are_one_sided(hexaglide) -> None:  # noqa: ANN001
    text = "G21 G90\nG1 X0 Y0 F1000\nG1 X20\nG1 Y20\nM2\n"
    path = build_path(interpret(text, filename="corner.ngc"), CENTRE)
    grid = build_grid(path)
    terms = interval_terms(hexaglide, path, grid)
    join = int(grid.segment_start[1])
    x_before, dx_before, _ = path.evaluate(grid.s[[join]], np.array([0]))
    x_after, dx_after, _ = path.evaluate(grid.s[[join]], np.array([1]))
    _, dq_before, _ = hexaglide.actuator_motion(x_before, dx_before, np.zeros((1, 6)))
    _, dq_after, _ = hexaglide.actuator_motion(x_after, dx_after, np.zeros((1, 6)))
    assert np.allclose(terms.dq[join - 1, 1], dq_before[0], rtol=1e-12, atol=1e-14)
    assert np.allclose(terms.dq[join, 0], dq_after[0], rtol=1e-12, atol=1e-14)
    assert not np.allclose(dq_before, dq_after)
