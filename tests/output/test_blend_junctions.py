"""Two smoothing blocks that meet (the line between two corners used up by their blends): no
block stands between them in the output, so the first chord's CFBLEND carries the tangent at
the junction, and ``verify`` rebuilds both blends as optimised. Before, it took the chord's
direction there: 3 mrad off on a CAM raster, and under a jerk limit the rebuilt blends broke it
by 34 % (tool jerk 1.336 on the 1 500-block raster)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from contourfeed.errors import NCError
from contourfeed.execution.verify import build_verified_path, header_origin, verify_program
from contourfeed.nc import interpret
from contourfeed.output.emit import optimize_and_emit


def _zigzag(units: str) -> str:
    """40 lines of 0.3 units turning by 7.6 degrees with G64 P0.01: every inner line is used up,
    and A turns with the path (its tangent in degrees per program unit)."""
    lines = [f"{units} G90 G17 G64 P0.01", "G1 X0 Y0 Z0 A0 F3000"]
    lines += [f"G1 X{0.3 * k:.4f} Y{0.01 * (-1) ** k:.4f} A{0.02 * k:.4f}" for k in range(1, 41)]
    return "\n".join([*lines, "M2", ""])


@pytest.fixture(scope="module", params=["G21", "G20"])
def written(request, tmp_path_factory):  # noqa: ANN001, ANN201
    folder = tmp_path_factory.mktemp("junctions")
    program = folder / f"zigzag_{request.param}.ngc"
    program.write_text(_zigzag(request.param))
    out = folder / "out.ngc"
    emitted = optimize_and_emit(program, out, "hexaglide")
    return emitted, out.read_text(), out


def test_the_junctions_are_written_and_rebuilt_as_optimised(written) -> None:  # noqa: ANN001
    emitted, text, _ = written
    assert emitted.verification.ok
    path = emitted.result.path
    kinds = [seg.kind for seg in path.segments]
    junctions = [j for j in range(len(kinds) - 1) if kinds[j] == kinds[j + 1] == "blend"]
    assert len(junctions) >= 30
    tangents = re.findall(r"\(CFBLEND 0\.0 \S+((?: \S+){6})\)", text)
    assert len(tangents) == len(junctions)
    rebuilt, _, _ = build_verified_path(interpret(text), text, np.asarray(header_origin(text)))
    # the tangent (x, y, z and the A rate) on both sides of every junction, to rounding
    s = path.offsets[np.array(junctions) + 1]
    for side in (0, 1):
        mine = path.evaluate(s, np.array(junctions) + side)[1]
        theirs = rebuilt.evaluate(s, rebuilt.locate(s) - 1 + side)[1]
        assert np.abs(mine - theirs).max() <= 1e-9 * np.abs(mine).max()
    # and the geometry everywhere (the chords' ends are written to 1e-10 units)
    grid = np.linspace(0.0, path.length, 4001)
    (x, dx, ddx), (xv, dxv, ddxv) = path.evaluate(grid), rebuilt.evaluate(grid)
    assert np.abs(x - xv)[:, :3].max() <= 1e-10
    assert np.abs(dx - dxv)[:, :3].max() <= 1e-6  # the chord's direction: 1e-3
    assert np.abs(ddx - ddxv)[:, :3].max() <= 1e-5 * np.abs(ddx[:, :3]).max()


def test_a_junction_without_its_tangent_is_a_clear_error(written) -> None:  # noqa: ANN001
    emitted, text, out = written
    match = re.search(r"\(CFBLEND 0\.0 (\S+)(?: \S+){6}\)", text)
    assert match is not None
    stripped = text[:match.start()] + f"(CFBLEND 0.0 {match.group(1)})" + text[match.end():]
    line = text[:match.start()].count("\n") + 2  # the chord after the comment line
    with pytest.raises(NCError, match="junction tangent") as error:
        verify_program(out, emitted.result.machine, text=stripped)
    assert error.value.location is not None and error.value.location.line == line
