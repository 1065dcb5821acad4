"""The path reduction: actuator terms along a path (the paper's eq. 5-6).

:func:`contourfeed.dynamics.reduction.path_dynamics` reduces the inverse dynamics at samples of
the path geometry to tau = m sdd + b sd^2 + c sd + g + friction per actuator;
:func:`contourfeed.dynamics.intervals.interval_terms` evaluates the terms at both ends of every
grid interval with that interval's own segment (one-sided at joins). The package itself imports
nothing, so that a caller of the reduction alone does not load the path geometry.
"""
