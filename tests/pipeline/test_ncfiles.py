"""LinuxCNC's example programs placed in the Hexaglide's working volume: each optimises, fails
with an error naming the block, or is excluded by the front end with the reason.

The slow programs (thousands of blocks or arc-to-arc smoothing) run in
``scripts/optimize_ncfiles.py``, which covers the whole folder.
"""

from __future__ import annotations

import re
import sys
from collections import Counter
from pathlib import Path

import pytest

from tests.conftest import LINUXCNC_NCFILES, REPO

sys.path.insert(0, str(REPO / "scripts"))
from optimize_ncfiles import classify  # noqa: E402

#: Run by the script only (each takes several seconds to a minute).
SLOW = {"3D_Chips.ngc", "arcspiral.ngc", "flowsnake.ngc", "plasmatest.ngc", "tort.ngc", "cds.ngc", "systems.ngc"}

_counts: Counter[str] = Counter()


def _programs() -> list[str]:
    if not LINUXCNC_NCFILES.is_dir():
        return []
    return sorted(p.name for p in LINUXCNC_NCFILES.glob("*.ngc") if p.name not in SLOW)


@pytest.fixture(scope="module")
def hexaglide():  # noqa: ANN201
    from contourfeed.machines import load_machine

    return load_machine("hexaglide")


@pytest.mark.parametrize("name", _programs())
def test_example_program(linuxcnc_ncfiles: Path, hexaglide, name: str) -> None:  # noqa: ANN001
    outcome, detail = classify(linuxcnc_ncfiles / name, hexaglide, max_grid_points=20000)
    _counts[outcome] += 1
    print(f"{outcome}: {name}: {detail}")
    assert outcome != "bug", detail
    if outcome == "error":
        assert re.match(rf".*{re.escape(name)}:\d+:\d+: error: .*blocks? \d+", detail), detail
    if outcome == "excluded":
        assert detail, "an exclusion needs a reason"


def test_zz_counts(capsys: pytest.CaptureFixture[str]) -> None:
    with capsys.disabled():
        print(f"\nLinuxCNC examples (CI subset): {dict(_counts)}")
    if _counts:
        assert _counts["optimised"] >= 1 and _counts["bug"] == 0
