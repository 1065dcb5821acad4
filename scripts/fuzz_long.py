"""The long fuzz run (outside CI): the test suite's generators and properties, many more cases.

Every case ends in an *outcome*: ``ok`` (or the solver's ``optimal`` / ``infeasible``), the
class name of an error of the hierarchy (an anticipated error, one line with a place), or a
*defect*: any other exception, a broken property (an AssertionError of the checks, e.g. a
non-finite number in a result marked ok), or a known solver defect class ("optimal, row
violated"). The counts per target and outcome are printed at the end; the first inputs of every
defect signature are written to ``--out`` so they can become regression tests.

Run from the repository (the generators live in tests/robust)::

    nice -n 10 python scripts/fuzz_long.py --cases 100000 --seed 1 --out fuzz_defects.txt

Options: ``--targets nc.tokens,solver.structured`` runs a subset; ``--list`` names them.
"""

from __future__ import annotations

import argparse
import collections
import pickle
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / "src"), str(REPO)]

import numpy as np  # noqa: E402
from hypothesis import HealthCheck, Phase, given, seed, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from contourfeed.errors import ContourfeedError  # noqa: E402
from contourfeed.nc import interpret  # noqa: E402
from tests.robust import strategies as gen  # noqa: E402
from tests.robust import test_fuzz_pipeline as pipeline  # noqa: E402
from tests.robust import test_fuzz_stages as stages  # noqa: E402
from tests.robust.checks import FUZZ_LOOP_BOUND, interpret_checked  # noqa: E402

NCFILES = Path("/usr/share/linuxcnc/ncfiles")

#: Outcomes that are defects although no exception escaped.
DEFECT_OUTCOMES = {"optimal, row violated"}


def _path_case(text: str) -> str:
    try:
        program = interpret(text, max_loop_iterations=FUZZ_LOOP_BOUND)
    except ContourfeedError as error:
        return f"(nc) {type(error).__name__}"
    return stages.check_path(program, text.count("\n") + 1, (0.1, -0.2, 0.7))


def _machines() -> dict[str, object]:
    from contourfeed import load_machine

    return {name: load_machine(name) for name in stages.MACHINES}


def _pipeline_machines() -> list[object]:
    """The machine variants of the pipeline fuzz (limits and masses scaled), from temporary files."""
    import tempfile

    from contourfeed import load_machine

    folder = Path(tempfile.mkdtemp(prefix="fuzz-machines-"))
    machines = []
    for k, variant in enumerate(pipeline.VARIANTS):
        path = folder / f"variant{k}.toml"
        path.write_text(pipeline.variant_text(*variant))
        machines.append(load_machine(path))
    return machines


def targets() -> dict[str, tuple[float, st.SearchStrategy, Callable[..., str]]]:
    """name -> (share of the cases, strategy, check returning the outcome)."""
    machines = _machines()
    table: dict[str, tuple[float, st.SearchStrategy, Callable[..., str]]] = {
        "nc.tokens": (0.18, gen.token_programs(), interpret_checked),
        "nc.plausible": (0.15, gen.plausible_programs(), interpret_checked),
        "nc.contours": (0.10, gen.contour_programs(), interpret_checked),
        "path": (0.08, st.one_of(gen.contour_programs(), gen.plausible_programs()), _path_case),
        "dynamics": (0.10, stages.dynamics_inputs, lambda case: stages.check_dynamics(machines[case[0]], *case[1:])),
        "solver.structured": (0.10, stages.constraint_problems(structured=True),
                              lambda p: stages.check_solver(p, rows_must_hold=False)),
        "solver.unstructured": (0.07, stages.constraint_problems(structured=False),
                                lambda p: stages.check_solver(p, rows_must_hold=False)),
        "fit": (0.03, st.tuples(stages.feed_profiles(), st.booleans()), lambda case: stages.check_fit(*case)),
    }
    pipeline_machines = _pipeline_machines()
    table["pipeline"] = (0.04, st.tuples(gen.contour_programs(max_blocks=8, size_mm=60.0),
                                         st.integers(0, len(pipeline.VARIANTS) - 1), pipeline.offsets, pipeline.options),
                         lambda case: pipeline.check_optimize(case[0], pipeline_machines[case[1]], case[2], case[3]))
    if NCFILES.is_dir():
        examples = gen.example_programs(NCFILES)
        table["nc.mutated"] = (0.15, gen.mutated(examples), lambda case: interpret_checked(case[1], Path(case[0]).name))
    return table


