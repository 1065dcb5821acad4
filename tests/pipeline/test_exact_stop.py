"""Path control as LinuxCNC means it, on the paper's path (examples/paper_path.ngc, Hexaglide).

G61.1 (exact stop): "movement will stop at the end of each programmed segment", tangent joins
included; G61 (exact path): "moves will slow or stop as needed to reach every programmed point;
if two sequential moves are exactly co-linear movement will not stop". The paper's path has
only tangent line/arc joins, so G61 runs through them as G64 does and G61.1 stops at both.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from contourfeed.nc import interpret
from contourfeed.planning.optimize import optimize_program
from tests.conftest import REPO

PAPER = (REPO / "examples" / "paper_path.ngc").read_text()


def _optimize(mode: str, **options: object):  # noqa: ANN202 - OptimizationResult
    text = PAPER.replace("G21 G90 G17 G64", f"G21 G90 G17 {mode}")
    assert mode in text
    return optimize_program(interpret(text, filename=f"paper_{mode}.ngc"), "hexaglide", **options).raise_for_status()


@pytest.fixture(scope="module")
def results() -> dict[str, object]:
    return {mode: _optimize(mode) for mode in ("G64", "G61", "G61.1")}


def _block_ends(result) -> np.ndarray:  # noqa: ANN001
    """s of every join between motion blocks (the path's segment offsets inside it)."""
    return np.asarray(result.path.offsets[1:-1])


def test_g61_1_stops_at_every_block_end(results: dict[str, object]) -> None:
    result = results["G61.1"]
    ends = _block_ends(result)
    assert len(ends) == 3  # rapid | line | arc | line
    s, sd = result.profile.s, result.profile.sd
    for join in ends:
        at = np.isclose(s, join, rtol=0, atol=1e-12)
        assert at.any() and np.all(sd[at] == 0.0), (join, sd[at])
    reasons = sorted(c.reason for c in result.corners)
    assert reasons == ["G61.1", "G61.1", "rapid"]


def test_g61_1_is_strictly_slower_than_g61_and_g64(results: dict[str, object]) -> None:
    g64, g61, g611 = results["G64"], results["G61"], results["G61.1"]
    # the tangent joins: G61 does not stop (exactly co-linear / tangent moves), as G64
    assert g61.feed_duration == pytest.approx(g64.feed_duration, rel=1e-9)
    assert g611.feed_duration > g61.feed_duration * 1.2
    assert g611.duration > g61.duration
    # at the tangent joins G61 and G64 keep a positive feed
    for join in _block_ends(g61)[1:]:
        at = np.isclose(g61.profile.s, join, rtol=0, atol=1e-12)
        assert np.all(g61.profile.sd[at] > 0.1)


def test_exact_stop_option_is_g61_1_everywhere(results: dict[str, object]) -> None:
    forced = _optimize("G64", exact_stop=True)
    assert forced.feed_duration == pytest.approx(results["G61.1"].feed_duration, rel=1e-9)
    assert sorted(c.reason for c in forced.corners) == ["exact stop", "exact stop", "rapid"]


def test_corner_feed_does_not_lift_a_g61_1_stop() -> None:
    result = _optimize("G61.1", corner_feed=0.5)
    s, sd = result.profile.s, result.profile.sd
    for join in _block_ends(result):
        assert np.all(sd[np.isclose(s, join, rtol=0, atol=1e-12)] == 0.0)


def test_paper_file_unchanged() -> None:
    assert "G21 G90 G17 G64" in PAPER and Path(REPO / "examples" / "paper_path.ngc").is_file()
