"""Acceptance 4: 1000 seeded random problems, each optimal and feasible or correctly infeasible."""

from __future__ import annotations

import numpy as np

from contourfeed.topp import (
    BoundaryConditions,
    ConstraintRows,
    actuator_force_rows,
    actuator_speed_rows,
    coulomb_terms,
    solve,
    tool_feed_rows,
)

from .problems import clarabel_solution, ends, random_grid, smooth

COUNT = 1000


def random_case(seed: int):
    rng = np.random.default_rng(10_000 + seed)
    n = int(rng.integers(8, 40))
    act = int(rng.integers(1, 4))
    s = random_grid(rng, n, rng.uniform(0.01, 1.0))
    dq = smooth(rng, s, act, rng.uniform(0.2, 2.0), terms=2)
    m = smooth(rng, s, act, rng.uniform(1, 100), offset=rng.uniform(-20, 20), terms=2)
    b = smooth(rng, s, act, rng.uniform(1, 500), terms=2)
    g = smooth(rng, s, act, rng.uniform(1, 200), offset=rng.uniform(-150, 150), terms=2)
    force = rng.uniform(50, 400, act)  # sometimes below gravity: infeasible blocks
    w = coulomb_terms(ends(dq), rng.uniform(0, 50, act))
    viscous = rng.random() < 0.2
    c = ends(dq * rng.uniform(1, 100, act)) if viscous else None
    parts = [tool_feed_rows(np.full(n, rng.uniform(0.05, 3.0))),
             actuator_force_rows(ends(m), ends(b), ends(g), force, c=c, coulomb=w)]
    if rng.random() < 0.5:
        parts.append(actuator_speed_rows(ends(dq), rng.uniform(0.1, 2.0, act)))
    rows = ConstraintRows.stack(parts)
    caps = {}
    if rng.random() < 0.3:
        for k in rng.choice(np.arange(1, n), size=int(rng.integers(1, 3)), replace=False):
            caps[int(k)] = float(rng.choice([0.0, rng.uniform(0, 0.5)]))
    bc = BoundaryConditions(
        sd_start=float(rng.choice([0.0, rng.uniform(0, 1.0)])) if rng.random() < 0.3 else 0.0,
        sd_end=float(rng.choice([0.0, rng.uniform(0, 1.0)])) if rng.random() < 0.3 else 0.0,
        sd_max=caps,
    )
    return s, rows, bc, viscous


def test_thousand_random_problems() -> None:
    counts = {"optimal": 0, "feasible": 0, "infeasible": 0, "checked_infeasible": 0}
    for seed in range(COUNT):
        s, rows, bc, viscous = random_case(seed)
        r = solve(s, rows, bc)
        n = s.size - 1
        for arr in (r.sd, r.sdd, r.t, r.boundary_feed, r.max_velocity, r.controllable):
            assert not np.any(np.isnan(arr)), seed
        counts[r.status] += 1
        if r.status == "feasible":  # every row holds, optimality bounded (viscous rows only)
            assert viscous and r.success and not r.certified_optimal, seed
            assert 0.0 < r.optimality_gap and "slower than the optimum" in r.message, seed
        if r.status in ("optimal", "feasible"):
            assert rows.violation(r.sdd, r.sd**2).max() <= 1e-9, seed
            assert np.isfinite(r.duration) and np.all(np.diff(r.t) > 0), seed
            assert abs(r.sd[0] - bc.sd_start) <= 1e-9 * max(1, bc.sd_start), seed
            assert abs(r.sd[-1] - bc.sd_end) <= 1e-9 * max(1, bc.sd_end), seed
            for k, cap in bc.sd_max.items():
                assert r.sd[k] <= cap * (1 + 1e-9) + 1e-12, seed
        else:
            assert r.status == "infeasible", seed
            loc = r.location
            assert loc is not None and 0 <= loc.index <= n, seed
            assert loc.s == s[loc.index], seed
            assert loc.row in rows.names + ("sd_start", "sd_end", "sd_max", "several rows"), seed
            assert r.duration == np.inf
            if not viscous:
                # the convex solver agrees that no feasible motion exists, or (a zero speed
                # over a whole interval: infinite time) its optimum stops on that interval
                ref = clarabel_solution(s, rows, bc.sd_start, bc.sd_end, bc.sd_max)
                if ref is not None:
                    assert "zero over the whole interval" in r.message, (seed, r.message)
                    k = loc.index
                    assert max(ref[k], ref[k + 1]) <= 1e-7, (seed, ref[k], ref[k + 1])
                counts["checked_infeasible"] += 1
    assert counts["optimal"] + counts["feasible"] + counts["infeasible"] == COUNT
    # both outcomes occur in the suite (recorded: about a third infeasible)
    assert counts["optimal"] > 300 and counts["infeasible"] > 100, counts
