"""Cost of the optimality certificate on problems with viscous rows, against the main passes.

Every profile of a problem with viscous rows is certified (``solver._certify_viscous``: speed
bounds from a linear relaxation, the per-constraint certificate, and where it fails the
relaxation's optimum and an improved profile).  This measures, on the tests' physical-style
random problems (``tests/topp/problems.random_problem(seed, n, viscous=True)``), the time of
the whole solve, of the certification inside it and of the main passes alone (backward and
forward pass), the best of ``--repeat`` runs each, and counts the statuses.

    PYTHONPATH=src python benchmarks/viscous_certificate.py --sizes 300 3000 30000

Seed 5 is left out by default: from N = 3000 on its main profile breaks a viscous row, and the
exact sets (pure Python, minutes at that size) decide -- a cost of that path, not of the
certificate.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / "src"), str(REPO)]

from contourfeed.topp import solve, solver  # noqa: E402
from tests.topp.problems import random_problem  # noqa: E402


def timed_solve(s, rows, repeat: int):
    """(best solve time, best certification time within it, result)."""
    original = solver._certify_viscous
    spent = []

    def spy(*args):
        start = time.perf_counter()
        out = original(*args)
        spent.append(time.perf_counter() - start)
        return out

    solver._certify_viscous = spy
    try:
        best, best_cert, result = np.inf, 0.0, None
        for _ in range(repeat):
            spent.clear()
            start = time.perf_counter()
            result = solve(s, rows, curves=False)
            elapsed = time.perf_counter() - start
            if elapsed < best:
                best, best_cert = elapsed, sum(spent)
    finally:
        solver._certify_viscous = original
    return best, best_cert, result


def passes_time(s, rows, repeat: int) -> float:
    delta = np.diff(s)
    cap = np.full(s.size, np.inf)
    problem = solver._Problem(rows, delta, cap, 0.0, 0.0)
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        problem.passes(cap)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 3000, 30000])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4, 6, 7, 8])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    s, rows = random_problem(0, n=50, viscous=True)  # compile the kernels
    solve(s, rows)
    for n in args.sizes:
        total, cert, passes, statuses, gaps = [], [], [], {}, []
        for seed in args.seeds:
            s, rows = random_problem(seed, n=n, viscous=True)
            t, c, result = timed_solve(s, rows, args.repeat)
            total.append(t)
            cert.append(c)
            passes.append(passes_time(s, rows, args.repeat))
            statuses[result.status] = statuses.get(result.status, 0) + 1
            if result.status == "feasible":
                gaps.append(result.optimality_gap)
        ratio = np.array(cert) / np.array(passes)
        print(f"N={n:6d}: solve median {1e3 * np.median(total):8.2f} ms, certification median "
              f"{1e3 * np.median(cert):8.2f} ms, main passes median {1e3 * np.median(passes):8.2f} ms; "
              f"certification / passes median {np.median(ratio):5.2f}, max {np.max(ratio):5.2f}; "
              f"statuses {statuses}; bounds of the feasible: "
              + (", ".join(f"{g:.2g}" for g in sorted(gaps)) if gaps else "-"))


if __name__ == "__main__":
    main()
