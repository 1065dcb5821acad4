"""The Fig. 2 and Fig. 3 commands reproduce the default Hexaglide's figures (read from their CSV).

Reference figures: /work/shared/hexaglide.md ("What this default should reproduce"), the
independent implementation's values for the default Hexaglide at TCP (0, 0, -1) m.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from contourfeed import load_machine
from contourfeed.conventional import tool_limits

from tests.conftest import REPO


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    return subprocess.run([sys.executable, "-m", "contourfeed", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, check=False, timeout=300)


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with path.open() as handle:
        rows = list(csv.reader(handle))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(row[i]) if row[i] != "" else np.nan for row in body])
            for i, name in enumerate(header)}


@pytest.fixture(scope="module")
def accel_map(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, np.ndarray], str]:
    out = tmp_path_factory.mktemp("accel")
    done = run("accel-map", "--machine", "hexaglide", "--direction", "+y", "--plane", "yz", "--at", "0",
               "--out", str(out), cwd=out)
    assert done.returncode == 0, done.stderr
    assert (out / "accel_map_py_yz.png").stat().st_size > 10_000
    return read_csv(out / "accel_map_py_yz.csv"), done.stdout


@pytest.fixture(scope="module")
def polar_yz(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, np.ndarray], str]:
    out = tmp_path_factory.mktemp("polar")
    done = run("polar", "--machine", "hexaglide", "--at", "0,0,-1000", "--plane", "yz", "--out", str(out), cwd=out)
    assert done.returncode == 0, done.stderr
    assert (out / "polar_yz.png").stat().st_size > 10_000
    return read_csv(out / "polar_yz.csv"), done.stdout


def test_accel_map_centre_and_range(accel_map) -> None:
    data, stdout = accel_map
    centre = (data["y_mm"] == 0) & (data["z_mm"] == -1000)
    assert centre.sum() == 1
    assert data["acceleration_m_per_s2"][centre][0] == pytest.approx(12.4, rel=0.02)  # hexaglide.md: about 12.4
    values = data["acceleration_m_per_s2"]
    # Over the poses that can be held at rest: 0 (held, but no +y start keeps every limit) ...
    assert np.nanmin(values) == 0.0
    # ... to about 23 m/s^2: hexaglide.md, 22.98 at (Y, Z) = (-371, -743) mm (2 %) ...
    assert np.nanmax(values) == pytest.approx(22.98, rel=0.02)
    # ... and recorded on this 181 x 181 grid: 22.94 m/s^2 at (-430, -790) mm (continuous
    # maximum 22.976, tests/machines/test_hexaglide.py), 0.1 %.
    assert np.nanmax(values) == pytest.approx(22.9415, rel=1e-3)
    best = np.nanargmax(values)
    assert (data["y_mm"][best], data["z_mm"][best]) == (-430.0, -790.0)
    assert f"min {np.nanmin(values):.4g} m/s^2" in stdout and f"max {np.nanmax(values):.4g} m/s^2" in stdout


def test_accel_map_marks_poses_that_cannot_be_held_at_rest(accel_map) -> None:
    """Gravity alone beyond a force limit: held_at_rest 0 and no acceleration (not 0), checked
    by inverse dynamics; every held pose has an acceleration."""
    data, stdout = accel_map
    machine = load_machine("hexaglide")
    reachable = ~np.isnan(data["held_at_rest"])
    x = np.zeros((int(reachable.sum()), 6))
    x[:, 1], x[:, 2] = data["y_mm"][reachable] * 1e-3, data["z_mm"][reachable] * 1e-3
    zero = np.zeros_like(x)
    gravity = machine.inverse_dynamics(x, zero, zero, friction=False)
    holds = np.all(np.abs(gravity) <= machine.limits.force, axis=1)
    assert np.array_equal(data["held_at_rest"][reachable] == 1, holds)
    assert 1000 < (~holds).sum() < holds.sum() + (~holds).sum() - 1000  # both kinds are there
    assert np.all(np.isnan(data["acceleration_m_per_s2"][reachable][~holds]))
    assert np.all(np.isfinite(data["acceleration_m_per_s2"][reachable][holds]))
    assert f"{int((~holds).sum())} of them cannot be held at rest" in stdout


def test_accel_map_masks_unreachable_points(accel_map) -> None:
    data, _ = accel_map
    machine = load_machine("hexaglide")
    x = np.zeros((len(data["y_mm"]), 6))
    x[:, 1], x[:, 2] = data["y_mm"] * 1e-3, data["z_mm"] * 1e-3
    unreachable = ~machine.reachable(x).all(axis=1)
    assert unreachable.sum() > 1000
    assert np.all(np.isnan(data["acceleration_m_per_s2"][unreachable]))
    assert np.isnan(data["acceleration_m_per_s2"][(data["y_mm"] == 900) & (data["z_mm"] == -1000)][0])


def test_accel_map_values_are_the_force_limit(accel_map) -> None:
    """At sampled points, the CSV value is where a slider reaches its force limit: an independent
    check by inverse dynamics (friction on, qd -> 0+ along the motion) just below and above it."""
    data, _ = accel_map
    machine = load_machine("hexaglide")
    values = data["acceleration_m_per_s2"]
    rng = np.random.default_rng(7)
    rows = rng.choice(np.flatnonzero(values > 0.5), 60, replace=False)
    x = np.zeros((len(rows), 6))
    x[:, 1], x[:, 2] = data["y_mm"][rows] * 1e-3, data["z_mm"][rows] * 1e-3
    e = np.zeros_like(x)
    e[:, 1] = 1.0
    # Skip points where a slider's rate along +y vanishes to round-off (whether it breaks away
    # is then a matter of sign(1e-17)).
    rate = np.abs(np.einsum("nij,nj->ni", machine.jacobian(x), e))
    keep = ~np.any(rate < 1e-9, axis=1)
    x, e, rows = x[keep], e[keep], rows[keep]
    assert len(rows) >= 30
    tiny = 1e-9 * e  # a start of motion along +y: Coulomb friction takes the sign of the motion
    for factor, expect_within in ((1 - 1e-6, True), (1 + 1e-3, False)):
        tau = machine.inverse_dynamics(x, tiny, factor * values[rows, None] * e, friction=True)
        within = np.all(np.abs(tau) <= machine.limits.force * (1 + 1e-9), axis=1)
        assert np.all(within == expect_within)


def test_polar_feeds_at_the_centre(polar_yz, tmp_path: Path) -> None:
    data, stdout = polar_yz
    feed = dict(zip(data["angle_deg"], data["feed_m_per_min"]))
    assert feed[0.0] == pytest.approx(298.0, rel=0.02)
    assert feed[180.0] == pytest.approx(298.0, rel=0.02)
    assert feed[90.0] == pytest.approx(121.0, rel=0.02)
    assert feed[270.0] == pytest.approx(121.0, rel=0.02)
    done = run("polar", "--machine", "hexaglide", "--at", "0,0,-1000", "--plane", "xy", "--out", str(tmp_path),
               cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    xy = read_csv(tmp_path / "polar_xy.csv")
    assert dict(zip(xy["angle_deg"], xy["feed_m_per_min"]))[0.0] == pytest.approx(90.0, rel=0.02)


def test_polar_feed_is_a_speed_limit(polar_yz) -> None:
    """Every model feed puts one slider exactly at its speed limit (force does not bind at the centre)."""
    data, _ = polar_yz
    machine = load_machine("hexaglide")
    theta = np.radians(data["angle_deg"])
    e = np.zeros((len(theta), 6))
    e[:, 1], e[:, 2] = np.cos(theta), np.sin(theta)
    x = np.tile([0.0, 0.0, -1.0, 0.0, 0.0, 0.0], (len(theta), 1))
    qd = np.einsum("nij,nj->ni", machine.jacobian(x), e) * (data["feed_m_per_min"] / 60.0)[:, None]
    assert np.max(np.abs(qd), axis=1) == pytest.approx(np.full(len(theta), 1.5), rel=1e-5)


def test_polar_conventional_box_and_areas(polar_yz) -> None:
    data, stdout = polar_yz
    limits = tool_limits(load_machine("hexaglide"))
    conventional = dict(zip(data["angle_deg"], data["conventional_m_per_min"]))
    assert conventional[0.0] == pytest.approx(60 * limits.velocity[1], rel=1e-5)
    assert conventional[90.0] == pytest.approx(60 * limits.velocity[2], rel=1e-5)
    # The box is a rectangle: its polar area is 4 V_y V_z.
    step = np.radians(data["angle_deg"][1] - data["angle_deg"][0])
    conventional_area = 0.5 * np.sum(data["conventional_m_per_min"] ** 2) * step
    assert conventional_area == pytest.approx(4 * 3600 * limits.velocity[1] * limits.velocity[2], rel=1e-3)
    model_area = 0.5 * np.sum(data["feed_m_per_min"] ** 2) * step
    lines = {line.split()[0] + " " + line.split()[1]: line for line in stdout.splitlines() if "area" in line}
    assert float(lines["model area"].split()[2]) == pytest.approx(model_area, rel=1e-5)
    assert float(lines["conventional area"].split()[2]) == pytest.approx(conventional_area, rel=1e-5)
    ratio = float([line for line in stdout.splitlines() if line.startswith("ratio")][0].split()[1])
    assert ratio == pytest.approx(model_area / conventional_area, rel=1e-3)


@pytest.mark.parametrize(("args", "message"), [
    (("polar", "--at", "1,2"), "--at must be X,Y,Z in mm"),
    (("polar", "--at", "0,900,-1000"), "unreachable for actuator 'slider 1'"),
    (("accel-map", "--direction", "+q"), "direction must be an axis"),
    (("accel-map", "--u-range", "5,1"), "--u-range must be increasing"),
])
def test_bad_input_is_a_clear_error(args: tuple[str, ...], message: str, tmp_path: Path) -> None:
    done = run(*args, "--out", str(tmp_path), cwd=tmp_path)
    assert done.returncode == 2
    assert message in done.stderr
    assert "Traceback" not in done.stderr
