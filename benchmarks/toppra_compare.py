"""Solver vs toppra (seidel) on identical 6-actuator problems, same run.

Problems (the same spline path, limits and inverse dynamics for both):
  A. actuator velocity + acceleration limits;
  B. actuator velocity + force limits through inverse dynamics with Coulomb friction
     (a closed-form 6-actuator model defined here: configuration-dependent inertia with
     coupling, velocity-quadratic terms, gravity, Coulomb friction);
  C. the Hexaglide (``load_machine("hexaglide")``) along a circle with a tilting orientation:
     actuator speed + force limits with Coulomb friction (its viscous friction left out, which
     toppra's linear constraints cannot express); ours from ``path_dynamics``, toppra's from
     the machine's inverse dynamics and Jacobian per point (N <= 1e4: toppra's set-up calls
     them in Python).
toppra: ``TOPPRA(..., solver_wrapper="seidel")`` with the interpolation discretisation (rows at
both ends of every interval: the same discretised problem as ours); its solve time is
``compute_parameterization``; its constraint set-up (the constructor, which evaluates the
inverse dynamics per point in Python) is reported apart.  Ours: ``solve(s, rows)`` (with and
without the step-1 curves), rows built from the same arrays.  Each timing is the best of
``--repeat`` calls; ``--rounds`` rounds take all timings in turn, and the medians over the
rounds (times, and the per-round ratios) are reported.

Run:  PYTHONPATH=src python benchmarks/toppra_compare.py [--sizes 100 1000 10000 100000]
      [--repeat 3] [--rounds 3] [--problems A B C]
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint as tc
from toppra.constraint import DiscretizationType

from contourfeed.dynamics.reduction import path_dynamics
from contourfeed.machines.definition import load_machine
from contourfeed.topp import (
    ConstraintRows,
    actuator_acceleration_rows,
    actuator_force_rows,
    actuator_speed_rows,
    coulomb_terms,
    solve,
)

DOF = 6
rng = np.random.default_rng(7)
WAYPOINTS = rng.uniform(-1.0, 1.0, (8, DOF))
VMAX = np.array([1.2, 1.0, 1.4, 0.9, 1.1, 1.3])
AMAX = np.array([4.0, 3.0, 5.0, 3.5, 4.5, 2.5])
FMAX = np.array([900.0, 800.0, 1000.0, 700.0, 850.0, 950.0])
COULOMB = np.array([20.0, 35.0, 15.0, 25.0, 30.0, 10.0])
M0 = np.diag([40.0, 35.0, 50.0, 30.0, 45.0, 38.0]) + 4.0 * (np.ones((DOF, DOF)) - np.eye(DOF))
GRAV = np.array([150.0, -120.0, 90.0, 200.0, -60.0, 110.0])


def inverse_dynamics(q, qd, qdd):
    """Closed-form 6-actuator dynamics, vectorised over leading axes (..., 6) -> (..., 6).

    tau = M(q) qdd + k cos(q) qd^2 + coupling (qd . qd) sin(q) + gravity cos(q)
    (no friction: Coulomb is added per row / by toppra's friction term).
    """
    q, qd, qdd = np.asarray(q), np.asarray(qd), np.asarray(qdd)
    inertia = np.einsum("jk,...k->...j", M0, qdd) + 10.0 * np.sin(q) * qdd
    quad = 12.0 * np.cos(q) * qd**2 + 3.0 * np.sin(q) * np.sum(qd**2, axis=-1, keepdims=True)
    return inertia + quad + GRAV * np.cos(q)


class Circle(toppra.interpolator.AbstractGeometricPath):
    """Pose path around the Hexaglide's home pose: circle r = 0.15 m, tilting orientation."""

    radius = 0.15

    def __init__(self, home):
        self.home = np.asarray(home, float)

    @property
    def dof(self) -> int:
        return 6

    @property
    def path_interval(self):
        return np.array([0.0, 2 * np.pi * self.radius])

    def __call__(self, s, order=0):
        s = np.atleast_1d(np.asarray(s, float))
        t = s / self.radius
        r = self.radius
        k = 1.0 / r
        if order == 0:
            out = np.column_stack((r * np.cos(t), r * np.sin(t), 0 * s, 0.05 * np.sin(t),
                                   0.05 * np.cos(t), 0.1 * np.sin(t))) + self.home
        elif order == 1:
            out = np.column_stack((-np.sin(t), np.cos(t), 0 * s, 0.05 * k * np.cos(t),
                                   -0.05 * k * np.sin(t), 0.1 * k * np.cos(t)))
        else:
            out = np.column_stack((-k * np.cos(t), -k * np.sin(t), 0 * s,
                                   -0.05 * k * k * np.sin(t), -0.05 * k * k * np.cos(t),
                                   -0.1 * k * k * np.sin(t)))
        return out


HEXAGLIDE = load_machine("hexaglide")


def path_and_grid(n: int, problem: str = "A"):
    if problem == "C":
        path = Circle(HEXAGLIDE.home_pose)
        return path, np.linspace(0, path.path_interval[1], n + 1)
    path = toppra.SplineInterpolator(np.linspace(0, 1, WAYPOINTS.shape[0]), WAYPOINTS)
    s = np.linspace(0, 1, n + 1)
    return path, s


def ends(x):
    return np.stack([x[:-1], x[1:]], axis=1)


def our_rows(problem: str, path, s) -> ConstraintRows:
    if problem == "C":
        pd = path_dynamics(HEXAGLIDE, path(s), path(s, 1), path(s, 2))
        lim = HEXAGLIDE.limits
        return (actuator_speed_rows(ends(pd.dq), lim.speed)
                + actuator_force_rows(ends(pd.m), ends(pd.b), ends(pd.g), lim.force,
                                      coulomb=ends(pd.w)))
    q, dq, ddq = path(s), path(s, 1), path(s, 2)
    parts = [actuator_speed_rows(ends(dq), VMAX)]
    if problem == "A":
        parts.append(actuator_acceleration_rows(ends(dq), ends(ddq), AMAX))
    else:
        zero = np.zeros_like(q)
        g = inverse_dynamics(q, zero, zero)
        m = inverse_dynamics(q, zero, dq) - g
        b = inverse_dynamics(q, dq, ddq) - g
        # toppra's friction term is coulomb * sign(q'(s_k)) per point: the same here
        w = np.sign(dq) * COULOMB
        parts.append(actuator_force_rows(ends(m), ends(b), ends(g), FMAX, coulomb=ends(w)))
    return ConstraintRows.stack(parts)


def hexaglide_constraints():
    """toppra constraints for C: actuator speed as (J x')^2 sd^2 <= vmax^2, forces from the
    inverse dynamics with Coulomb friction of sign(q') = sign(J x')."""
    machine, lim = HEXAGLIDE, HEXAGLIDE.limits
    n = len(machine.actuator_names)

    def speed_sq(x, xd, xdd):
        return (machine.jacobian(x[None])[0] @ xd) ** 2

    def torque(x, xd, xdd):
        return machine.inverse_dynamics(x[None], xd[None], xdd[None], friction=False)[0]

    def friction(path, s):
        x, dx = path(s)[0], path(s, 1)[0]
        return np.sign(machine.jacobian(x[None])[0] @ dx) * machine.friction.coulomb

    eye = np.eye(n)
    speed = tc.SecondOrderConstraint(speed_sq, lambda _: eye, lambda _: lim.speed**2, n,
                                     discretization_scheme=DiscretizationType.Interpolation)
    both = np.vstack((eye, -eye))
    g_aug = np.concatenate((lim.force, lim.force))
    force = tc.SecondOrderConstraint(torque, lambda _: both, lambda _: g_aug, n,
                                     custom_term=friction,
                                     discretization_scheme=DiscretizationType.Interpolation)
    return [speed, force]


def toppra_instance(problem: str, path, s):
    if problem == "C":
        return toppra.algorithm.TOPPRA(hexaglide_constraints(), path, gridpoints=s,
                                       solver_wrapper="seidel")
    vel = tc.JointVelocityConstraint(np.stack([-VMAX, VMAX], axis=1))
    if problem == "A":
        second = tc.JointAccelerationConstraint(
            np.stack([-AMAX, AMAX], axis=1), discretization_scheme=DiscretizationType.Interpolation)
    else:
        second = tc.JointTorqueConstraint(
            lambda q, qd, qdd: inverse_dynamics(q, qd, qdd),
            np.stack([-FMAX, FMAX], axis=1), COULOMB,
            discretization_scheme=DiscretizationType.Interpolation)
    return toppra.algorithm.TOPPRA([vel, second], path, gridpoints=s, solver_wrapper="seidel")


def duration_of(s, sd):
    return float(np.sum(2 * np.diff(s) / (sd[:-1] + sd[1:])))


def best_time(fn, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run(sizes, repeat, rounds, problems=("A", "B", "C")):
    rows_out = []
    for problem in problems:
        for n in sizes:
            if problem == "C" and n > 10_000:
                continue
            path, s = path_and_grid(n, problem)
            rows = our_rows(problem, path, s)
            solve(s, rows)  # compile / warm caches
            t0 = time.perf_counter()
            inst = toppra_instance(problem, path, s)
            t_setup = time.perf_counter() - t0
            res = inst.compute_parameterization(0, 0)
            # rounds of (ours, toppra) timings in turn: the machine's load changes within a run,
            # so each round's ratio compares timings taken close together; medians reported
            rec = {key: [] for key in ("ours", "curves", "greedy", "toppra")}
            for _ in range(rounds):
                t, prof = best_time(lambda: solve(s, rows, curves=False), repeat)
                rec["ours"].append(t)
                rec["curves"].append(best_time(lambda: solve(s, rows), repeat)[0])
                t, prof_g = best_time(
                    lambda: solve(s, rows, curves=False, resolve_defects=False), repeat)
                rec["greedy"].append(t)
                t, res = best_time(lambda: inst.compute_parameterization(0, 0), repeat)
                rec["toppra"].append(t)
            med = {key: float(np.median(val)) for key, val in rec.items()}
            per_round = lambda key: np.array(rec["toppra"]) / np.array(rec[key])  # noqa: E731
            ratio = lambda key: float(np.median(per_round(key)))  # noqa: E731
            sd_t = res[1]
            ok_t = sd_t is not None and np.all(np.isfinite(sd_t))
            d_t = duration_of(s, sd_t) if ok_t else np.nan
            viol_t = rows.violation(res[0], sd_t**2).max() if ok_t else np.nan
            rows_out.append(dict(
                problem=problem, n=n, ours=med["ours"], ours_curves=med["curves"],
                toppra=med["toppra"], greedy=med["greedy"], speedup_greedy=ratio("greedy"),
                ratio_greedy=prof_g.duration / d_t, toppra_setup=t_setup,
                speedup=ratio("ours"), speedup_all=sorted(per_round("ours")),
                d_ours=prof.duration, d_toppra=d_t, ratio=prof.duration / d_t, status=prof.status,
                viol_ours=rows.violation(prof.sdd, prof.sd**2).max(), viol_toppra=viol_t,
            ))
            r = rows_out[-1]
            print(f"{problem} N={n:>6}: ours {r['ours']*1e3:8.2f} ms (with curves {r['ours_curves']*1e3:8.2f},"
                  f" greedy only {r['greedy']*1e3:8.2f})"
                  f"  toppra {r['toppra']*1e3:9.2f} ms (+ setup {r['toppra_setup']*1e3:8.1f})"
                  f"  speed-up {r['speedup']:6.1f}x (rounds: "
                  + ", ".join(f"{x:.1f}" for x in r["speedup_all"]) + ")"
                  f"  duration ours/toppra {r['ratio']:.6f}"
                  f"  max row violation ours {r['viol_ours']:.1e} toppra {r['viol_toppra']:.1e}",
                  flush=True)
    return rows_out


def machine() -> str:
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import os

    return (f"{os.cpu_count()} cores, {cpu}; Python {platform.python_version()}, "
            f"numpy {np.__version__}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10_000, 100_000])
    parser.add_argument("--repeat", type=int, default=3, help="best of this many per timing")
    parser.add_argument("--rounds", type=int, default=3, help="rounds; medians reported")
    parser.add_argument("--problems", nargs="+", default=["A", "B", "C"], choices="ABC")
    args = parser.parse_args()
    print(machine())
    results = run(args.sizes, args.repeat, args.rounds, args.problems)
    print("\n| problem | N | ours [ms] | speed-up | duration ours / toppra | greedy only [ms] |"
          " speed-up | duration / toppra | ours + curves [ms] | toppra seidel [ms] |"
          " max violation ours | toppra |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        print(f"| {r['problem']} | {r['n']} | {r['ours']*1e3:.2f} | {r['speedup']:.1f}x | "
              f"{r['ratio']:.7f} | {r['greedy']*1e3:.2f} | {r['speedup_greedy']:.1f}x | "
              f"{r['ratio_greedy']:.7f} | {r['ours_curves']*1e3:.1f} | {r['toppra']*1e3:.1f} | "
              f"{r['viol_ours']:.1e} | {r['viol_toppra']:.1e} |")


if __name__ == "__main__":
    main()
