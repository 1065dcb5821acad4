"""The whole-program problem: corner policy, placement, rows, chunked solve, block times.

:func:`~contourfeed.planning.optimize.optimize_program` takes an interpreted program (or a file)
and a machine to the time-optimal feed of the whole program (an ``OptimizationResult``).
"""
