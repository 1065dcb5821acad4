"""Machine designs of a sweep: dotted keys of a TOML definition varied over lists of values.

``--vary geometry.strut_length=1.1,1.2,1.3`` (a list) or ``--vary actuators.force_limit=1200:1800:4``
(``start:stop:count``, evenly spaced, both ends included). The designs are the Cartesian product
of all varied keys; each is written as a complete definition file ``DIR/designs/dNN.toml``
(usable with ``--machine``) and loaded; an invalid design is kept, with its error, so its rows
say why.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from contourfeed.machines.definition import load_machine
from contourfeed.batch import pipeline
from contourfeed.batch.jobs import Design
from contourfeed.errors import ConfigurationError, ContourfeedError
from contourfeed.files import write_text


def parse_vary(text: str) -> tuple[str, tuple[float, ...]]:
    """``KEY=v1,v2,...`` or ``KEY=start:stop:count`` -> (key, values).

    Raises
    ------
    ConfigurationError
        Naming the option and what is wrong.
    """
    key, sep, spec = text.partition("=")
    key = key.strip()
    if not sep or not key or not spec.strip():
        raise ConfigurationError(f"--vary {text!r}: expected KEY=LIST (e.g. geometry.strut_length=1.1,1.2,1.3) "
                                 "or KEY=START:STOP:COUNT")
    try:
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if count < 1:
                raise ValueError
            values = tuple(float(v) for v in np.linspace(start, stop, count))
        else:
            values = tuple(float(v) for v in spec.split(","))
    except ValueError:
        raise ConfigurationError(f"--vary {text!r}: the values must be numbers, a list a,b,c or a range "
                                 "START:STOP:COUNT with COUNT >= 1") from None
    if not all(math.isfinite(v) for v in values):
        raise ConfigurationError(f"--vary {text!r}: the values must be finite")
    return key, values


def _set(document: dict[str, Any], key: str, value: float, file: str) -> None:
    node: Any = document
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.get(part) if isinstance(node, dict) else None
        if not isinstance(node, dict):
            raise ConfigurationError(f"--vary {key}: {file} has no table {part!r}")
    old = node.get(parts[-1]) if isinstance(node, dict) else None
    if isinstance(old, bool) or not isinstance(old, (int, float)):
        what = "no such key" if old is None else f"not a number ({type(old).__name__})"
        raise ConfigurationError(f"--vary {key}: {what} in {file}; only numeric keys of the definition vary")
    node[parts[-1]] = value


def make_designs(machine: str, varied: list[tuple[str, tuple[float, ...]]], folder: Path) -> list[Design]:
    """The Cartesian product of the varied keys as designs, their files written into ``folder``."""
    file, text = pipeline.machine_text(machine)
    base = tomllib.loads(text)
    keys = [k for k, _ in varied]
    if len(set(keys)) != len(keys):
        raise ConfigurationError(f"--vary: a key is given twice ({', '.join(keys)})")
    for key in keys:
        _set(_copy(base), key, 0.0, file)  # every key exists and is a number, before any work
    folder.mkdir(parents=True, exist_ok=True)
    designs = []
    combos = list(itertools.product(*[values for _, values in varied]))
    width = max(2, len(str(len(combos) - 1)))
    for i, combo in enumerate(combos):
        name = f"d{i:0{width}d}"
        document = _copy(base)
        values = dict(zip(keys, combo))
        for key, value in values.items():
            _set(document, key, value, file)
        machine_table = document.setdefault("machine", {})
        machine_table["name"] = f"{machine_table.get('name', 'machine')} {name}"
        header = [f"# {name} of a sweep over {file}: " + ", ".join(f"{k} = {v:g}" for k, v in values.items())]
        body = "\n".join(header) + "\n" + dump_toml(document)
        path = folder / f"{name}.toml"
        write_text(path, body, force=True)
        try:
            loaded = load_machine(str(path))
            error = ""
        except ContourfeedError as failure:
            loaded, error = None, failure.format()
        designs.append(Design(name=name, machine=loaded, text=body, values=values, error=error))
    return designs


def _copy(document: Any) -> Any:
    if isinstance(document, dict):
        return {k: _copy(v) for k, v in document.items()}
    if isinstance(document, list):
        return [_copy(v) for v in document]
    return document


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{escaped}"'
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise ConfigurationError(f"cannot write {type(value).__name__} {value!r} to TOML")


def dump_toml(document: dict[str, Any], prefix: str = "") -> str:
    """A machine definition (tables of numbers, strings, booleans and arrays) as TOML text."""
    lines = [f"{key} = {_value(value)}" for key, value in document.items() if not isinstance(value, dict)]
    for key, value in document.items():
        if isinstance(value, dict):
            name = f"{prefix}{key}"
            lines += ["", f"[{name}]", dump_toml(value, name + ".").rstrip("\n")]
    return "\n".join(line for line in lines) + "\n"
