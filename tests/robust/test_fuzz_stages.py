"""Fuzzing the numeric stages with random geometry and limits: path, dynamics, solver, fit.

Property for every stage: an error of the hierarchy (one line, with a place) or a result
whose numbers are finite and that keeps the stage's own guarantee (the solver's feed meets
its rows, the fitted feed stays under the optimum). Seeded (profile "ci"): the same cases on
every run.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from contourfeed.errors import ContourfeedError
from contourfeed.nc import interpret
from tests.robust.checks import FUZZ_LOOP_BOUND, assert_finite, check_error
from tests.robust.strategies import contour_programs, plausible_programs

# ----------------------------------------------------------------------------- path


@settings(max_examples=400)
@given(st.one_of(contour_programs(), plausible_programs()), st.sampled_from([(0.0, 0.0, 0.0), (0.1, -0.2, 0.7)]))
def test_path_from_random_programs(text: str, origin: tuple[float, float, float]) -> None:
    try:
        program = interpret(text, max_loop_iterations=FUZZ_LOOP_BOUND)
    except ContourfeedError:
        assume(False)
    check_path(program, text.count("\n") + 1, origin)


def check_path(program, lines: int, origin: tuple[float, float, float]) -> str:  # noqa: ANN001
    """Build, classify and smooth; "ok" or the error class; AssertionError on a defect."""
    from contourfeed.path import build_path, classify_joins, smooth_corners

    try:
        path = build_path(program, origin)
        joins = classify_joins(path)
        smooth = smooth_corners(path)
    except ContourfeedError as error:
        check_error(error)
        return type(error).__name__
    for p in (path, smooth):
        assert_finite("offsets", p.offsets)
        assert np.all(np.diff(p.offsets) > 0.0), "a segment of zero length"
        if len(p) == 0:
            continue
        k = np.repeat(np.arange(len(p)), 5)
        local = np.tile(np.linspace(0.0, 1.0, 5), len(p)) * np.diff(p.offsets)[k]
        x, dx, ddx = p.evaluate(p.offsets[k] + local, k)
        assert_finite("pose", x, dx, ddx)
        # positions are continuous from segment to segment (the Path's own contract)
        gap = np.abs(p.end_pose[:-1, :3] - p.start_pose[1:, :3]).max(initial=0.0)
        assert gap <= 1e-6 * max(1.0, np.abs(p.end_pose[:, :3]).max()), gap
    for join in joins:
        assert np.isfinite(join.angle) and 0.0 <= join.angle <= np.pi + 1e-12
        assert 1 <= join.line_before <= lines and 1 <= join.line_after <= lines
    return "ok"


# ----------------------------------------------------------------------------- dynamics
MACHINES = ("hexaglide", "hexapod", "cartesian")


@pytest.fixture(scope="module")
def machines() -> dict[str, object]:
    from contourfeed import load_machine

    return {name: load_machine(name) for name in MACHINES}


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


#: (machine name, samples, spread around home, x', x'', seed)
dynamics_inputs = st.tuples(
    st.sampled_from(MACHINES),
    st.integers(1, 6),
    st.floats(0.0, 3.0),
    st.lists(finite, min_size=6, max_size=6),
    st.lists(finite, min_size=6, max_size=6),
    st.integers(0, 2**32 - 1),
)


def test_dynamics_at_random_poses(machines: dict[str, object]) -> None:
    @settings(max_examples=300)
    @given(dynamics_inputs)
    def run(case: tuple) -> None:  # type: ignore[type-arg]
        name, *rest = case
        check_dynamics(machines[name], *rest)

    run()


def check_dynamics(machine, n: int, spread: float, dx0: list[float], ddx0: list[float], seed: int) -> str:  # noqa: ANN001
    """Path dynamics at random poses around home; "ok" or the error class."""
    from contourfeed.dynamics.reduction import SampleContext, path_dynamics

    rng = np.random.default_rng(seed)
    # poses around home, up to `spread` times the working volume's size away (many unreachable)
    half = (machine.working_volume.upper - machine.working_volume.lower) / 2.0
    x = np.tile(machine.home_pose, (n, 1))
    x[:, :3] += spread * rng.uniform(-1.0, 1.0, (n, 3)) * np.maximum(half, 0.05)
    x[:, 3:] += spread * rng.uniform(-0.3, 0.3, (n, 3))
    dx = np.tile(np.asarray(dx0) / 1e3, (n, 1))
    ddx = np.tile(np.asarray(ddx0), (n, 1))
    context = SampleContext(block=np.zeros(n, int), line=np.ones(n, int), s=np.linspace(0, 1, n), file="f.ngc")
    try:
        dyn = path_dynamics(machine, x, dx, ddx, context=context)
    except ContourfeedError as error:
        check_error(error)
        return type(error).__name__
    assert_finite(machine.name, dyn.q, dyn.dq, dyn.ddq, dyn.m, dyn.b, dyn.c, dyn.g, dyn.w, dyn.condition)
    return "ok"


# ----------------------------------------------------------------------------- solver
magnitude = st.sampled_from([0.0, 1e-9, 1e-3, 1.0, 1e3, 1e8])


@st.composite
def constraint_problems(draw: st.DrawFn, structured: bool = False):  # noqa: ANN201 - (s, rows, boundary)
    """Random rows; ``structured``: each coefficient a smooth function of s evaluated at both
    ends of every interval (as the pipeline builds them), else independent at every end."""
    from contourfeed.topp import BoundaryConditions, ConstraintRows

    n = draw(st.integers(1, 25))
    r = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    # intervals down to 1e-6 of the mean width; much narrower ones (1e-11 of the path) lose the
    # precision of u = (v_k+1 - v_k) / (2 delta) to cancellation, which is roundoff, not a defect
    widths = rng.uniform(0.0, 1.0, n) ** draw(st.sampled_from([1, 4])) + draw(st.sampled_from([1e-6, 1e-3, 1e-1]))
    s = np.concatenate([[0.0], np.cumsum(widths * draw(st.sampled_from([1e-3, 1.0, 100.0])))])
    s = np.unique(s)
    assume(s.size == n + 1)
    coeff = {}
    # structured rows have physical proportions: with a in kg, b / a is a curvature (1e-3 to
    # 1e3 1/m), d / a at most ~ gravity, the limit / a an acceleration (0.1 to 1e3 m/s^2)
    unit = draw(st.sampled_from([1e-3, 1.0, 1e3]))
    ratios = {"a": 1.0, "b": draw(st.sampled_from([0.0, 1e-3, 1.0, 1e3])), "c": draw(st.sampled_from([0.0, 1.0])),
              "d": draw(st.sampled_from([0.0, 1.0, 10.0]))}
    for name in "abcd":
        scale = ratios[name] * unit if structured else draw(magnitude)
        if structured:
            # sum of a constant and two sinusoids over s; a whole row may lack the term
            x = (s / max(s[-1], 1e-300))[:, None, None]  # (n+1, 1, 1)
            frequency, phase, amplitude = rng.uniform(0, 12, (2, r)), rng.uniform(0, 6, (2, r)), rng.normal(0, 1, (2, r))
            shape = rng.normal(0.0, 1.0, r) + (amplitude * np.sin(x * frequency + phase)).sum(axis=1)  # (n+1, r)
            at_points = shape * scale * (rng.random(r) < 0.8)
            values = np.stack([at_points[:-1], at_points[1:]], axis=1)
        else:
            values = rng.normal(0.0, 1.0, (n, 2, r)) * scale
            if draw(st.booleans()):
                values[np.repeat(rng.random((n, 1, r)) < 0.3, 2, axis=1)] = 0.0
        coeff[name] = values
    coeff["c"] = np.abs(coeff["c"]) * draw(st.sampled_from([0.0, 1.0]))
    if structured:  # a limit per row, the same everywhere; one-sided rows are one-sided throughout
        limit = (np.abs(rng.normal(0.0, 1.0, r)) + 0.1) * unit * draw(st.sampled_from([0.1, 10.0, 1e3]))
        upper = np.array(np.broadcast_to(limit, (n, 2, r)))
        lower = -upper
        upper[..., rng.random(r) < 0.2] = np.inf
        lower[..., rng.random(r) < 0.2] = -np.inf
    else:
        upper = np.abs(rng.normal(0.0, 1.0, (n, 2, r))) * draw(st.sampled_from([1e-6, 1.0, 1e6]))
        lower = -upper * draw(st.sampled_from([1.0, 0.5]))
        upper[rng.random((n, 2, r)) < draw(st.sampled_from([0.0, 0.2]))] = np.inf
        lower[rng.random((n, 2, r)) < draw(st.sampled_from([0.0, 0.5]))] = -np.inf
    rows = ConstraintRows(lower=lower, upper=upper, names=tuple(f"row{j}" for j in range(r)), **coeff)
    caps = {}
    for k in draw(st.lists(st.integers(0, n), max_size=3, unique=True)):
        caps[k] = draw(st.sampled_from([0.0, 1e-3, 0.5, 10.0]))
    boundary = BoundaryConditions(
        sd_start=draw(st.sampled_from([0.0, 0.0, 1e-3, 0.3])),
        sd_end=draw(st.sampled_from([0.0, 0.0, 1e-3, 0.3])),
        sd_max=caps,
    )
    return s, rows, boundary


#: Relative feasibility the fuzz demands of the solver. 1e-7 fails on rows with a nearly zero
#: coefficient of u (as near a dynamic singularity): see test_solver_near_singular_rows below.
SOLVER_RTOL = 1e-6


def assert_rows_hold(s: np.ndarray, rows, u: np.ndarray, v: np.ndarray, rtol: float = SOLVER_RTOL) -> None:  # noqa: ANN001
    """Every row holds to ``rtol`` of its magnitude, give or take the precision of v and u.

    The solver decides in v = sd^2 with an absolute tolerance of 1e-16 (m/s)^2
    (``kernels.ABS_TOL``, up to ten times that after a few operations: at feeds of 1e-4 m/s
    that is 1e-7 relative) on top of a few ulps,
    and u = (v_k+1 - v_k) / (2 delta) inherits that error divided by the interval width: a
    row ``a u`` with a tiny u on a narrow interval at a high speed is known only to
    ``|a| dv / (2 delta)``. That much slack is not a violation.
    """
    from contourfeed.topp.kernels import ABS_TOL

    eps = np.finfo(float).eps
    vv = np.stack([v[:-1], v[1:]], axis=1)[:, :, None]
    v_tol = 10.0 * ABS_TOL  # the tolerance accumulates over a few operations per stage
    dv = 4.0 * eps * np.maximum(v[:-1], v[1:]) + v_tol
    du = (dv / (2.0 * np.diff(s)))[:, None, None]
    value = rows.evaluate(u, v)
    bounds = np.maximum(np.abs(np.where(np.isfinite(rows.upper), rows.upper, 0.0)),
                        np.abs(np.where(np.isfinite(rows.lower), rows.lower, 0.0)))
    magnitude = np.abs(rows.a * u[:, None, None]) + np.abs(rows.b * vv) + np.abs(rows.c * np.sqrt(vv)) + np.abs(rows.d)
    slack = (rtol * (magnitude + bounds) + np.abs(rows.a) * du + np.abs(rows.b) * v_tol
             + np.abs(rows.c) * np.sqrt(v_tol) + 1e-300)
    worst = np.maximum(value - rows.upper, rows.lower - value)
    assert np.all(worst <= slack), f"row violated by {np.max(worst / slack):.3g} times the slack"


@settings(max_examples=300)
@given(constraint_problems(structured=True))
def test_solver_on_random_rows(problem) -> None:  # noqa: ANN001
    check_solver(problem)


@settings(max_examples=200)
@given(constraint_problems(structured=False))
def test_solver_on_unstructured_rows(problem) -> None:  # noqa: ANN001
    """Independent coefficients at every interval end: no exception, no NaN, a location when
    infeasible. Such rows found the solver defects pinned below (now fixed); the long run counts
    any that remain."""
    check_solver(problem, rows_must_hold=False)


def check_solver(problem, *, rows_must_hold: bool = True) -> str:  # noqa: ANN001
    """Solve; "optimal", "feasible", "infeasible" or the error class; AssertionError on a defect.

    Without ``rows_must_hold`` an "optimal" profile that breaks a row is the outcome
    ``"optimal, row violated"`` (counted by the long run) instead of an AssertionError.
    """
    from contourfeed.topp import solve

    s, rows, boundary = problem
    try:
        result = solve(s, rows, boundary)
    except ContourfeedError as error:
        check_error(error)
        return type(error).__name__
    for array in (result.sd, result.sdd, result.t, result.boundary_feed, result.max_velocity, result.controllable):
        assert not np.any(np.isnan(array))
    if result.status in ("optimal", "feasible"):  # feasible: optimality not certified
        assert_finite("profile", result.sd, result.sdd, result.t, result.duration)
        assert np.all(result.sd >= 0.0)
        for k, cap in boundary.sd_max.items():
            assert result.sd[k] <= cap * (1 + 1e-9) + 1e-12
        try:
            assert_rows_hold(s, rows, result.sdd, result.sd**2)
        except AssertionError:
            if rows_must_hold:
                raise
            return "optimal, row violated"
    else:
        assert result.status == "infeasible" and result.message
        assert result.location is not None and 0 <= result.location.index <= s.size - 1
    return result.status


def test_solver_near_singular_rows() -> None:
    """Found by the fuzz: 7 intervals, one row whose u coefficient is 1e-9 of its v coefficient
    times the interval; the optimal profile exceeds the row by 1.1e-7 of its magnitude, 1000
    times the solver's REL_TOL."""
    from pathlib import Path

    from contourfeed.topp import BoundaryConditions, ConstraintRows, solve

    data = np.load(Path(__file__).with_name("data") / "solver_near_singular_rows.npz")
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"], names=("row0",))
    result = solve(data["s"], rows, BoundaryConditions())
    assert result.success
    assert_rows_hold(data["s"], rows, result.sdd, result.sd**2, rtol=1e-8)


