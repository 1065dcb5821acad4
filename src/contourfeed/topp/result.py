"""The result of the feed optimisation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Location:
    """Where a problem is infeasible.

    Attributes
    ----------
    index : int
        Grid index k (0..N) or interval index, as the message says.
    s : float
        Path parameter s_k (m).
    row : str
        Name of the row (limit) or boundary condition responsible (``"sd_start"``,
        ``"sd_end"``, ``"sd_max"``).
    """

    index: int
    s: float
    row: str

    def __str__(self) -> str:
        return f"grid point {self.index} (s = {self.s:.6g} m), {self.row}"


@dataclass(frozen=True)
class FeedProfile:
    """Time-optimal feed along the path (scipy-style result).

    Attributes
    ----------
    s : ndarray, shape (N + 1,)
        Grid (m).
    sd : ndarray, shape (N + 1,)
        Path speed at the grid points (m/s); zeros when infeasible.
    sdd : ndarray, shape (N,)
        Path acceleration on every interval (m/s^2), constant per interval (its mean over the
        interval where the third-order solver times it as the jerk-limited start from rest,
        ``ThirdOrderInfo.jerk_start``).
    t : ndarray, shape (N + 1,)
        Time at the grid points (s), t[0] = 0.
    duration : float
        t[-1] (s); ``inf`` when infeasible.
    boundary_feed : ndarray, shape (N, 2)
        Step 1: the largest sd with sdd = 0 meeting every row, at both ends of every interval.
    max_velocity : ndarray, shape (N, 2)
        The maximum-velocity curve: the largest sd at which some sdd is admissible.
    controllable : ndarray, shape (N + 1,)
        Largest sd from which the end can still be reached (sqrt of max K_k); zeros past an
        infeasible point.
    active_index : ndarray of int, shape (N + 1,)
        Index into ``names`` of the tightest row at every grid point (-1: none within 1e-7).
    names : tuple of str
        The rows' names followed by ``"sd_start"``, ``"sd_end"``, ``"sd_max"``.
    status : str
        ``"optimal"`` (every row holds and the profile is certified the optimum of the
        discretised problem) or ``"infeasible"``; rarely ``"feasible"``: every row holds, but
        viscous rows not closed under componentwise max leave the optimality uncertified
        (``optimality_gap`` and the message give the bound on the time lost), or
        ``"failed"``: no profile that keeps every row was found (a defect; the location says
        where).
    message : str
        What happened, with the location when infeasible.
    location : Location or None
        Where the problem is infeasible.
    optimality_gap : float
        Upper bound on ``(duration - optimum) / duration``: 0 when ``"optimal"``, the proven
        bound when ``"feasible"`` (``inf`` if none could be proven), ``inf`` otherwise.
    certificate_s : float
        Seconds of the solve spent certifying (or improving and bounding) a profile with
        viscous rows (``solver._certify_viscous``); 0 without viscous rows. Part of the solve.
    """

    s: FloatArray
    sd: FloatArray
    sdd: FloatArray
    t: FloatArray
    duration: float
    boundary_feed: FloatArray
    max_velocity: FloatArray
    controllable: FloatArray
    active_index: NDArray[np.int64]
    names: tuple[str, ...]
    status: str
    message: str
    location: Location | None = None
    optimality_gap: float = 0.0
    certificate_s: float = 0.0

    @property
    def active(self) -> tuple[str, ...]:
        """Name of the tightest row (limit) at every grid point, ``""`` where none."""
        return tuple(self.names[i] if i >= 0 else "" for i in self.active_index)

    @property
    def success(self) -> bool:
        """True when a profile that meets every row is available ("optimal" or "feasible")."""
        return self.status in ("optimal", "feasible")

    @property
    def certified_optimal(self) -> bool:
        """True only when the profile is certified the optimum (status "optimal")."""
        return self.status == "optimal"
