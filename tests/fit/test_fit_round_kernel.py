"""The compiled first round of a part's fit (``output.fit_round_kernel``) against the Python
rounds it stands in for.

A part the kernel accepts is one the Python rounds finish with the rounds it runs (rows between
samples, sddot rows from the probe); it then computes the same numbers up to rounding (its sums
run in loop order, numpy's matrix products through BLAS, amplified by nearly dependent active
rows). On a small raster with the Hexaglide's limit check and on two generated CAM rasters: the
same parts, the numbers within the bounds of ``assert_close_fit`` (measured there), and most
parts taken by the kernel (else the test would not test it).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_fit_fast import RASTER, assert_close_fit

from contourfeed.output import fit as fast_fit
from contourfeed.output import fit_round_kernel
from contourfeed.output.fit import FitOptions


def _raster(passes: int, points: int, feed: float) -> str:
    lines = ["G21 G90 G64 P0.01", "G0 X-20 Y-5 Z2", "G1 Z-1 F3000"]
    for k in range(passes):
        xs = [-20 + 0.35 * i for i in range(points)]
        for x in xs[::-1] if k % 2 else xs:
            lines.append(f"G1 X{x:.3f} Y{-5 + 0.3 * k:.3f} Z{-1 - 0.4 * np.sin(0.7 * x + k):.4f} F{feed * (1 + k % 4)}")
        lines.append(f"G0 Z2\nG0 X{xs[-1] if k % 2 == 0 else xs[0]:.3f} Y{-5 + 0.3 * (k + 1):.3f}\nG1 Z-1 F3000")
    return "\n".join(lines + ["G0 Z2", "M2"]) + "\n"


@pytest.fixture(scope="module", params=["small raster", "CAM raster", "fast CAM raster"])
def result(request):  # noqa: ANN001, ANN201
    from contourfeed.nc import interpret
    from contourfeed.planning.optimize import optimize_program

    text = {"small raster": RASTER, "CAM raster": _raster(6, 60, 1000.0),
            "fast CAM raster": _raster(4, 60, 15000.0)}[request.param]
    return optimize_program(interpret(text)).raise_for_status()


def test_compiled_round_is_the_python_round(result, monkeypatch) -> None:  # noqa: ANN001
    from contourfeed.output.program_fit import fit_program_feed

    taken = []
    real = fit_round_kernel.fit_rounds

    def counting(*args):  # noqa: ANN002, ANN202
        found = real(*args)
        taken.append(int(found[0]))  # DONE or why not
        return found

    monkeypatch.setattr(fast_fit, "fit_rounds", counting)
    compiled = fit_program_feed(result, FitOptions(jobs=1))
    python = fit_program_feed(result, FitOptions(jobs=1, compiled_round=False))
    done = np.mean(np.array(taken) == fit_round_kernel.DONE)
    # parts finished by the kernel (measured: 14 of 18, 410 of 418, 221 of 232; the fast
    # raster's include parts that needed sddot rows from the probe)
    assert len(taken) >= 18 and done >= 0.75
    assert_close_fit(compiled.fit, python.fit)
    # and the fitted feed keeps the fit's contract: time and utilisation per part
    loss = FitOptions().max_time_loss
    assert all(p.time <= (1 + loss) * p.time_optimal for p in compiled.fit.parts)
    assert compiled.fit.max_utilization <= python.fit.max_utilization + 1e-12


def test_a_part_the_kernel_cannot_finish_falls_back(result, monkeypatch) -> None:  # noqa: ANN001
    """A part the kernel leaves (here: every one) is fitted by the Python rounds from the
    start: the fit is then the Python fit to the last bit."""
    from contourfeed.output.program_fit import fit_program_feed
    from test_fit_fast import assert_same_fit

    monkeypatch.setattr(fast_fit, "fit_rounds", lambda *args: (fit_round_kernel.FALLBACK, np.zeros(6), 0.0))
    fallen = fit_program_feed(result, FitOptions(jobs=1))
    python = fit_program_feed(result, FitOptions(jobs=1, compiled_round=False))
    assert_same_fit(fallen.fit, python.fit)
