"""Fuzzing the whole optimisation: random contours, placements, options and machine limits.

Property: an error of the hierarchy with a place, an infeasible result that names its place,
or an optimal result whose every number is finite (its report is JSON without NaN). Seeded
(profile "ci").
"""

from __future__ import annotations

import json
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contourfeed.errors import ContourfeedError, InfeasibleError
from contourfeed.nc import interpret
from tests.robust.checks import FUZZ_LOOP_BOUND, assert_finite, check_error
from tests.robust.strategies import contour_programs

#: (machine, factor on the force limits, factor on the speed limits, factor on the masses)
VARIANTS = [
    ("hexaglide", 1.0, 1.0, 1.0),
    ("hexaglide", 0.02, 1.0, 1.0),  # gravity alone nearly exhausts the force: often infeasible
    ("hexaglide", 10.0, 0.01, 3.0),
    ("cartesian", 1.0, 1.0, 1.0),
    ("cartesian", 0.05, 5.0, 0.2),
    ("hexapod", 1.0, 1.0, 1.0),
]


def variant_text(name: str, force: float, speed: float, mass: float) -> str:
    text = (resources.files("contourfeed.machines") / "data" / f"{name}.toml").read_text()

    def scale(key: str, factor: float, body: str) -> str:
        def one(match: re.Match[str]) -> str:
            values = re.sub(r"-?\d+\.?\d*(?:e-?\d+)?", lambda m: repr(float(m.group()) * factor), match.group(2))
            return match.group(1) + values

        return re.sub(rf"^(\s*{key}\s*=\s*)([^#\n]*)", one, body, flags=re.M)

    text = scale("force_limit", force, text)
    text = scale("speed_limit", speed, text)
    for key in ("mass", "x_mass", "y_mass", "z_mass", "piston_mass", "cylinder_mass"):
        text = scale(key, mass, text)
    return text


@pytest.fixture(scope="module")
def machines(tmp_path_factory: pytest.TempPathFactory) -> list[object]:
    from contourfeed import load_machine

    folder = tmp_path_factory.mktemp("machines")
    loaded = []
    for k, variant in enumerate(VARIANTS):
        path = folder / f"variant{k}.toml"
        path.write_text(variant_text(*variant))
        loaded.append(load_machine(path))
    return loaded


options = st.fixed_dictionaries({}, optional={
    "corner_feed": st.sampled_from([0.0, 1e-3, 0.05]),
    "blend_tolerance": st.sampled_from([1e-6, 1e-5, 2e-4]),
    "exact_stop": st.booleans(),
    "blend_rapids": st.booleans(),
    "grid_spacing": st.sampled_from([5e-4, 2e-3, 2e-2]),
    "max_grid_points": st.sampled_from([50, 400, 5000]),
})

#: program-zero offsets from the working-volume centre (m): inside, at the edge, far outside
offsets = st.sampled_from([(0.0, 0.0, 0.0), (0.05, -0.05, 0.02), (0.3, 0.0, 0.0), (0.0, 0.0, 2.0)])


def check_optimize(text: str, machine, offset: tuple[float, float, float], kwargs: dict) -> str:  # noqa: ANN001
    """Optimise; "optimal", "infeasible" or the error class; AssertionError on a defect."""
    from contourfeed.planning.optimize import optimize_program

    try:
        program = interpret(text, filename="fuzz.ngc", max_loop_iterations=FUZZ_LOOP_BOUND)
    except ContourfeedError as error:
        return f"(nc) {type(error).__name__}"
    centre = (machine.working_volume.lower + machine.working_volume.upper) / 2.0
    lines = text.count("\n") + 1
    try:
        result = optimize_program(program, machine, origin=centre + np.asarray(offset), **kwargs)
    except ContourfeedError as error:
        check_error(error)
        return type(error).__name__
    if not result.success:
        with pytest.raises(InfeasibleError) as caught:
            result.raise_for_status()
        check_error(caught.value, lines=lines, file="fuzz.ngc")
        assert result.message
        return "infeasible"
    assert_finite("profile", result.profile.sd, result.profile.sdd, result.profile.t, result.grid.s)
    assert np.all(result.profile.sd >= 0.0)
    durations = [b.duration_s for b in result.block_durations]
    assert_finite("block durations", durations, result.duration)
    assert min(durations, default=0.0) >= 0.0 and result.duration > 0.0
    json.dumps(result.report(), allow_nan=False)  # the report has no NaN or infinity
    if "max_grid_points" in kwargs:
        assert result.grid.s.size - result.grid.reversals <= kwargs["max_grid_points"]
    return "optimal"


def test_optimize_random_programs(machines: list[object]) -> None:
    outcomes: dict[str, int] = {}

    @settings(max_examples=200)
    @given(contour_programs(max_blocks=8, size_mm=60.0), st.integers(0, len(VARIANTS) - 1), offsets, options)
    def run(text: str, k: int, offset: tuple[float, float, float], kwargs: dict) -> None:
        outcome = check_optimize(text, machines[k], offset, kwargs)
        outcomes[outcome] = outcomes.get(outcome, 0) + 1

    run()
    # the cases reach optimal results, infeasible ones and unreachable poses alike
    assert outcomes.get("optimal", 0) >= 40, outcomes
    assert outcomes.get("infeasible", 0) + outcomes.get("KinematicsError", 0) >= 20, outcomes


def test_variant_machines_differ(machines: list[object]) -> None:
    """The limits of the variants are scaled as stated (so the fuzz really varies them)."""
    base, weak = machines[0], machines[1]
    np.testing.assert_allclose(weak.limits.force, base.limits.force * 0.02)
    np.testing.assert_allclose(machines[2].limits.speed, base.limits.speed * 0.01)
