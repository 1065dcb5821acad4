"""The program a controller runs: the feed fit, the NC writers and the verified emission.

:mod:`~contourfeed.output.fit` fits the solver's optimum part by part with squared-feed
polynomials (a damped, constrained least-squares problem solved by :mod:`~contourfeed.output.qp`),
:mod:`~contourfeed.output.writer` writes them with the geometry as NC text, and
:func:`~contourfeed.output.emit.emit_program` saves a format only after its simulated execution
kept every limit (:mod:`contourfeed.execution`).
"""
