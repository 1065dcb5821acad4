"""Benchmark two versions of the feed fit's QP on the same recorded problems, interleaved.

The per-part QPs of ``benchmarks/fit_execute.py`` (synthetic acceleration-bounded optima, seed 4)
are solved from scratch by the working tree's ``contourfeed.output.qp.solve_qp`` and by the one in a
baseline file, alternately, best of ``--repeats`` runs each, so that the load of a shared
machine hits both alike. Reported: ms per QP, ratio, status agreement, largest difference of
the solutions, iterations.

Run: ``git show REV:src/contourfeed/qp.py > /tmp/qp_base.py`` then
``python benchmarks/qp_versions.py /tmp/qp_base.py [--sizes 300 3000 20000]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "tests" / "fit"))
sys.path.insert(0, str(REPO / "benchmarks"))

from fit_execute import record_qps  # noqa: E402
from fit_reference import acceleration_problem  # noqa: E402

import contourfeed.output.qp as current  # noqa: E402


def load_baseline(path: str):
    spec = importlib.util.spec_from_file_location("qp_baseline", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["qp_baseline"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("baseline", help="a qp.py to compare with")
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 3000, 20000])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    base = load_baseline(args.baseline)
    print("| grid intervals | QPs | baseline ms/QP | ours ms/QP | ours / baseline | same status | max abs y difference | iterations baseline, ours |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        qps = record_qps(acceleration_problem(4, n=n, length=0.4 * n / 300))
        best = {"base": np.inf, "ours": np.inf}
        for _ in range(args.repeats):
            for name, module in (("base", base), ("ours", current)):
                t0 = time.perf_counter()
                for q in qps:
                    module.solve_qp(*q)
                best[name] = min(best[name], time.perf_counter() - t0)
        rb = [base.solve_qp(*q) for q in qps]
        ro = [current.solve_qp(*q) for q in qps]
        same = sum(a.status == b.status for a, b in zip(rb, ro))
        dy = max((float(np.max(np.abs(a.y - b.y))) for a, b in zip(rb, ro) if a.y is not None and b.y is not None),
                 default=float("nan"))
        print(f"| {n} | {len(qps)} | {1e3 * best['base'] / len(qps):.3f} | {1e3 * best['ours'] / len(qps):.3f} | "
              f"{best['ours'] / best['base']:.2f} | {same} of {len(qps)} | {dy:.1e} | "
              f"{sum(r.iterations for r in rb)}, {sum(r.iterations for r in ro)} |")


if __name__ == "__main__":
    main()
