"""Many programs and many machine designs on Dask: ``batch`` and ``sweep``.

:func:`run_batch` optimises a library of NC programs on one machine; :func:`run_sweep` runs a
family of programs on every design of a Cartesian product of machine-definition values. Both
run on a Dask cluster (a local one of worker processes by default), resume where an earlier
run stopped, and write ``results.csv`` and a self-contained ``summary.html``.
"""

from contourfeed.batch.jobs import Options
from contourfeed.batch.run import BatchResult, run_batch, run_sweep

__all__ = ["BatchResult", "Options", "run_batch", "run_sweep"]
