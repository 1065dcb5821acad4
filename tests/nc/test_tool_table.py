"""Tool tables, parameter files and INI files: reading, errors with file:line:col, the CLI.

The values are checked against LinuxCNC's ``rs274`` (``-t``, ``-v``) in
tests/nc/test_nc_audit.py; here the readers themselves and the command line's error model
(exit status 2, one ``file:line:col: error:`` line, no traceback, no output file).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from contourfeed.cli import main
from contourfeed.errors import NCError
from contourfeed.nc import interpret
from contourfeed.nc.ini import parse_ini
from contourfeed.nc.tool_table import parse_tool_table, rs274_default_table
from contourfeed.nc.var_file import parse_parameter_file

TABLE = "T1 P1 Z0.5 D0.25 ;first\n; a comment line\n\nT2 P2 X0.1 Z1.0 D0.5 I10 J20 Q3\n"


def test_tool_table_in_inches_by_default() -> None:
    table = parse_tool_table(TABLE, "t.tbl")
    assert sorted(table.tools) == [1, 2]
    assert table.tools[1].length == pytest.approx(12.7)
    assert table.tools[1].diameter == pytest.approx(6.35)
    assert table.tools[1].comment == "first"
    assert table.tools[2].offset[0] == pytest.approx(2.54)
    assert table.tools[2].orientation == 3 and table.tools[2].front_angle == 10.0
    assert parse_tool_table(TABLE, "t.tbl", units="mm").tools[1].length == 0.5


def test_tool_table_copy_for_rs274_round_trips() -> None:
    table = parse_tool_table(TABLE, "t.tbl", units="mm")
    again = parse_tool_table(table.rs274_text(), "copy.tbl")  # inches
    for n in (1, 2):
        assert again.tools[n].offset == pytest.approx(table.tools[n].offset)
        assert again.tools[n].diameter == pytest.approx(table.tools[n].diameter)


def test_rs274_default_table() -> None:
    from contourfeed.nc.codes import RS274_DEFAULT_TOOLS_MM

    table = rs274_default_table()
    assert {n: e.length for n, e in table.tools.items()} == pytest.approx(RS274_DEFAULT_TOOLS_MM)


@pytest.mark.parametrize(("text", "where", "message"), [
    ("T1 P1 Z0.5\nT2 P2 Zx\n", (2, 7), "bad number in 'Zx'"),
    ("T1 P1 K3\n", (1, 7), "unknown word 'K3'"),
    ("P1 Z3\n", (1, 1), "tool line without a T word"),
    ("T1 P1\nT1 P2\n", (2, 1), "tool T1 listed twice (first on line 1)"),
    ("T1.5 P1\n", (1, 1), "T must be an integer"),
    ("T1 P1 Z1 Z2\n", (1, 10), "Z given twice"),
    ("T1 P1 D-1\n", (1, 7), "negative tool diameter"),
])
def test_tool_table_errors(text: str, where: tuple[int, int], message: str) -> None:
    with pytest.raises(NCError) as caught:
        parse_tool_table(text, "t.tbl")
    assert caught.value.location.line == where[0] and caught.value.location.col == where[1]
    assert message in caught.value.message


def test_parameter_file() -> None:
    params = parse_parameter_file("5161 1.0\n5220 2\n5221 0.5 ; comment\n5226 45\n", "p.var")
    values = params.program_values()
    assert values[5161] == pytest.approx(25.4) and values[5221] == pytest.approx(12.7)
    assert values[5220] == 2 and values[5226] == 45  # not lengths
    assert parse_parameter_file(params.rs274_text(), "copy.var").values == pytest.approx(params.values)


@pytest.mark.parametrize(("text", "where", "message"), [
    ("5221 1\n5220 2\n", (2, 1), "Parameter file out of order"),
    ("5221 x\n", (1, 6), "bad parameter value"),
    ("abc 1\n", (1, 1), "bad parameter number"),
    ("6000 1\n", (1, 1), "Parameter number out of range"),
    ("5221\n", (1, 1), "needs a number and a value"),
    ("  5221 1 2\n", (1, 10), "unexpected text"),
])
def test_parameter_file_errors(text: str, where: tuple[int, int], message: str) -> None:
    with pytest.raises(NCError) as caught:
        parse_parameter_file(text, "p.var")
    assert (caught.value.location.line, caught.value.location.col) == where
    assert message in caught.value.message


def test_parameters_set_the_coordinate_system_and_g92() -> None:
    params = parse_parameter_file("5210 1\n5211 1\n5220 2\n5241 2\n", "p.var")
    program = interpret("G0 X0\nG28\nM2\n", parameters=params)
    first, home = program.motions[0], program.motions[-1]
    assert first.end[0] == 0.0
    assert home.end[0] == pytest.approx(-(2 + 1) * 25.4)  # machine zero in G55 with G92


def test_ini() -> None:
    text = ("# a LinuxCNC configuration\n[EMCIO]\nTOOL_TABLE = tools.tbl\n[RS274NGC]\nPARAMETER_FILE = sim.var\n"
            "[TRAJ]\nLINEAR_UNITS = mm\n[AXIS_X]\nMAX_VELOCITY = 100\nMAX_ACCELERATION = 1000\nMAX_JERK = 5e4\n"
            "[AXIS_A]\nMAX_VELOCITY = 90\nMAX_ACCELERATION = 900\n")
    ini = parse_ini(text, "m.ini", Path("/cfg"))
    assert ini.linear_units == "mm"
    assert ini.tool_table == Path("/cfg/tools.tbl") and ini.parameter_file == Path("/cfg/sim.var")
    assert ini.axes.velocity[0] == pytest.approx(0.1) and ini.axes.acceleration[0] == pytest.approx(1.0)
    assert ini.axes.jerk[0] == pytest.approx(50.0)
    assert ini.axes.velocity[3] == pytest.approx(math.radians(90))
    assert math.isnan(ini.axes.velocity[1])


@pytest.mark.parametrize(("text", "where", "message"), [
    ("[TRAJ]\nLINEAR_UNITS = furlong\n", (2, 16), "LINEAR_UNITS 'furlong'"),
    ("[AXIS_X]\nMAX_VELOCITY = fast\n", (2, 16), "is not a number"),
    ("[AXIS_X]\nMAX_VELOCITY = -1\n", (2, 16), "must be positive"),
    ("KEY = 1\n", (1, 1), "before the first [SECTION]"),
    ("[EMCIO\n", (1, 1), "malformed section header"),
    ("[EMCIO]\njust words\n", (2, 1), "expected KEY = VALUE"),
])
def test_ini_errors(text: str, where: tuple[int, int], message: str) -> None:
    with pytest.raises(NCError) as caught:
        parse_ini(text, "m.ini")
    assert (caught.value.location.line, caught.value.location.col) == where
    assert message in caught.value.message


@pytest.fixture
def setup_files(tmp_path: Path) -> dict[str, Path]:
    files = {
        "prog": "G21 F100\nT2 M6 G43\nG1 X1 Z0\nM2\n",
        "tbl": "T1 P1 Z0.1\nT2 P2 Z0.2\n",
        "badtbl": "T1 P1 Z0.1\nT2 P2 Z0..2\n",
        "var": "5220 1\n5221 0.5\n",
        "badvar": "5221 0.5\n5220 1\n",
        "unknown": "G21 F100\nT7 M6\nG1 X1\nM2\n",
    }
    paths = {}
    for name, text in files.items():
        suffix = {"tbl": ".tbl", "badtbl": ".tbl", "var": ".var", "badvar": ".var"}.get(name, ".ngc")
        paths[name] = tmp_path / f"{name}{suffix}"
        paths[name].write_text(text)
    paths["ini"] = tmp_path / "m.ini"
    paths["ini"].write_text(f"[EMCIO]\nTOOL_TABLE = {paths['tbl'].name}\n[TRAJ]\nLINEAR_UNITS = mm\n")
    paths["badini"] = tmp_path / "bad.ini"
    paths["badini"].write_text("[TRAJ]\nLINEAR_UNITS = furlong\n")
    return paths


def test_parse_with_tool_table_and_ini(setup_files: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["parse", str(setup_files["prog"]), "--tool-table", str(setup_files["tbl"]), "--json"]) == 0
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert records[0]["tool_offset"][2] == pytest.approx(0.2 * 25.4)  # inches without an INI
    assert main(["parse", str(setup_files["prog"]), "--ini", str(setup_files["ini"]), "--json"]) == 0
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert records[0]["tool_offset"][2] == pytest.approx(0.2)  # the INI says mm
    assert main(["parse", str(setup_files["prog"]), "--parameters", str(setup_files["var"]), "--json"]) == 0
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert records[0]["start"][0] == pytest.approx(-0.5 * 25.4)  # machine zero in G54


BAD = [
    (["parse", "{prog}", "--tool-table", "{badtbl}"], "{badtbl}:2:7: error: bad number in 'Z0..2'"),
    (["parse", "{prog}", "--parameters", "{badvar}"], "{badvar}:2:1: error: Parameter file out of order"),
    (["parse", "{prog}", "--ini", "{badini}"], "{badini}:2:16: error: [TRAJ]LINEAR_UNITS 'furlong'"),
    (["parse", "{unknown}", "--tool-table", "{tbl}"], "{unknown}:2:1: error: Requested tool 7 not found in the tool table"),
    (["parse", "{prog}", "--tool-table", "missing.tbl"], "error: --tool-table 'missing.tbl': no such file"),
    (["optimize", "{prog}", "--tool-table", "{badtbl}", "-o", "{out}"], "{badtbl}:2:7: error: bad number"),
    (["compare", "{prog}", "--parameters", "{badvar}", "--report", "{out}"], "{badvar}:2:1: error: Parameter file"),
    (["verify", "{prog}", "--ini", "{badini}"], "{badini}:2:16: error: [TRAJ]LINEAR_UNITS"),
]


@pytest.mark.parametrize(("args", "expected"), BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_inputs_exit_2(args: list[str], expected: str, setup_files: dict[str, Path], tmp_path: Path,
                           capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    names = {k: str(v) for k, v in setup_files.items()} | {"out": str(tmp_path / "out.ngc")}
    status = main([a.format(**names) for a in args])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert lines[0].startswith(expected.format(**names)), lines[0]
    assert not (tmp_path / "out.ngc").exists()


def test_machine_definition_names_default_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from importlib import resources

    from contourfeed.cli.options import machine_nc_files

    (tmp_path / "tools.tbl").write_text("T1 P1 Z0.5\n")
    hexaglide = (resources.files("contourfeed.machines") / "data" / "hexaglide.toml").read_text()
    machine = tmp_path / "machine.toml"
    machine.write_text(hexaglide + '\n[nc]\ntool_table = "tools.tbl"\n')
    assert machine_nc_files(str(machine)) == {"tool_table": str(tmp_path / "tools.tbl")}
    assert machine_nc_files("hexaglide") == {}
    program = tmp_path / "p.ngc"
    program.write_text("G21 F100\nT1 M6 G43\nG1 X1\nM2\n")
    bad = tmp_path / "bad.toml"
    bad.write_text(hexaglide + '\n[nc]\ntool_tabel = "tools.tbl"\n')
    assert main(["verify", str(program), "--machine", str(bad)]) == 2
    assert "nc.tool_tabel: unknown key" in capsys.readouterr().err


def test_ini_axis_limits_become_the_conventional_tool_limits() -> None:
    from contourfeed.cli.options import ini_tool_limits

    ini = parse_ini("[TRAJ]\nLINEAR_UNITS = mm\n[AXIS_X]\nMAX_VELOCITY = 100\nMAX_ACCELERATION = 1000\n"
                    "[AXIS_Y]\nMAX_VELOCITY = 200\nMAX_ACCELERATION = 2000\n"
                    "[AXIS_Z]\nMAX_VELOCITY = 50\nMAX_ACCELERATION = 500\n", "m.ini")
    limits = ini_tool_limits(ini)
    assert limits.velocity == pytest.approx([0.1, 0.2, 0.05, 0, 0, 0])
    assert limits.acceleration == pytest.approx([1.0, 2.0, 0.5, 0, 0, 0])
    assert limits.axes == "XYZ" and limits.source == "INI file m.ini"
    assert ini_tool_limits(parse_ini("[AXIS_X]\nMAX_VELOCITY = 1\nMAX_ACCELERATION = 1\n", "x.ini")) is None


def test_without_a_table_every_tool_exists_and_g10_l1_sets_one() -> None:
    program = interpret("G10 L1 P3 Z1.5\nT3 M6 G43\nG0 X1\nG43 H7\nG0 X2\nM2\n")
    assert [m.tool_offset[2] for m in program.motions] == [1.5, 0.0]
