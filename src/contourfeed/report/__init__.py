"""Figures and reports: the only layer that draws (matplotlib) and renders HTML pages.

:mod:`~contourfeed.report.plots` and :mod:`~contourfeed.report.profile_plot` draw,
:mod:`~contourfeed.report.html` renders self-contained pages, :mod:`~contourfeed.report.comparison`
writes the comparison's figures and pages, and :func:`~contourfeed.report.demo.run_demo` runs the
paper's example end to end.
"""
