"""The largest utilisation of a limit and its place: what the verification reports per limit."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Places of a third-order peak (``LimitPeak.place``): the analytic value inside a piece, or
#: a step (an acceleration or force jump, measured over ``contourfeed.execution.rates.STEP_TIME``)
#: at a boundary of two pieces where the path's x' and x'' are continuous (``piece``), where
#: they jump (``join``: a line meeting an arc, a corner), at a stop between two pieces
#: (``stop``), at the start or at the end of the path.
PLACES = ("inside", "piece", "join", "stop", "start", "end")


@dataclass(frozen=True)
class LimitPeak:
    """The largest utilisation of one limit and where it occurs.

    Attributes
    ----------
    value : float
        |value| / limit.
    line : int
        Line of the block.
    s : float
        Path parameter (m) along the verified path.
    t : float
        Time (s) of the step.
    actuator : str or None
        Actuator name (None for the tool feed; the axis X Y Z A B C for the tool jerk).
    place : str or None
        Third-order peaks only (None otherwise): one of :data:`PLACES`; every place but
        ``"inside"`` is a step.
    """

    value: float
    line: int
    s: float
    t: float
    actuator: str | None
    place: str | None = None

    @property
    def is_step(self) -> bool:
        """Whether the peak is a step (a jump at a piece boundary or at the path's ends)."""
        return self.place is not None and self.place != "inside"

    def to_json_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"value": self.value, "line": self.line, "s_m": self.s, "t_s": self.t,
                                  "actuator": self.actuator}
        if self.place is not None:
            out["place"] = self.place
        return out


def largest(values: NDArray[np.float64], names: tuple[str | None, ...], lines: NDArray[np.int64],
            s: NDArray[np.float64], t: NDArray[np.float64], place: str | None = None) -> LimitPeak:
    """The largest of ``values`` (N,) or (N, n) with its sample's line, s, t and column name.

    Parameters
    ----------
    values : ndarray (N,) or (N, n)
        Utilisations at N samples (of n actuators or axes).
    names : tuple of str or None
        Name of every column (``(None,)`` for a 1-D ``values``).
    lines, s, t : ndarray (N,)
        Source line, path parameter (m) and time (s) of every sample.
    place : str, optional
        ``LimitPeak.place``.
    """
    flat = int(np.argmax(values))
    if values.ndim == 1:
        k, a = flat, None
    else:
        k, j = np.unravel_index(flat, values.shape)
        a = names[int(j)]
    return LimitPeak(float(values.flat[flat]), int(lines[k]), float(s[k]), float(t[k]), a, place)
