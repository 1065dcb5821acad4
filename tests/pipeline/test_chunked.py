"""Chunked solving (bounded memory) gives the one-piece optimum: the joins are exact."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.nc import interpret
from contourfeed.planning.optimize import optimize_program


def _program() -> str:
    rng = np.random.default_rng(3)
    lines = ["G21 G90 G64 P0.05", "G1 X0 Y0 Z0 F9000"]
    for k in range(60):
        x, y, z = rng.uniform(-60, 60), rng.uniform(-60, 60), rng.uniform(-30, 30)
        lines.append(f"G1 X{x:.3f} Y{y:.3f} Z{z:.3f}" + (" F4000" if k % 7 == 3 else ""))
        if k % 11 == 5:
            lines.append(f"G2 X{x + 10:.3f} Y{y:.3f} R6")
        if k == 30:
            lines.append("G61.1")
        if k == 40:
            lines.append("G64 P0.05")
    return "\n".join(lines + ["M2"]) + "\n"


@pytest.mark.parametrize("chunk_intervals", [97, 400])
def test_chunked_equals_one_piece(chunk_intervals: int) -> None:
    program = interpret(_program(), filename="chunks.ngc")
    whole = optimize_program(program, "hexaglide").raise_for_status()
    chunked = optimize_program(program, "hexaglide", chunk_intervals=chunk_intervals).raise_for_status()
    assert "chunks" in chunked.message and "chunks" not in whole.message
    assert np.array_equal(chunked.grid.s, whole.grid.s)
    assert np.max(chunked.profile.sd) > 0.05
    if whole.certified_optimal and chunked.certified_optimal:
        assert chunked.duration == pytest.approx(whole.duration, rel=1e-9)
        assert np.allclose(chunked.profile.sd, whole.profile.sd, rtol=1e-7, atol=1e-9)
    else:
        # viscous rows left the optimality uncertified (each piece improved on its own): both
        # are feasible, neither beats the other's proven lower bound
        assert whole.status == "feasible" and chunked.status == "feasible"
        assert chunked.duration >= whole.duration * (1 - whole.profile.optimality_gap) * (1 - 1e-12)
        assert chunked.duration == pytest.approx(whole.duration, rel=1e-4)


def test_the_certificates_time_is_summed_over_chunks_and_sweeps(monkeypatch) -> None:  # noqa: ANN001
    """timing["certificate_s"]: the sum of every chunk solve's certificate_s (backward and forward
    sweeps), within solve_s."""
    from contourfeed.planning import chunks

    seen = []
    solve_part = chunks._solve_part

    def counted(*args):  # noqa: ANN002, ANN202
        part = solve_part(*args)
        seen.append(part.certificate_s)
        return part

    monkeypatch.setattr(chunks, "_solve_part", counted)
    program = interpret(_program(), filename="chunks.ngc")
    result = optimize_program(program, "hexaglide", chunk_intervals=97).raise_for_status()
    assert len(seen) > 2 and sum(x > 0 for x in seen) >= 2
    assert result.timing["certificate_s"] == pytest.approx(sum(seen), rel=1e-12)
    assert 0.0 < result.timing["certificate_s"] <= result.timing["solve_s"]


def test_refinement_rounds_reuse_unchanged_chunks_bitwise() -> None:
    """A round with a point added in one chunk: the chunks it leaves unchanged are taken from
    the round before (ChunkReuse), and the profile is bitwise that of solving every chunk again
    with the same boundaries."""
    from contourfeed.planning.chunks import ChunkReuse
    from contourfeed.planning.optimize import optimize_prepared, prepare_path

    path = prepare_path(interpret(_program(), filename="chunks.ngc"), "hexaglide")
    reuse = ChunkReuse()
    first = optimize_prepared(path, chunk_intervals=97, chunk_reuse=reuse).raise_for_status()
    s = first.grid.s
    assert reuse.bounds_s is not None and reuse.bounds_s[0].size > 4  # several chunks
    middle = reuse.bounds_s[0][reuse.bounds_s[0].size // 2]
    k = int(np.searchsorted(s, middle)) + 5  # an interval inside the chunk after the middle boundary
    extra = np.array([0.5 * (s[k] + s[k + 1])])
    again = optimize_prepared(path, chunk_intervals=97, chunk_reuse=reuse, extra_grid_points=extra).raise_for_status()
    assert reuse.reused > 0
    fresh = ChunkReuse()
    fresh.bounds_s = reuse.bounds_s
    want = optimize_prepared(path, chunk_intervals=97, chunk_reuse=fresh, extra_grid_points=extra).raise_for_status()
    assert fresh.reused == 0
    assert np.array_equal(again.grid.s, want.grid.s)
    assert np.array_equal(again.profile.sd, want.profile.sd)
    assert np.array_equal(again.profile.t, want.profile.t)
    assert again.grid.s.size == first.grid.s.size + 1
