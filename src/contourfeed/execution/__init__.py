"""What a written feed means and how it runs: feed polynomials, the interpolator, verification.

:class:`~contourfeed.execution.feedpoly.PiecewiseFeed` (squared-feed polynomials per part) and its
NC notation :mod:`~contourfeed.execution.cfpoly` are the contract between a written program and
its execution; :func:`~contourfeed.execution.interpolator.execute` steps such a feed at the servo
period and :mod:`~contourfeed.execution.verify` measures every limit against the exact model.
"""
