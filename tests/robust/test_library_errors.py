"""Bad input to the library's public functions raises an error of the hierarchy that says what
is wrong (never a TypeError, IndexError or NaN from deep inside)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from contourfeed import load_machine
from contourfeed.dynamics.reduction import path_dynamics
from contourfeed.errors import ConfigurationError, ContourfeedError, FeedProfileError, MachineDefinitionError
from contourfeed.execution.interpolator import execute
from contourfeed.execution.feedpoly import PiecewiseFeed
from contourfeed.output.fit import fit_feed
from contourfeed.topp import BoundaryConditions, solve, tool_feed_rows
from tests.robust.checks import check_error

HEXAGLIDE = load_machine("hexaglide")
HOME = HEXAGLIDE.home_pose[None, :]
ZERO = np.zeros((1, 6))
NAN_POSE = np.where(np.arange(6) == 0, np.nan, HOME)
ONE_PART = np.array([[1.0, 0, 0, 0, 0, 0]])

CASES: list[tuple[str, Callable[[], object], type[ContourfeedError], str]] = [
    ("pose not finite", lambda: path_dynamics(HEXAGLIDE, NAN_POSE, ZERO, ZERO), ConfigurationError, "x is not finite at sample 0"),
    ("dx not finite", lambda: path_dynamics(HEXAGLIDE, HOME, np.full((1, 6), np.inf), ZERO), ConfigurationError, "dx is not finite"),
    ("pose shape", lambda: path_dynamics(HEXAGLIDE, HOME[:, :3], ZERO, ZERO), ConfigurationError, r"shape \(N, 6\)"),
    ("fit: v nan", lambda: fit_feed([0, 1, 2], [0, np.nan, 0]), FeedProfileError, r"non-finite grid value at index 1 \(s = 1.0, v = nan\)"),
    ("fit: s decreasing", lambda: fit_feed([0, 2, 1], [0, 1, 0]), FeedProfileError, r"s\[1\] = 2.0 m > s\[2\] = 1.0 m"),
    ("fit: lengths", lambda: fit_feed([0, 1, 2], [0, 1]), FeedProfileError, "equal length"),
    ("fit: block index", lambda: fit_feed([0, 1, 2], [0, 1, 0], blocks=[5]), FeedProfileError, "out of range"),
    ("solve: grid nan", lambda: solve([0, np.nan], tool_feed_rows([1.0])), ConfigurationError, "not finite"),
    ("solve: feed nan", lambda: solve([0, 1], tool_feed_rows([np.nan])), ConfigurationError, "must be positive"),
    ("solve: cap index", lambda: solve([0, 1], tool_feed_rows([1.0]), BoundaryConditions(sd_max={7: 1.0})), ConfigurationError, "outside 0..1"),
    ("execute: nan", lambda: execute(PiecewiseFeed(np.array([0.0, 1.0]), ONE_PART * np.nan)), FeedProfileError, "finite"),
    ("execute: zero feed", lambda: execute(PiecewiseFeed(np.array([0.0, 1.0]), ONE_PART * 0)), FeedProfileError, r"part 0 \[0.0, 1.0\] m"),
    ("execute: period", lambda: execute(PiecewiseFeed(np.array([0.0, 1.0]), ONE_PART), period=0), FeedProfileError, "servo period"),
    ("feed: breaks", lambda: PiecewiseFeed(np.array([1.0, 0.0]), ONE_PART), FeedProfileError, r"spans \[1.0, 0.0\] m"),
    ("machine: None", lambda: load_machine(None), ConfigurationError, "got NoneType None"),  # type: ignore[arg-type]
    ("machine: folder", lambda: load_machine("/"), MachineDefinitionError, "no such machine file"),
]


@pytest.mark.parametrize(("call", "kind", "message"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_raises_the_hierarchy(call: Callable[[], object], kind: type[ContourfeedError], message: str) -> None:
    with pytest.raises(kind, match=message) as caught:
        call()
    check_error(caught.value)
