"""Benchmark the feed fit's QP and the servo-rate executor against peers on identical problems.

* QP: every per-part problem (4 unknowns, thousands of inequality rows) that ``fit_feed`` solves
  on a synthetic acceleration-bounded optimum is recorded and solved again by Clarabel (through
  its own Python API, no cvxpy), the interior-point solver cvxpy would use. Reported: time per
  problem, objective agreement, worst row violation.
* Executor: ``execute`` against ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10, one
  integration per part with a terminal event at the part end) on the same fitted feed, both
  from stop to stop. Reported: wall time, error of the duration against the analytic integral.

Run: ``python benchmarks/fit_execute.py [--sizes 2000 20000]`` from the repository root.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "tests" / "fit"))

import clarabel  # noqa: E402
from fit_reference import acceleration_problem  # noqa: E402

import contourfeed.output.fit as fit_module  # noqa: E402
from contourfeed.execution.interpolator import execute  # noqa: E402
from contourfeed.execution.feedpoly import PiecewiseFeed  # noqa: E402
from contourfeed.output.qp import solve_qp  # noqa: E402


def record_qps(problem) -> list[tuple[np.ndarray, ...]]:
    """Run the fit and keep every QP it solves (the final row set of each cutting-plane round)."""
    recorded = []
    base = fit_module.DualActiveSetQP

    class Recording(base):  # type: ignore[misc, valid-type]
        def __init__(self, H, f, **kw):
            super().__init__(H, f, **kw)
            self._H, self._f = H.copy(), f.copy()

        def solve(self):
            recorded.append((self._H, self._f, self.G.copy(), self.h.copy()))
            return super().solve()

    fit_module.DualActiveSetQP = Recording
    try:
        fit_module.fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary)
    finally:
        fit_module.DualActiveSetQP = base
    return recorded


def clarabel_qp(H, f, G, h):
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(sp.csc_matrix(np.triu(H)), f, sp.csc_matrix(G), h,
                                    [clarabel.NonnegativeConeT(G.shape[0])], settings)
    sol = solver.solve()
    return np.asarray(sol.x), str(sol.status)


def bench_qp(n: int) -> None:
    problem = acceleration_problem(4, n=n, length=0.4 * n / 300)
    qps = record_qps(problem)
    rows = np.array([q[2].shape[0] for q in qps])
    t0 = time.perf_counter()
    ours = [solve_qp(*q) for q in qps]
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    peer = [clarabel_qp(*q) for q in qps]
    t_peer = time.perf_counter() - t0
    d_obj, viol_ours, viol_peer = [], 0.0, 0.0
    statuses = {s for _, s in peer}
    for (H, f, G, h), r, (x, _) in zip(qps, ours, peer):
        if r.y is None:
            continue
        obj = lambda y: 0.5 * y @ H @ y + f @ y  # noqa: E731
        d_obj.append((obj(r.y) - obj(x)) / (1.0 + abs(obj(x))))
        viol_ours = max(viol_ours, float(np.max(G @ r.y - h, initial=0.0)))
        viol_peer = max(viol_peer, float(np.max(G @ x - h, initial=0.0)))
    print(f"| {n} | {len(qps)} | {int(rows.mean())} / {rows.max()} | {1e3 * t_ours / len(qps):.3f} | "
          f"{1e3 * t_peer / len(qps):.3f} | x{t_peer / t_ours:.1f} | {min(d_obj):.1e} .. {max(d_obj):.1e} | "
          f"{viol_ours:.1e} | {viol_peer:.1e} | {len(d_obj)} of {len(qps)}, Clarabel {sorted(statuses)} |")


def ivp_duration(feed: PiecewiseFeed) -> float:
    total = 0.0
    for k in range(feed.n_parts):
        a, b = feed.breaks[k], feed.breaks[k + 1]
        c = feed.coefficients[k]
        L = b - a

        def rhs(_t, y, c=c, a=a, L=L):
            sig = (y[0] - a) / L
            dp = np.polynomial.polynomial.polyval(sig, np.polynomial.polynomial.polyder(c)) / L
            return [y[1], 0.5 * dp]

        def end(_t, y, b=b):
            return y[0] - b

        def stop(_t, y):  # a part ending at a stop: s touches b with w = 0 and does not cross
            return y[1] if _t > 0 else 1.0

        end.terminal = stop.terminal = True
        end.direction, stop.direction = 1, -1
        w0 = np.sqrt(max(c[0], 0.0))
        res = solve_ivp(rhs, (0.0, 10 * feed.part_durations()[k]), [a, w0], method="DOP853", rtol=1e-10,
                        atol=1e-14, events=[end, stop])
        hits = [float(e[0]) for e in res.t_events if e.size]
        total += min(hits) if hits else np.nan
    return total


def bench_execute(n: int) -> None:
    problem = acceleration_problem(4, n=n, length=0.4 * n / 300)
    fit = fit_module.fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary)
    execute(fit)  # compile / load the cached kernel
    t0 = time.perf_counter()
    run = execute(fit)
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    d_peer = ivp_duration(fit.feed)
    t_peer = time.perf_counter() - t0
    exact = fit.duration
    print(f"| {n} | {fit.feed.n_parts} | {run.t.size} | {1e3 * t_ours:.2f} | {1e3 * t_peer:.1f} | "
          f"x{t_peer / t_ours:.0f} | {abs(run.duration / exact - 1):.1e} | {abs(d_peer / exact - 1):.1e} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 3000, 20000])
    args = parser.parse_args()
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), "?")
    import os

    print(f"nproc {os.cpu_count()}, {cpu}, Python {platform.python_version()}, numpy {np.__version__}, "
          f"clarabel {clarabel.__version__}")
    print("\n| grid intervals | QPs | rows mean / max | ours ms/QP | Clarabel ms/QP | ratio | "
          "objective ours - Clarabel (rel) | max row violation ours | Clarabel | feasible (ours), status |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        bench_qp(n)
    print("\n| grid intervals | parts | servo samples | ours ms | solve_ivp ms | ratio | "
          "duration error ours | solve_ivp |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        bench_execute(n)


if __name__ == "__main__":
    main()
