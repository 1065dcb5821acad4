"""Plot of a solver result, :class:`~contourfeed.topp.result.FeedProfile`: sd(s) with its step-1 curves."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from contourfeed.topp.result import FeedProfile


def _segments(s: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-interval end values (N, 2) as a polyline with breaks kept (jumps at joins)."""
    x = np.stack([s[:-1], s[1:]], axis=1).ravel()
    return x, ends.ravel()


def plot_profile(profile: FeedProfile, ax: Axes | None = None, **kwargs: Any) -> Axes:
    """Path speed sd(s), the boundary feed and the maximum-velocity curve.

    Parameters
    ----------
    profile : FeedProfile
    ax : matplotlib Axes, optional
        Drawn into a new figure when omitted.
    **kwargs
        Passed to the plot of sd(s).
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    finite = lambda y: np.where(np.isfinite(y), y, np.nan)  # noqa: E731
    x, y = _segments(profile.s, profile.max_velocity)
    ax.plot(x, finite(y), color="0.6", lw=0.8, label="maximum-velocity curve")
    x, y = _segments(profile.s, profile.boundary_feed)
    ax.plot(x, finite(y), color="C1", lw=0.8, ls="--", label="boundary feed (sdd = 0)")
    ax.plot(profile.s, profile.sd, color="C0", label="optimal feed", **kwargs)
    if profile.location is not None:
        ax.axvline(profile.location.s, color="C3", lw=0.8, label=f"infeasible: {profile.location.row}")
    ax.set_xlabel("s [m]")
    ax.set_ylabel("sd [m/s]")
    ax.set_title(f"{profile.status}, duration {profile.duration:.6g} s")
    ax.legend(loc="best", fontsize="small")
    return ax
