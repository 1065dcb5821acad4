"""Benchmark: path dynamics of the Hexaglide, us per grid point, against toppra-style callbacks.

Ours: ``contourfeed.dynamics.reduction.path_dynamics`` (compiled fused kernel for the Hexaglide), and the
generic numpy route (three stacked inverse-dynamics evaluations) for reference. Peer: toppra's
own ``SecondOrderConstraint.compute_constraint_params``, which calls the inverse dynamics once
per grid point and term through a Python callback. Two callbacks into the same model: a
compiled single-pose inverse dynamics (the fair peer: what the callback structure itself
costs) and the numpy inverse dynamics with one pose at a time (what a direct use costs; run on
fewer points). All compute the same m, b, g; the script checks that they agree.

Run: ``python benchmarks/path_dynamics.py [--sizes 100000 1000000] [--peer-sizes 100000 1000000]
[--numpy-peer-sizes 2000]``
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import contourfeed  # noqa: E402
from contourfeed.dynamics import reduction as dynamics  # noqa: E402


class Loop:
    """A closed test path around TCP (0, 0, -1): circle r = 0.2 m, z wave, tilting orientation."""

    dof = 6
    length = 2 * np.pi * 0.2

    def __call__(self, s: np.ndarray, order: int = 0) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        t = s / 0.2
        if order == 0:
            return np.column_stack((0.2 * np.cos(t), 0.2 * np.sin(t), -1.0 + 0.05 * np.sin(2 * s),
                                    0.05 * np.sin(s), 0.05 * np.cos(s), 0.1 * np.sin(s)))
        if order == 1:
            return np.column_stack((-np.sin(t), np.cos(t), 0.1 * np.cos(2 * s),
                                    0.05 * np.cos(s), -0.05 * np.sin(s), 0.1 * np.cos(s)))
        return np.column_stack((-np.cos(t) / 0.2, -np.sin(t) / 0.2, -0.2 * np.sin(2 * s),
                                -0.05 * np.sin(s), -0.05 * np.cos(s), -0.1 * np.sin(s)))


class NumpyRoute:
    """The machine without its compiled path terms: path_dynamics takes the generic route."""

    def __init__(self, machine) -> None:
        self._machine = machine

    def __getattr__(self, name: str):
        if name == "path_terms":
            raise AttributeError(name)
        return getattr(self._machine, name)


def best_of(repeats: int, run) -> tuple[float, float]:
    """Best wall-clock and process CPU time (s) of ``repeats`` runs (CPU time is less disturbed
    by other processes on a shared machine)."""
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        run()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return min(wall), min(cpu)


def row(n: int, label: str, wall: float, cpu: float, note: str = "") -> str:
    return f"| {n} | {label} | {wall:.3f} | {wall / n * 1e6:.2f} | {cpu / n * 1e6:.2f}{note} |"


def compiled_point_inverse_dynamics(machine):
    """ID(p, v, a) for one pose through the compiled kernel (b + g of the motion (v, a))."""
    from contourfeed.machines.hexaglide_kernel import hexaglide_path_terms

    params = (np.ascontiguousarray(machine.platform_joints - machine.tcp), np.ascontiguousarray(machine.rails),
              np.ascontiguousarray(machine.branches, dtype=float), float(machine.strut_length),
              np.ascontiguousarray(machine.limits.travel_min), np.ascontiguousarray(machine.limits.travel_max),
              np.ascontiguousarray(machine.platform.center_of_mass - machine.tcp),
              np.ascontiguousarray(machine.platform.inertia), float(machine.platform.mass),
              float(machine.slider_mass), float(machine.strut_mass), float(machine.gravity),
              np.ascontiguousarray(machine.friction.viscous), np.ascontiguousarray(machine.friction.coulomb))
    # q, dq, ddq, m, b, c, g, w, condition, reachable
    out = [np.empty((1, 6)) for _ in range(8)] + [np.empty(1), np.empty((1, 6), dtype=np.bool_)]

    def inv_dyn(p, v, a):
        hexaglide_path_terms(p[None], v[None], a[None], *params, *out)
        return out[4][0] + out[6][0]
    return inv_dyn


def numpy_point_inverse_dynamics(machine):
    def inv_dyn(p, v, a):
        return machine.inverse_dynamics(p[None], v[None], a[None], friction=False)[0]
    return inv_dyn


def toppra_peer(machine, inv_dyn, path: Loop, s: np.ndarray):
    from toppra.constraint import DiscretizationType, SecondOrderConstraint

    limit = machine.limits.force
    constraint = SecondOrderConstraint(
        inv_dyn, lambda p: np.vstack((np.eye(6), -np.eye(6))), lambda p: np.r_[limit, limit], dof=6,
        discretization_scheme=DiscretizationType.Collocation)
    return constraint.compute_constraint_params(path, s)


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--peer-sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--numpy-peer-sizes", type=int, nargs="*", default=[2_000])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    import numba
    import toppra  # noqa: F401

    from importlib.metadata import version

    print(f"machine: nproc={os.cpu_count()}, CPU {cpu_model()}, load average {os.getloadavg()[0]:.2f}")
    print(f"Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
          f"toppra {version('toppra')}")
    machine = contourfeed.load_machine("hexaglide")
    path = Loop()
    warm = np.linspace(0.0, path.length, 16)
    dynamics.path_dynamics(machine, path(warm), path(warm, 1), path(warm, 2))  # compile / load cache
    print("| grid points | method | wall s | us per grid point (wall) | us per grid point (CPU) |")
    print("|---|---|---|---|---|")
    results = {}
    for n in sorted(set(args.sizes) | set(args.peer_sizes) | set(args.numpy_peer_sizes)):
        s = np.linspace(0.0, path.length, n)
        x, dx, ddx = path(s), path(s, 1), path(s, 2)
        if n in args.sizes:
            ours = best_of(args.repeats, lambda: dynamics.path_dynamics(machine, x, dx, ddx))
            numpy_route = best_of(1, lambda: dynamics.path_dynamics(NumpyRoute(machine), x, dx, ddx))
            results[n] = ours
            print(row(n, "contourfeed path_dynamics (compiled kernel)", *ours))
            print(row(n, "contourfeed path_dynamics (numpy route, 3 stacked ID)", *numpy_route))
        peers = []
        if n in args.peer_sizes:
            peers.append(("compiled single-pose ID", compiled_point_inverse_dynamics(machine)))
        if n in args.numpy_peer_sizes:
            peers.append(("numpy ID, one pose per call", numpy_point_inverse_dynamics(machine)))
        for label, inv_dyn in peers:
            start, start_cpu = time.perf_counter(), time.process_time()
            a, b, c, *_ = toppra_peer(machine, inv_dyn, path, s)
            peer = time.perf_counter() - start, time.process_time() - start_cpu
            ours = results.get(n)
            ratio = f" (x{peer[1] / ours[1]:.0f} ours)" if ours else ""
            print(row(n, f"toppra SecondOrderConstraint, per-point callbacks: {label}", *peer, ratio))
            ref = dynamics.path_dynamics(machine, x, dx, ddx)
            diff = max(np.max(np.abs(a - ref.m)) / np.max(np.abs(ref.m)),
                       np.max(np.abs(b - ref.b)) / np.max(np.abs(ref.b)),
                       np.max(np.abs(c - ref.g)) / np.max(np.abs(ref.g)))
            print(f"|   | (m, b, g of this peer agree with ours to {diff:.1e} relative) | | | |")

if __name__ == "__main__":
    main()
