"""Acceptance 2 (bad and unreachable programs are rows with their errors) and 4 (a 3 x 3 sweep of
Hexaglide designs over 5 programs: table, figures, the row of a design that cannot run a program);
the HTML summaries in headless Chromium (acceptance 5) are in test_summary_browser.py."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest

from tests.batch.conftest import run_cli

pytestmark = pytest.mark.slow

ERROR = re.compile(r"^\S+:\d+:\d+: error: .+")


def _read(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


def test_bad_and_unreachable_programs_are_rows(faults) -> None:
    out, done = faults
    assert done.returncode == 1, done.stderr  # not all succeeded
    assert "Traceback" not in done.stderr
    rows = {Path(r["program"]).name: r for r in _read(out / "results.csv")}
    assert set(rows) == {"skeleton.ngc", "bad.ngc", "b-index.ngc", "paper_path.ngc"}
    assert rows["bad.ngc"]["status"] == "error" and ERROR.match(rows["bad.ngc"]["error"]), rows["bad.ngc"]
    assert rows["bad.ngc"]["error"].startswith(f"{out.parent / 'bad.ngc'}:3:")
    assert rows["b-index.ngc"]["status"] == "error" and "unreachable" in rows["b-index.ngc"]["error"]
    assert ERROR.match(rows["b-index.ngc"]["error"])
    for name in ("skeleton.ngc", "paper_path.ngc"):
        row = rows[name]
        assert row["status"] == "ok" and row["verification"] == "ok", row
        assert float(row["speedup_conventional_tool"]) == pytest.approx(
            float(row["conventional_tool_s"]) / float(row["duration_s"]), rel=1e-12)
        assert (out / f"{Path(name).stem}_cf.ngc").is_file()
    assert "1 ok" not in done.stdout and "2 ok, 0 infeasible, 2 error" in done.stdout


def test_sweep_table_figures_and_unreachable_design(sweep) -> None:
    out, done = sweep
    assert done.returncode == 1, done.stderr  # the short-strut designs cannot run every program
    rows = _read(out / "results.csv")
    assert len(rows) == 9 * 5
    assert list(rows[0])[:4] == ["program", "design", "geometry.strut_length", "actuators.force_limit"]
    designs = {(float(r["geometry.strut_length"]), float(r["actuators.force_limit"])) for r in rows}
    assert designs == {(a, b) for a in (0.8, 1.2, 1.3) for b in (1200.0, 1500.0, 1800.0)}
    failed = [r for r in rows if r["status"] != "ok"]
    assert failed, "the 0.8 m struts reach less than the working volume"
    for r in failed:
        assert float(r["geometry.strut_length"]) == 0.8, r
        assert ERROR.match(r["error"]) and ("unreachable" in r["error"] or "singular" in r["error"]), r
    assert all(float(r["duration_s"]) > 0 for r in rows if r["status"] == "ok")
    # more force never makes a design slower on the same program (same geometry)
    ok = {(Path(r["program"]).name, float(r["geometry.strut_length"]), float(r["actuators.force_limit"])):
          float(r["duration_s"]) for r in rows if r["status"] == "ok"}
    for (name, length, force), t in ok.items():
        if (name, length, 1800.0) in ok and force < 1800.0:
            assert ok[(name, length, 1800.0)] <= t * (1 + 1e-6), (name, length, force)
    for name in ("cycle_time_geometry_strut_length.png", "cycle_time_actuators_force_limit.png", "heat_map.png"):
        assert (out / "figures" / name).stat().st_size > 10_000
    assert len(list((out / "designs").glob("d*.toml"))) == 9
    assert (out / "summary.html").is_file()
    # a design file is a complete definition: usable as --machine
    done = run_cli("machines", str(out / "designs" / "d04.toml"))
    assert done.returncode == 0, done.stderr
