"""``contourfeed machines``: the listing with key figures, one definition with units, errors."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from contourfeed.cli import main

REPO = Path(__file__).resolve().parents[2]


def test_listing_names_every_builtin_with_its_figures(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["machines"]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line for line in out.splitlines()[1:]}
    assert set(lines) == {"cartesian", "hexaglide", "hexapod"}
    # the Hexaglide's figures of its description: feed 90/298/121 m/min, accel 34/12.4/28 m/s^2
    assert "90/298/121" in lines["hexaglide"] and "33.7/12.4/28.2" in lines["hexaglide"]
    # the gantry: feed = 60 * speed limit; +X accel = (6000 - 150 N Coulomb) / 610 kg
    assert "30/30/24" in lines["cartesian"] and "9.6/" in lines["cartesian"]


def test_one_definition_with_units(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["machines", "hexaglide"]) == 0
    out = capsys.readouterr().out
    assert "geometry.strut_length = 1.2 [m]" in out
    assert "platform.inertia = [[2, 0, 0], [0, 2, 0], [0, 0, 1.2]] [kg m^2]" in out
    assert "friction.viscous = [40, 40, 40, 40, 40, 40] [N s/m]" in out


def test_bad_definition_is_one_line_naming_file_and_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('[machine]\nkind = "hexapod"\nname = 3\n')
    assert main(["machines", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"{bad}: machine.name: expected a string, got int 3"


def test_module_entry_point_lists_machines() -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    done = subprocess.run([sys.executable, "-m", "contourfeed", "machines"], capture_output=True, text=True,
                          env=env, check=False)
    assert done.returncode == 0, done.stderr
    assert "hexaglide" in done.stdout
