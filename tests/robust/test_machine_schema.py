"""Machine files against their schema: every class of defect is named with the file and the key,
through the library and through ``contourfeed machines FILE`` (one line, exit status 2)."""

from __future__ import annotations

import re
import tomllib
from importlib import resources
from pathlib import Path

import pytest

import contourfeed
from contourfeed.cli import main
from contourfeed.errors import MachineDefinitionError
from contourfeed.machines import builtin_names


def builtin_text(name: str) -> str:
    return (resources.files("contourfeed.machines") / "data" / f"{name}.toml").read_text()


def edit(text: str, section: str, key: str, value: str | None) -> str:
    """Replace (or with None delete) the one-line value of ``key`` in ``[section]``."""
    out, current, done = [], None, False
    for line in text.splitlines():
        header = re.match(r"\s*\[([^\]]+)\]", line)
        if header:
            current = header.group(1).strip()
        elif current == section and re.match(rf"\s*{re.escape(key)}\s*=", line) and not done:
            assert "[" not in line.split("=", 1)[1] or line.count("[") == line.count("]"), "multi-line value"
            done = True
            if value is not None:
                out.append(f"{key} = {value}")
            continue
        out.append(line)
    assert done, f"[{section}] {key} not in the file"
    return "\n".join(out) + "\n"


def add(text: str, section: str, line: str) -> str:
    """Insert ``line`` right after the ``[section]`` header."""
    return re.sub(rf"^\[{re.escape(section)}\][^\n]*\n", lambda m: m.group(0) + line + "\n", text, count=1, flags=re.M)


def has(name: str, section: str, key: str) -> bool:
    return key in tomllib.loads(builtin_text(name)).get(section, {})


def mass_key(name: str) -> tuple[str, str]:
    return ("stages", "x_mass") if name == "cartesian" else ("platform", "mass")


#: (class of defect, edit of the text, dotted key named, message pattern)
def defects(name: str) -> list[tuple[str, str, str, str]]:
    text = builtin_text(name)
    section, mass = mass_key(name)
    cases = [
        ("unknown key", add(text, "friction", "stiction = 3.0"), "friction.stiction", "unknown key"),
        ("unknown section", text + "\n[cooling]\npower = 1.0\n", "cooling.power", "unknown key"),
        ("missing key", edit(text, "friction", "coulomb", None), "friction.coulomb", "missing key"),
        ("missing section", re.sub(r"^\[home\][^\n]*\n[^\n]*\n", "", text, flags=re.M), "home.pose", "missing key"),
        ("wrong type: string", edit(text, section, mass, '"heavy"'), f"{section}.{mass}", "expected a number in kg"),
        ("wrong type: bool", edit(text, "environment", "gravity", "true"), "environment.gravity", "expected a number"),
        ("wrong type: table", edit(text, "actuators", "names", '"X"'), "actuators.names", "expected a list of"),
        ("wrong shape", edit(text, "home", "pose", "[0.0, 0.0]"), "home.pose", "expected a list of 6 numbers"),
        ("a unit in the value", edit(text, "environment", "gravity", '"9.81 m/s^2"'), "environment.gravity",
         r"expected a number in m/s\^2"),
        ("not finite: nan", edit(text, "friction", "viscous", "nan"), "friction.viscous", "must be a finite number"),
        ("not finite: inf", edit(text, "actuators", "force_limit", "inf"), "actuators.force_limit",
         "must be a finite number in N"),
        ("impossible: negative mass", edit(text, section, mass, "-1.0"), f"{section}.{mass}", "must be positive"),
        ("impossible: zero speed limit", edit(text, "actuators", "speed_limit", "0.0"), "actuators.speed_limit",
         "must be positive"),
        ("impossible: negative friction", edit(text, "friction", "coulomb", "-1.0"), "friction.coulomb",
         "must not be negative"),
        ("impossible: empty working volume", edit(text, "working_volume", "upper", "[-1.0, -1.0, -1.0]"),
         "working_volume.upper", "must exceed"),
        ("impossible: home out of reach", edit(text, "home", "pose", "[0.0, 0.0, -30.0, 0.0, 0.0, 0.0]"),
         "home.pose", "unreachable"),
    ]
    if name != "cartesian":
        cases += [
            ("impossible: inertia not positive", edit(text, "platform", "inertia",
                                                      "[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"),
             "platform.inertia", "positive semi-definite"),
            ("impossible: inertia triangle", edit(text, "platform", "inertia",
                                                  "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]"),
             "platform.inertia", "triangle inequality"),
        ]
    if has(name, "actuators", "travel_min"):
        cases.append(("impossible: travel", edit(text, "actuators", "travel_max", "-10.0"),
                      "actuators.travel_max", "must exceed"))
    return cases


CASES = [(name, *case) for name in ("hexaglide", "hexapod", "cartesian") for case in defects(name)]


def test_every_builtin_is_covered() -> None:
    assert {name for name, *_ in CASES} == set(builtin_names())


@pytest.mark.parametrize(("name", "defect", "text", "key", "message"), CASES,
                         ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_defect_is_named_with_file_and_key(tmp_path: Path, name: str, defect: str, text: str, key: str,
                                           message: str) -> None:
    path = tmp_path / f"{name}_bad.toml"
    path.write_text(text)
    with pytest.raises(MachineDefinitionError, match=message) as caught:
        contourfeed.load_machine(path)
    assert caught.value.file == str(path)
    assert caught.value.key == key, caught.value.format()
    assert caught.value.format() == f"{path}: {key}: {caught.value.message}"
    assert "\n" not in caught.value.format()


@pytest.mark.parametrize("name", ["hexaglide", "cartesian"])
def test_cli_names_file_and_key_in_one_line(tmp_path: Path, name: str, capsys: pytest.CaptureFixture[str]) -> None:
    section, mass = mass_key(name)
    path = tmp_path / "bad.toml"
    path.write_text(edit(builtin_text(name), section, mass, "nan"))
    assert main(["machines", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == f"{path}: {section}.{mass}: must be a finite number in kg, got nan\n"
