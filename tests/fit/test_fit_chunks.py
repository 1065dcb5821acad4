"""The fit chunk by chunk on worker processes: the same parts as one process, as the previous
per-part code (``reference_fit.py``), and as the chunks fitted one after the other.

The chunks are fitted from the optimum's value at their first node in forked workers; a pass in
path order fits a chunk again where the chunk before ends elsewhere. Checked here: with the
Hexaglide's limit check on a raster of several chunks, on seeded synthetic problems cut into
many chunks, and with a stand-in fitter whose chunks end off the optimum (the repair pass).
"""

from __future__ import annotations

import numpy as np
import pytest
import reference_fit
from fit_reference import acceleration_problem, force_problem
from test_fit_fast import assert_same_fit, reference_program_fit

from contourfeed.output import fit as fast_fit
from contourfeed.output import fit_chunks
from contourfeed.output.fit import FitOptions


def _raster(passes: int = 6, points: int = 40) -> str:
    """A small surfacing raster: G1 segments of 0.4 mm over a bumpy surface, G64 P0.01."""
    lines = ["G21 G90 G64 P0.01", "G0 X-20 Y-5 Z2", "G1 Z-1 F3000"]
    for k in range(passes):
        y = -5 + 0.3 * k
        xs = -20 + 0.4 * np.arange(points)
        if k % 2:
            xs = xs[::-1]
        for x in xs:
            z = -1 - 0.1 * np.sin(x / 1.5) * np.cos(y / 2.0)
            lines.append(f"G1 X{x:.3f} Y{y:.3f} Z{z:.4f} F6000")
    lines += ["G0 Z2", "M2"]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def raster_result():  # noqa: ANN201
    from contourfeed.nc import interpret
    from contourfeed.planning.optimize import optimize_program

    return optimize_program(interpret(_raster())).raise_for_status()


def test_machine_fit_on_two_workers_is_the_serial_and_the_previous_fit(raster_result, monkeypatch) -> None:  # noqa: ANN001
    from contourfeed.output.program_fit import fit_program_feed

    monkeypatch.setattr(fast_fit._Fitter, "CHUNK_INTERVALS", 100)
    grid = raster_result.grid
    assert grid.n_intervals > 2 * fast_fit._Fitter.CHUNK_INTERVALS  # several chunks
    serial = fit_program_feed(raster_result, FitOptions(jobs=1))
    parallel = fit_program_feed(raster_result, FitOptions(jobs=2))
    assert_same_fit(parallel.fit, serial.fit)
    python = fit_program_feed(raster_result, FitOptions(jobs=2, compiled_round=False))
    assert_same_fit(python.fit, reference_program_fit(python))


@pytest.mark.parametrize("seed", range(4))
def test_many_small_chunks_as_before(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(fast_fit._Fitter, "CHUNK_INTERVALS", 23)
    p = acceleration_problem(seed, n=240) if seed % 2 else force_problem(seed, n=200)
    old = reference_fit.fit_feed(p.s, p.v, p.check, boundary=p.boundary)
    for jobs in (1, 2, 3):
        seen: list[float] = []
        new = fast_fit.fit_feed(p.s, p.v, p.check, boundary=p.boundary, options=FitOptions(jobs=jobs),
                                progress=seen.append)
        assert_same_fit(new, old)
        assert seen[-1] == 1.0 and all(0.0 <= a <= b <= 1.0 for a, b in zip(seen, seen[1:]))


class _Grid:
    def __init__(self, n: int) -> None:
        self.s = np.linspace(0.0, 1.0, n + 1)
        self.v = 1.0 + np.arange(n + 1.0)


class _StandIn:
    """Chunks of 3 intervals, one linear part per interval; the parts of chunk 1 end 1e-9 low,
    so chunk 2 must be fitted again from there. Records every call."""

    def __init__(self) -> None:
        self.g = _Grid(9)
        self.progress = None
        self.calls: list[tuple[int, float]] = []

    def chunks(self) -> list[np.ndarray]:
        return [np.array([[i, i + 1] for i in range(k, k + 3)], dtype=np.int64) for k in (0, 3, 6)]

    def fit_chunk(self, chunk: np.ndarray, start: float, report=None) -> list:  # noqa: ANN001
        self.calls.append((int(chunk[0, 0]), start))
        done = []
        for i0, i1 in chunk:
            end = float(self.g.v[i1]) - (1e-9 if i0 >= 3 and i1 <= 6 else 0.0)
            done.append((int(i0), int(i1), np.array([start, end - start, 0, 0, 0, 0.0]), 1.0, 0.5))
            start = end
        return done


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_chunk_after_an_end_off_the_optimum_starts_from_that_end(jobs: int) -> None:
    fitter = _StandIn()
    done = fit_chunks.fit_chunks(fitter, jobs)  # type: ignore[arg-type]
    assert [d[0] for d in done] == list(range(9))
    for before, after in zip(done, done[1:]):
        assert before[2].sum() == after[2][0]  # P(1) of a part is P(0) of the next one
    assert done[6][2][0] == fitter.g.v[6] - 1e-9
    # serially each chunk once, from the end before; on workers chunk 2 again in the pass
    if jobs == 1:
        assert fitter.calls == [(0, 1.0), (3, 4.0), (6, 7.0 - 1e-9)]
    else:
        assert fitter.calls == [(6, 7.0 - 1e-9)]  # the workers' calls happened in the workers
