"""The path reduction: actuator terms along a path (the paper's eq. 5-6).

:func:`path_dynamics` reduces the inverse dynamics at samples of the path geometry to
tau = m sdd + b sd^2 + c sd + g + friction per actuator; :func:`interval_terms` evaluates the
terms at both ends of every grid interval with that interval's own segment (one-sided at joins).
"""

from contourfeed.dynamics.intervals import IntervalTerms, evaluate_points, interval_terms
from contourfeed.dynamics.reduction import JACOBIAN_CONDITION_LIMIT, PathDynamics, SampleContext, path_dynamics

__all__ = [
    "JACOBIAN_CONDITION_LIMIT",
    "IntervalTerms",
    "PathDynamics",
    "SampleContext",
    "evaluate_points",
    "interval_terms",
    "path_dynamics",
]