def test_solver_exceeds_mvc() -> None:
    """Found by the fuzz: 3 intervals, one row; at interval 1 the row has a = 0 at its end and
    a != 0 at its start. The result is "optimal" with v = 1301 at grid point 2 where that row
    (b = 8.7e-10, |.| <= 6.5e-7) and the solver's own maximum-velocity curve allow 751.6."""
    from pathlib import Path

    from contourfeed.topp import BoundaryConditions, ConstraintRows, solve

    data = np.load(Path(__file__).with_name("data") / "solver_exceeds_mvc.npz")
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"], names=("row0",))
    result = solve(data["s"], rows, BoundaryConditions())
    if result.success:
        assert np.all(result.sd[1:] <= result.max_velocity[:, 1] * (1 + 1e-9))
        assert_rows_hold(data["s"], rows, result.sdd, result.sd**2)


def test_solver_disjoint_ends() -> None:
    """Found by the fuzz: 24 intervals, one row. On interval 17 at v = 688 the row admits
    u in [-5.77e-4, -8.4e-5] at the interval's start and u <= -6.15e-4 at its end: no u
    meets both, yet the result is "optimal" there (max_velocity is inf), 2 % over the row.
    Interval 16 (a = 0) lets v jump from 2e-5 to 688 just before."""
    from pathlib import Path

    from contourfeed.topp import BoundaryConditions, ConstraintRows, solve

    data = np.load(Path(__file__).with_name("data") / "solver_disjoint_ends.npz")
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"], names=("row0",))
    result = solve(data["s"], rows, BoundaryConditions())
    if result.success:
        assert_rows_hold(data["s"], rows, result.sdd, result.sd**2)