def run_target(name: str, strategy: st.SearchStrategy, check: Callable[..., str], cases: int, base_seed: int,
               outcomes: collections.Counter, defects: dict[str, list[str]]) -> float:
    """Run ``cases`` cases of one target; returns the seconds taken."""

    @seed(base_seed + sum(map(ord, name)))
    @settings(max_examples=cases, derandomize=False, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def one(case: object) -> None:
        try:
            outcome = check(case)
        except AssertionError as error:
            outcome = f"DEFECT AssertionError: {str(error).splitlines()[0][:120] if str(error) else ''}"
        except Exception as error:  # noqa: BLE001 - counting what escapes is the point
            where = traceback.extract_tb(error.__traceback__)[-1]
            outcome = f"DEFECT {type(error).__name__} at {Path(where.filename).name}:{where.lineno}"
        if outcome in DEFECT_OUTCOMES:
            outcome = f"DEFECT {outcome}"
        outcomes[(name, outcome)] += 1
        if outcome.startswith("DEFECT") and len(defects.setdefault(f"{name}: {outcome}", [])) < 3:
            defects[f"{name}: {outcome}"].append(case)

    start = time.perf_counter()
    one()
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=100_000, help="total cases over all targets")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--targets", default="", help="comma-separated subset (default: all)")
    parser.add_argument("--out", type=Path, default=Path("fuzz_defects.txt"), help="inputs of the defects found")
    parser.add_argument("--list", action="store_true", help="list the targets and exit")
    args = parser.parse_args()
    table = targets()
    if args.list:
        for name, (share, _, _) in table.items():
            print(f"{name:22s} {share:5.0%}")
        return 0
    chosen = [t for t in args.targets.split(",") if t] or list(table)
    total_share = sum(table[name][0] for name in chosen)
    outcomes: collections.Counter = collections.Counter()
    defects: dict[str, list[str]] = {}
    seconds: dict[str, float] = {}
    for name in chosen:
        share, strategy, check = table[name]
        cases = max(1, round(args.cases * share / total_share))
        seconds[name] = run_target(name, strategy, check, cases, args.seed, outcomes, defects)
        done = sum(n for (t, _), n in outcomes.items() if t == name)
        print(f"{name:22s} {done:7d} cases {seconds[name]:8.1f} s", flush=True)

    print("\ncases, outcomes by class (errors of the hierarchy by class; DEFECT = anything else)")
    for name in chosen:
        rows = {o: n for (t, o), n in outcomes.items() if t == name}
        print(f"{name} ({sum(rows.values())} cases, {seconds[name]:.0f} s)")
        for outcome, n in sorted(rows.items(), key=lambda item: -item[1]):
            print(f"    {n:7d}  {outcome}")
    total = sum(outcomes.values())
    n_defects = sum(n for (_, o), n in outcomes.items() if o.startswith("DEFECT"))
    print(f"\ntotal: {total} cases in {sum(seconds.values()):.0f} s; {n_defects} defect cases, "
          f"{len(defects)} defect signatures")
    np.set_printoptions(precision=17, threshold=100_000)
    with args.out.open("w") as stream:
        for signature, examples in defects.items():
            stream.write(f"== {signature}\n")
            for example in examples:
                stream.write(repr(example) + "\n")
    with args.out.with_suffix(".pkl").open("wb") as stream:  # exact inputs, to replay a defect
        pickle.dump(defects, stream)
    if defects:
        print(f"inputs of the defects: {args.out} (exact: {args.out.with_suffix('.pkl')})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
