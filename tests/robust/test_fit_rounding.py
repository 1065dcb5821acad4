"""The command line on a real short program whose fit inputs are moved by a few ulps.

The feed fit's QP meets rows that are linearly dependent on its active set to rounding; which
ones depends on the last bits of the optimum. The optimum's sdot is moved here by -2..2 ulps
(seeded, per grid point) before the fit, as a change of the dynamics kernel at rounding level
would move it; ``optimize`` must then succeed (exit 0, a verified output) or fail with the
project's clear error (exit 2), never crash (exit 3). Seed 98 made the QP of an earlier
version raise ``numpy.linalg.LinAlgError: Singular matrix``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import contourfeed.output.emit
from contourfeed.cli import main

PROGRAM = "G21 G90 G64 P0.01 F3000\nG1 X20 Y0\nG1 X20 Y20\nG1 X0 Y20\nM2\n"


@pytest.mark.parametrize("seed", [98, 0, 1, 2])
def test_optimize_survives_ulp_changes_of_the_fit_inputs(
    seed: int, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    real = contourfeed.output.emit.fit_program_feed

    def perturbed(result, options=None):  # noqa: ANN001, ANN202
        sd = result.profile.sd
        ulps = np.random.default_rng(seed).integers(-2, 3, sd.shape)
        moved = sd * (1.0 + np.finfo(float).eps * ulps)
        return real(dataclasses.replace(result, profile=dataclasses.replace(result.profile, sd=moved)), options)

    monkeypatch.setattr(contourfeed.output.emit, "fit_program_feed", perturbed)
    program = tmp_path / "part.ngc"
    program.write_text(PROGRAM)
    out = tmp_path / "out.ngc"
    code = main(["optimize", "-q", str(program), "-o", str(out)])
    err = capsys.readouterr().err
    assert code in (0, 2), err  # 3 is an internal error (a bug)
    if code == 0:
        assert out.read_text().splitlines()[3].startswith("(verification: ok;")
    else:
        assert err.count("\n") == 1 and ": error: " in err or err.startswith("error: "), err