def test_solver_sqrt_term() -> None:
    """Found by the long fuzz run with physically proportioned rows: 18 intervals, 3 rows, a
    cap sd <= 10 m/s at grid point 11, no lattice defect. On interval 5 at its end the row
    a u + c sqrt(v) + d (a = -68.6, c = 1106, d = 13871, |.| <= 249206) evaluates to 250049."""
    from pathlib import Path

    from contourfeed.topp import BoundaryConditions, ConstraintRows, solve

    data = np.load(Path(__file__).with_name("data") / "solver_structured_violation.npz")
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"], names=("r0", "r1", "r2"))
    boundary = BoundaryConditions(sd_max={int(data["cap_index"]): float(data["cap"])})
    result = solve(data["s"], rows, boundary)
    assert result.success
    assert_rows_hold(data["s"], rows, result.sdd, result.sd**2)


# ----------------------------------------------------------------------------- fit


@st.composite
def feed_profiles(draw: st.DrawFn):  # noqa: ANN201 - (s, v, blocks)
    n = draw(st.integers(1, 60))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    steps = rng.uniform(0.0, 1.0, n) + draw(st.sampled_from([1e-9, 1e-4, 0.1]))
    s = np.concatenate([[0.0], np.cumsum(steps)]) * draw(st.sampled_from([1e-4, 1e-2, 1.0, 30.0]))
    if n > 2 and draw(st.booleans()):
        k = int(rng.integers(1, n))
        s[k + 1 :] -= s[k + 1] - s[k]  # a repeated point: a part boundary
        s = np.maximum.accumulate(s)
    shape = draw(st.sampled_from(["random", "trapezoid", "zeros", "spiky"]))
    top = draw(st.sampled_from([1e-8, 1e-3, 0.05, 1.0, 25.0]))
    if shape == "random":
        v = rng.uniform(0.0, top, n + 1)
    elif shape == "trapezoid":
        v = top * np.minimum(1.0, np.minimum(s, s[-1] - s) / max(s[-1] / 4, 1e-300))
    elif shape == "zeros":
        v = np.where(rng.random(n + 1) < 0.3, 0.0, top)
    else:
        v = np.full(n + 1, top)
        v[rng.integers(0, n + 1, 3)] = top * 1e-6
    if draw(st.booleans()):
        v[0] = v[-1] = 0.0
    blocks = None
    if draw(st.booleans()) and n > 3:
        blocks = np.unique(rng.integers(1, n, 2))
    return s, v, blocks


