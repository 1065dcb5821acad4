"""A blended program's optimised path stays within the program's G64 P tolerance."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.nc import interpret
from contourfeed.planning.optimize import optimize_program

from .helpers import frictionless_cartesian


def _distance_to_polyline(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    a, b = vertices[:-1], vertices[1:]
    ab = b - a
    t = np.clip(np.einsum("pij,ij->pi", points[:, None] - a[None], ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    foot = a[None] + t[..., None] * ab[None]
    return np.min(np.linalg.norm(points[:, None] - foot, axis=2), axis=1)


@pytest.mark.parametrize("tolerance_mm", [0.01, 0.2])
def test_blended_path_within_tolerance(tolerance_mm: float) -> None:
    rng = np.random.default_rng(5)
    # A zigzag of short and long lines with turns from 5 to 175 degrees, some tiny segments.
    steps = rng.uniform(0.05, 8.0, size=40) * rng.choice([1.0, 0.02], size=40, p=[0.8, 0.2])
    angles = np.cumsum(rng.uniform(np.radians(5), np.radians(175), size=40) * rng.choice([-1, 1], size=40))
    xy = np.vstack([[0.0, 0.0], np.cumsum(np.c_[steps * np.cos(angles), steps * np.sin(angles)], axis=0)])
    xy -= xy.mean(axis=0)
    lines = [f"G21 G90 G64 P{tolerance_mm}", f"G1 X{xy[0, 0]:.6f} Y{xy[0, 1]:.6f} Z0 F3000"]
    lines += [f"G1 X{x:.6f} Y{y:.6f}" for x, y in xy[1:]]
    program = interpret("\n".join(lines + ["M2"]) + "\n", filename="zigzag.ngc")
    result = optimize_program(program, frictionless_cartesian()).raise_for_status()
    blends = [j for j, seg in enumerate(result.path.segments) if seg.kind == "blend"]
    assert len(blends) >= 30
    # Dense samples of the optimised path against the programmed polyline (machine frame, m).
    s = np.linspace(0.0, result.path.length, 40001)
    x, _, _ = result.path.evaluate(s)
    programmed = np.vstack([[0.0, 0.0], xy])  # the first move starts at program zero
    vertices = np.c_[programmed, np.zeros(len(programmed))] * 1e-3 + result.path.origin
    deviation = _distance_to_polyline(x[:, :3], vertices)
    assert deviation.max() <= tolerance_mm * 1e-3 * (1 + 1e-9)
    assert deviation.max() >= 0.5 * tolerance_mm * 1e-3  # the blends use their tolerance
    assert np.all(result.profile.sd[1:-1] > 0)  # no stops inside the blended program


def test_blend_tolerance_overrides_the_program() -> None:
    text = "G21 G90 G64 P0.5\nG1 X0 Y0 F3000\nG1 X20\nG1 Y20\nM2\n"
    program = interpret(text, filename="override.ngc")
    own = optimize_program(program, frictionless_cartesian()).raise_for_status()
    tight = optimize_program(program, frictionless_cartesian(), blend_tolerance=0.01e-3).raise_for_status()
    corner = own.path.origin + np.array([0.02, 0.0, 0.0])
    for result, tol in ((own, 0.5e-3), (tight, 0.01e-3)):
        blend = next(seg for seg in result.path.segments if seg.kind == "blend")
        x, _, _ = blend.evaluate(np.linspace(0.0, blend.length, 2001))
        gap = np.min(np.linalg.norm(x[:, :3] - corner, axis=1))  # closest approach to the corner
        assert 0.5 * tol <= gap <= tol
    assert tight.duration > own.duration


def test_rapids_blend_only_when_allowed() -> None:
    text = "G21 G90 G64 P0.1\nG0 X0 Y0\nG0 X20\nG1 Y20 F3000\nM2\n"
    program = interpret(text, filename="rapid.ngc")
    stopped = optimize_program(program, frictionless_cartesian()).raise_for_status()
    blended = optimize_program(program, frictionless_cartesian(), blend_rapids=True).raise_for_status()
    assert [c.reason for c in stopped.corners] == ["rapid"] and blended.corners == ()
    assert [seg.kind for seg in blended.path.segments] == ["rapid", "blend", "line"]
    assert np.all(blended.profile.sd[1:-1] > 0) and blended.duration < stopped.duration
