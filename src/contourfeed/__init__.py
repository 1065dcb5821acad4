"""contourfeed: time-optimal contour feed for machine tools with nonlinear dynamics.

The pipeline (see ``docs/architecture.md``)::

    NC text -nc-> Program -path-> Path -corners-> Path -grid-> s_k
            -machines + dynamics-> PathDynamics -constraints-> rows -solve-> FeedProfile
            -fit-> polynomials -emit-> NC program -verify-> utilisation -report->
"""

__version__ = "0.1.0"

from contourfeed.machines.definition import load_machine  # noqa: E402

__all__ = ["__version__", "load_machine"]
