"""contourfeed: time-optimal contour feed for machine tools with nonlinear dynamics.

The pipeline, one package per stage (see ``docs/architecture.md``)::

    NC text -nc-> Program -path-> Path (corners, grid) -machines + dynamics-> terms
            -planning (rows, topp.solve)-> FeedProfile -output (fit, writer)-> NC program
            -execution (interpolator, verify)-> utilisation -comparison, report->

The entry points of the library are importable from here; each is loaded on first use, so that
``import contourfeed`` stays cheap (the NC front end does not pull in the solver or matplotlib).
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_ENTRY_POINTS = {
    "load_machine": "contourfeed.machines.definition",
    "interpret": "contourfeed.nc",
    "interpret_file": "contourfeed.nc",
    "build_path": "contourfeed.path",
    "optimize_program": "contourfeed.planning.optimize",
    "OptimizationResult": "contourfeed.planning.optimize",
    "emit_program": "contourfeed.output.emit",
    "optimize_and_emit": "contourfeed.output.emit",
    "verify_program": "contourfeed.execution.verify",
    "compare_program": "contourfeed.comparison",
    "solve": "contourfeed.topp",
}

__all__ = ["__version__", *_ENTRY_POINTS]


def __getattr__(name: str) -> Any:
    """Load an entry point on first use (PEP 562)."""
    module = _ENTRY_POINTS.get(name)
    if module is None:
        raise AttributeError(f"module 'contourfeed' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_ENTRY_POINTS))