@settings(max_examples=300)
@given(feed_profiles(), st.booleans())
def test_fit_on_random_profiles(profile, with_check: bool) -> None:  # noqa: ANN001
    check_fit(profile, with_check)


def check_fit(profile, with_check: bool) -> str:  # noqa: ANN001
    """Fit; "ok" or the error class; AssertionError on a defect."""
    from contourfeed.output.fit import fit_feed

    s, v, blocks = profile
    v_max = float(v.max())
    # a limit the optimum meets: sd^2 at most v_max, with a bounded acceleration
    check = (lambda ss, vv, uu: np.maximum(vv / max(v_max, 1e-300), 0.0)) if with_check else None
    try:
        result = fit_feed(s, v, check, blocks=blocks)
    except ContourfeedError as error:
        check_error(error)
        return type(error).__name__
    assert_finite("fit", result.duration, result.duration_optimal)
    if with_check:  # (documented: nan without a checker)
        assert_finite("utilisation", result.max_utilization, [p.max_utilization for p in result.parts])
    for part in result.parts:
        assert_finite("part", part.s_start, part.s_end, part.coefficients, part.time, part.time_optimal)
        assert part.s_end >= part.s_start
        sigma = np.linspace(0.0, 1.0, 33)
        p = np.polyval(part.coefficients[::-1], sigma)
        # the optimum in the part's own coordinate: a part a few ulps long has no room for
        # s values between its ends, but sigma does (v is linear between the nodes)
        inside = (s > part.s_start) & (s < part.s_end)
        nodes = np.concatenate(([0.0], (s[inside] - part.s_start) / (part.s_end - part.s_start), [1.0]))
        ends = [np.interp(part.s_start, s, v, right=np.nan), np.interp(part.s_end, s, v)]
        if np.any(s == part.s_start):  # a repeated point: the merged (smaller) value counts
            ends[0] = v[s == part.s_start].min()
        if np.any(s == part.s_end):
            ends[1] = v[s == part.s_end].min()
        v_opt = np.interp(sigma, nodes, np.concatenate(([ends[0]], v[inside], [ends[1]])))
        assert np.all(p <= v_opt + 1e-9 * max(v_max, 1e-12) + 1e-15), "fitted feed above the optimum"
    return "ok"
