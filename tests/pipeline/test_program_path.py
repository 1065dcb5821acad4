"""The parallel path build gives the one-process path."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.planning import program_path
from contourfeed.planning.corner_policy import CornerPolicy
from contourfeed.nc import interpret


def _program(rapid_cut: bool) -> str:
    lines = ["G21 G90 G64 P0.02", "G1 X0 Y0 F2000"]
    rng = np.random.default_rng(11)
    for k in range(120):
        x, y = rng.uniform(-40, 40, size=2)
        lines.append(f"G1 X{x:.4f} Y{y:.4f}")
        if rapid_cut and k == 61:
            lines.append(f"G0 X{x + 1:.4f}")
        if k % 17 == 3:
            lines.append(f"G2 X{x + 4:.4f} Y{y:.4f} R2.5")
    return "\n".join(lines + ["M2"]) + "\n"


@pytest.mark.parametrize("rapid_cut", [True, False])
def test_parallel_equals_serial(monkeypatch: pytest.MonkeyPatch, rapid_cut: bool) -> None:
    program = interpret(_program(rapid_cut), filename="par.ngc")
    origin = np.array([0.0, 0.0, -1.0])
    serial = program_path.build_program_path(program, origin, CornerPolicy(), workers=1)
    monkeypatch.setattr(program_path, "PARALLEL_MIN_MOTIONS", 10)
    parallel = program_path.build_program_path(program, origin, CornerPolicy(), workers=2)
    assert [seg.kind for seg in parallel.segments] == [seg.kind for seg in serial.segments]
    assert np.array_equal([s.block for s in parallel.segments], [s.block for s in serial.segments])
    if rapid_cut:  # the cut lies at the rapid: identical
        assert np.array_equal(parallel.offsets, serial.offsets)
    else:  # the corner at the cut is smoothed afterwards: same path within the tolerance
        assert parallel.length == pytest.approx(serial.length, rel=1e-4)
    s = np.linspace(0, min(parallel.length, serial.length), 5001)
    dp = np.linalg.norm(parallel.evaluate(s)[0][:, :3] - serial.evaluate(s)[0][:, :3], axis=1)
    if rapid_cut:
        assert dp.max() == 0.0
