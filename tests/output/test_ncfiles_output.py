"""LinuxCNC example programs placed in the Hexaglide's working volume, through optimize, the
annotated writer, verification by simulated execution and LinuxCNC's rs274.

For each: verification ok (every utilisation <= 1.001), the executed duration within 1 % of the
solver's optimum (and not below it beyond the interpolator's integration error), and rs274 reads the output without error with the same
geometry: within 1e-4 program units of the optimised path and, outside smoothing blocks, of
the input's own motions as rs274 reads them; smoothing chords within a tenth of their blend
tolerance. ``scripts/output_ncfiles.py`` runs the same on any list of programs.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from tests.conftest import LINUXCNC_NCFILES, REPO

sys.path.insert(0, str(REPO / "scripts"))
from output_ncfiles import run  # noqa: E402

#: Small-to-medium programs: lines, arcs in all three planes, helices, G64 blending, cutter
#: compensation (built-in, with rs274's tool table), inch and mm, rapids, dwells.
PROGRAMS = ("hole-circle.ngc", "polar.ngc", "3dtest.ngc", "skeleton.ngc", "comp.ngc", "toplevel.ngc",
            "useful-subroutines.ngc", "lathe_g7x_quadrants.ngc", "lathe_pawn.ngc", "lathe_g7x_face_boring.ngc")


@pytest.fixture(scope="module")
def hexaglide():  # noqa: ANN201
    from contourfeed.machines import load_machine

    return load_machine("hexaglide")


@pytest.mark.parametrize("name", PROGRAMS)
def test_example_output(linuxcnc_ncfiles: Path, rs274: str, hexaglide, name: str) -> None:  # noqa: ANN001
    row = run(LINUXCNC_NCFILES / name, hexaglide)
    print(row)
    assert row["ok"], row["max_utilization"]
    assert max(row["max_utilization"].values()) <= 1.001
    # never faster than the optimum, up to the interpolator's RK4 error at 1 ms (~1e-6)
    assert 1.0 - 1e-5 <= row["ratio"] <= 1.01
    g = row["geometry"]
    assert g["rs274_ok"], g
    assert g["max_deviation"] <= 1e-4, g
    assert g["max_input_deviation"] <= 1e-4, g
    assert g["max_chord_deviation"] <= g["chord_limit"] + 1e-12, g
