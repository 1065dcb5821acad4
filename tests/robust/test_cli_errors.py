"""The command line's error model: an anticipated error is one line ``place: error: message``
on stderr with exit status 2; a bug is a short notice with exit status 3 (the traceback only
with --debug); a usage error is click's message with exit status 2."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

import contourfeed.nc
from contourfeed.cli import COMMANDS, main
from tests.conftest import REPO

PLACE = r"[^\n]+:\d+:\d+: error: [^\n]+"
BUG_NOTICE = "internal error (RuntimeError: injected failure). This is a bug"


def run_cli(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """``python -m contourfeed ARGS`` with this worktree's sources."""
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    return subprocess.run([sys.executable, "-m", "contourfeed", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, check=False, timeout=120)


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    made = {
        "syntax": "G21 F100\nG1 X[1+]\nM2\n",
        "unsupported": "G21 F100\nG33 X1 K1\nG1 X1\nM2\n",
        "no_end": "G21 F100\nG1 X1\n",
        "empty": "",
        "deep": "G21 F100\nG1 X" + "[" * 70 + "1" + "]" * 70 + "\nM2\n",
        "overflow": "G1 X[10**200*10**200] F1\nM2\n",
        "ok": "G21 F100\nG1 X1\nM2\n",
    }
    paths = {}
    for name, text in made.items():
        paths[name] = tmp_path / f"{name}.ngc"
        paths[name].write_text(text)
    paths["binary"] = tmp_path / "binary.ngc"
    paths["binary"].write_bytes(b"G1 X1 F1\nG1 X\xff\xfe2\nM2\n")
    paths["machine"] = tmp_path / "machine.toml"
    paths["machine"].write_text('[machine]\nkind = "hexaglide"\nname = 3\n')
    paths["badpoly"] = tmp_path / "badpoly.ngc"
    paths["badpoly"].write_text("G21 F100\nG1 X1 F100 (CFPOLY zz 0 0 0 0 0)\nM2\n")
    paths["far"] = tmp_path / "far.ngc"
    paths["far"].write_text("G21 G90 F1000\nG1 X10 Y0\nG1 X2000 Y10\nM2\n")
    paths["nonempty"] = tmp_path / "nonempty"
    paths["nonempty"].mkdir()
    (paths["nonempty"] / "keep.txt").write_text("keep\n")
    paths["figures"] = tmp_path / "figures"
    paths["figures"].mkdir()
    (paths["figures"] / "polar_yz.png").write_bytes(b"an earlier figure")
    paths["existing"] = tmp_path / "existing.json"
    paths["existing"].write_text("{}\n")
    hexaglide = (resources.files("contourfeed.machines") / "data" / "hexaglide.toml").read_text()
    paths["weak"] = tmp_path / "weak.toml"
    paths["weak"].write_text(hexaglide.replace("force_limit = 1500.0", "force_limit = 300.0", 1))
    return paths


ANTICIPATED = [
    (["parse", "{syntax}"], rf"{{syntax}}:2:8: error: bad number format"),
    (["parse", "{unsupported}"], rf"{{unsupported}}:2:1: error: G33 spindle-synchronised motion \(rs274 needs the spindle on, M3/M4\) is not supported by the built-in interpreter; use --frontend rs274"),
    (["parse", "{no_end}"], rf"{{no_end}}:2:1: error: File ended with no percent sign or program end"),
    (["parse", "{empty}"], rf"{{empty}}:1:1: error: empty program"),
    (["parse", "{binary}"], rf"{{binary}}:2:5: error: invalid UTF-8 byte 0xff"),
    (["parse", "{deep}"], rf"{{deep}}:2:\d+: error: Expression nested deeper than 64 levels"),
    (["parse", "{overflow}"], rf"{{overflow}}:1:5: error: Calculation resulted in 'infinity'"),
    (["parse", "missing.ngc"], r"error: PROGRAM 'missing.ngc': no such file"),
    (["machines", "{machine}"], r"{machine}: machine.name: expected a string, got int 3"),
    (["machines", "no-such-machine"], r"no-such-machine: \(file\): no such machine file, and not a built-in"),
    (["optimize", "{syntax}"], rf"{{syntax}}:2:8: error: bad number format"),
    (["batch", "missing.ngc", "--out", "o"], r"error: PROGRAM 'missing.ngc': no such file"),
    (["batch", "{empty}", "--out", "o"], rf"{{empty}}:1:1: error: empty program"),
    (["batch", "{ok}", "--fit", "--origin", "0,0,-1000", "--out", "o"], r"error: --fit and --origin exclude each other"),
    (["batch", "{ok}", "--methods", "magic", "--out", "o"], r"error: --methods 'magic': unknown magic"),
    (["sweep", "--vary", "x", "{ok}", "--out", "o"], r"error: --vary 'x': expected KEY=LIST"),
    (["sweep", "--vary", "geometry.nothing=1,2", "{ok}", "--out", "o"],
     r"error: --vary geometry.nothing: no such key in <built-in hexaglide>"),
    (["optimize", "{far}"], r"{far}:3:1: error: block 1, line 3, s = .* is unreachable for actuator 'slider \d'"),
    (["optimize", "{ok}", "--machine", "{weak}"], r"{ok}:2:1: error: no feasible feed: block 0 .* limit \S+"),
    (["optimize", "{ok}", "--machine", "{machine}"], r"{machine}: machine.name: expected a string"),
    (["optimize", "{ok}", "--grid-spacing", "-1"], r"error: --grid-spacing -1.0: must be positive"),
    (["optimize", "{ok}", "--origin", "1,2"], r"error: --origin '1,2': expected X,Y,Z in mm"),
    (["optimize", "{ok}", "--max-grid-points", "3"], r"error: grid: \d+ points .* exceed the bound of 3 \(max_grid_points, --max-grid-points\)"),
    (["optimize", "{ok}", "--report", "{existing}"], r"error: {existing}: file exists \(use --force to replace it\)"),
    (["optimize", "{ok}", "--report", "{ok}", "--force"], r"error: {ok}: refusing to overwrite the input file"),
    (["verify", "{ok}"], r"{ok}:2:1: error: motion block without a \(CFPOLY c0 .. c5\) comment \(block 0\)"),
    (["verify", "{badpoly}"], r"{badpoly}:2:20: error: CFPOLY coefficient 0 is not a number: 'zz'"),
    (["verify", "{ok}", "--period", "0"], r"error: --period 0.0: must be positive \(ms\)"),
    (["verify", "missing.ngc"], r"error: PROGRAM 'missing.ngc': no such file"),
    (["verify", "{empty}"], rf"{{empty}}:1:1: error: empty program"),
    (["compare", "{empty}"], rf"{{empty}}:1:1: error: empty program"),
    (["compare", "{syntax}"], rf"{{syntax}}:2:8: error: bad number format"),
    (["compare", "{ok}", "--machine", "{machine}"], r"{machine}: machine.name: expected a string"),
    (["compare", "{ok}", "--report", "{existing}"], r"error: {existing}: file exists \(use --force to replace it\)"),
    (["polar", "--machine", "hexaglide", "--at", "0,0"], r"error: --at must be X,Y,Z in mm \(three numbers\), got '0,0'"),
    (["polar", "--machine", "hexaglide", "--at", "0,0,5000"], r"error: hexaglide: pose 0 .* is unreachable for actuator 'slider 1'"),
    (["accel-map", "--machine", "hexaglide", "--direction", "+q"], r"error: direction must be an axis with a sign"),
    (["accel-map", "--machine", "no-such-machine"], r"no-such-machine: \(file\): no such machine file, and not a built-in"),
    (["polar", "--machine", "hexaglide", "--out", "{figures}"], r"error: {figures}/polar_yz.png: file exists \(use --force to replace it\)"),
    (["demo", "--out", "{nonempty}"], r"error: {nonempty}: folder exists and is not empty \(use --force to reuse it\)"),
    (["batch", "{ok}", "--out", "{nonempty}", "--workers", "0"], r"error: --workers 0: must be at least 1"),
    (["sweep", "--machine", "hexaglide", "--vary", "limits.force=abc", "{ok}", "--out", "{nonempty}"],
     r"error: --vary 'limits.force=abc': the values must be numbers, a list a,b,c or a range START:STOP:COUNT"),
]


def _fill(template: str, files: dict[str, Path]) -> str:
    return template.format(**{k: str(v) for k, v in files.items()})


@pytest.mark.parametrize(("args", "expected"), ANTICIPATED, ids=[" ".join(a) for a, _ in ANTICIPATED])
def test_anticipated_error_is_one_line_with_status_2(
    args: list[str], expected: str, files: dict[str, Path], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(files["ok"].parent)
    status = main([_fill(a, files) for a in args])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    pattern = _fill(expected, {k: Path(re.escape(str(v))) for k, v in files.items()})
    assert re.match(pattern, lines[0]), lines[0]
    assert "Traceback" not in captured.err


def test_every_file_error_has_a_place(files: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("syntax", "unsupported", "no_end", "empty", "binary", "deep", "overflow"):
        assert main(["parse", str(files[name])]) == 2
        assert re.fullmatch(PLACE + "\n", capsys.readouterr().err)


def test_subprocess_exit_status_and_stderr(files: dict[str, Path]) -> None:
    done = run_cli(["parse", str(files["syntax"])], files["ok"].parent)
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr == f"{files['syntax']}:2:8: error: bad number format (conversion failed) parsing ''\n"
    ok = run_cli(["parse", "--json", str(files["ok"])], files["ok"].parent)
    assert ok.returncode == 0 and ok.stderr == ""
    assert ok.stdout.count("\n") == 1 and '"feed": 100.0' in ok.stdout


def _inject(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("injected failure")

    monkeypatch.setattr(contourfeed.nc, "interpret_file", broken)


def test_internal_error_is_a_notice_with_status_3(
    files: dict[str, Path], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    _inject(monkeypatch)
    assert main(["parse", str(files["ok"])]) == 3
    captured = capsys.readouterr()
    assert BUG_NOTICE in captured.err
    assert "--debug" in captured.err
    assert "Traceback" not in captured.err
    assert len(captured.err.splitlines()) == 1


def test_debug_shows_the_traceback(
    files: dict[str, Path], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    _inject(monkeypatch)
    assert main(["--debug", "parse", str(files["ok"])]) == 3
    err = capsys.readouterr().err
    assert err.startswith("Traceback (most recent call last):")
    assert ", in broken\n" in err and "RuntimeError: injected failure\n" in err
    assert BUG_NOTICE in err.splitlines()[-1]


def test_internal_error_status_through_the_interpreter_entry(files: dict[str, Path]) -> None:
    """As ``python -m contourfeed`` ends: sys.exit(main()) gives the shell status 3."""
    code = (
        "import sys, contourfeed.nc as nc\n"
        "def broken(*a, **k): raise RuntimeError('injected failure')\n"
        "nc.interpret_file = broken\n"
        "from contourfeed.cli import main\n"
        f"sys.exit(main(['parse', {str(files['ok'])!r}]))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False, timeout=120)
    assert done.returncode == 3
    assert BUG_NOTICE in done.stderr and "Traceback" not in done.stderr


def test_keyboard_interrupt_is_status_130(
    files: dict[str, Path], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(contourfeed.nc, "interpret_file", interrupted)
    assert main(["parse", str(files["ok"])]) == 130
    assert capsys.readouterr().err == "interrupted\n"


def test_closed_output_pipe_is_status_141_without_a_notice(tmp_path: Path) -> None:
    """``contourfeed parse big.ngc | head -1``: the reader closes the pipe after one line; the
    listing stops quietly with the status of a command ended by SIGPIPE (128 + 13), not with
    the internal-error notice (status 3) it gave before."""
    program = tmp_path / "long.ngc"
    program.write_text("G21 G90 G1 F600\n" + "".join(f"X{i % 97}.5 Y{i % 89}.25\n" for i in range(20000)) + "M2\n")
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    with subprocess.Popen([sys.executable, "-m", "contourfeed", "parse", str(program)], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, env=env, cwd=tmp_path) as run:
        assert run.stdout is not None and run.stderr is not None
        assert run.stdout.readline().split()[:2] == [b"line", b"kind"]
        run.stdout.close()  # far more than a pipe's buffer is still to come
        status = run.wait(timeout=120)
        error = run.stderr.read()
    assert (status, error) == (141, b"")


USAGE = [
    (["frobnicate"], "No such command 'frobnicate'"),
    (["parse"], "Missing argument 'PROGRAM'"),
    (["parse", "--bogus", "x.ngc"], "No such option: --bogus|No such option '--bogus'"),
    (["parse", "--frontend", "gcc", "x.ngc"], "Invalid value for '--frontend': 'gcc' is not one of"),
    (["--no-such-flag"], "No such option: --no-such-flag|No such option '--no-such-flag'"),
]


@pytest.mark.parametrize(("args", "message"), USAGE, ids=[" ".join(a) for a, _ in USAGE])
def test_usage_error_has_status_2_and_says_what(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert "Usage: contourfeed" in err and "--help" in err
    assert "Traceback" not in err


def test_usage_error_through_the_interpreter_entry(tmp_path: Path) -> None:
    done = run_cli(["parse", "--frontend", "gcc", "x.ngc"], tmp_path)
    assert done.returncode == 2
    assert "Error: Invalid value for '--frontend'" in done.stderr


def test_a_folder_as_program_is_a_usage_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["parse", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_every_command_is_covered_by_an_anticipated_error() -> None:
    covered = {args[0] for args, _ in ANTICIPATED}
    assert set(COMMANDS) <= covered | set(EXTRA_COMMANDS), set(COMMANDS) - covered


#: Commands whose anticipated errors are tested in their own stage's test files.
EXTRA_COMMANDS: tuple[str, ...] = ()
