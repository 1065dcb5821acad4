"""Sweep designs: --vary parsing, the definition files, bad keys named before any work."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from contourfeed import load_machine
from contourfeed.batch.designs import dump_toml, make_designs, parse_vary
from contourfeed.batch.pipeline import machine_text
from contourfeed.errors import ConfigurationError


def test_parse_vary() -> None:
    assert parse_vary("geometry.strut_length=1.1,1.2,1.3") == ("geometry.strut_length", (1.1, 1.2, 1.3))
    key, values = parse_vary("actuators.force_limit=1200:1800:4")
    assert key == "actuators.force_limit" and values == pytest.approx((1200, 1400, 1600, 1800), abs=1e-9)
    for bad in ("strut_length", "x=", "x=a,b", "x=1:2", "x=1:2:0", "x=1,inf"):
        with pytest.raises(ConfigurationError, match="--vary"):
            parse_vary(bad)


def test_dump_toml_round_trip() -> None:
    _, text = machine_text("hexaglide")
    document = tomllib.loads(text)
    assert tomllib.loads(dump_toml(document)) == document


def test_designs_are_complete_definitions(tmp_path: Path) -> None:
    designs = make_designs("hexaglide", [parse_vary("geometry.strut_length=1.1,1.3"),
                                         parse_vary("sliders.mass=15,25")], tmp_path)
    assert [d.name for d in designs] == ["d00", "d01", "d02", "d03"]
    assert designs[3].values == {"geometry.strut_length": 1.3, "sliders.mass": 25.0}
    for design in designs:
        assert not design.error
        data = tomllib.loads((tmp_path / f"{design.name}.toml").read_text())
        assert data["geometry"]["strut_length"] == design.values["geometry.strut_length"]
        assert data["sliders"]["mass"] == design.values["sliders.mass"]
    assert load_machine(str(tmp_path / "d03.toml")).name == "hexaglide d03"


def test_invalid_design_is_kept_with_its_error(tmp_path: Path) -> None:
    designs = make_designs("hexaglide", [parse_vary("actuators.force_limit=-5,1500")], tmp_path)
    assert designs[0].error and "force_limit" in designs[0].error and designs[0].machine is None
    assert not designs[1].error


@pytest.mark.parametrize("vary, message", [("geometry.nothing=1,2", "no such key"),
                                           ("machine.name=1,2", "not a number"),
                                           ("nosuch.table=1", "no table")])
def test_bad_keys(tmp_path: Path, vary: str, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message):
        make_designs("hexaglide", [parse_vary(vary)], tmp_path)
