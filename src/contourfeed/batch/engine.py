"""The Dask engine: a local cluster of worker processes, or any running Dask cluster by address.

:func:`connect` yields a :class:`distributed.Client`; :func:`run_jobs` estimates each job's
cost on the workers (the motions of its program), then submits every job, the costliest first
(so that the longest ones do not start last), with one task per design deriving its
conventional limits that the design's jobs depend on, and hands each outcome to a callback as
it completes. Dask reschedules the tasks of a worker that dies on
another worker; a task that still fails (its worker killed repeatedly) becomes an error row,
never a lost one.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from contourfeed.batch.jobs import Design, Job, Outcome, derive_limits, estimate_cost, run_job
from contourfeed.errors import ConfigurationError


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@contextmanager
def connect(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A Dask client: on the scheduler at ``scheduler`` (e.g. ``tcp://127.0.0.1:8786``), else on
    a new local cluster of ``workers`` single-threaded worker processes on 127.0.0.1 (default:
    one per core), closed on exit.

    Raises
    ------
    ConfigurationError
        When the scheduler cannot be reached or ``workers`` is not positive.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigurationError("batch and sweep need Dask: pip install 'contourfeed[batch]' "
                                 "(dask[distributed])") from None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as error:
            raise ConfigurationError(f"--scheduler {scheduler!r}: cannot connect ({error})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = default_workers() if workers is None else workers
    if n < 1:
        raise ConfigurationError(f"--workers {n}: must be at least 1")
    import dask

    # The workers' statistical profiler samples the running task's stack every 10 ms: it costs
    # a pure-Python pipeline up to half its speed, so it is off (see docs/batch.md).
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_ for its workers, which also switches off glibc's
    # dynamic mmap threshold: every large numpy array is then a fresh mmap with page faults.
    environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ", {}).items()
               if k != "MALLOC_TRIM_THRESHOLD_"}
    # Worker saturation 1.0: a worker holds only the task it runs, the rest wait in the
    # scheduler's queue in priority order, so a free worker always takes the costliest one
    # left (list scheduling, longest first) instead of a task assigned to it up front.
    with dask.config.set({"distributed.worker.profile.enabled": False,
                          "distributed.scheduler.worker-saturation": 1.0,
                          "distributed.nanny.pre-spawn-environ": environ}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def running_count(client: Any) -> int:
    """Tasks the workers are running now (at most one per worker thread)."""
    try:
        processing = client.processing()
        threads = client.nthreads()
    except Exception:  # noqa: BLE001 - a progress figure only
        return 0
    return sum(min(len(tasks), threads.get(worker, 1)) for worker, tasks in processing.items())


def run_jobs(client: Any, jobs: list[Job], done: Callable[[Job, Outcome], None],
             tick: Callable[[int], None] | None = None) -> None:
    """Run ``jobs`` on ``client``; ``done(job, outcome)`` is called in completion order.

    Parameters
    ----------
    client : distributed.Client
    jobs : list of Job
    done : callable
        Receives each job with its outcome (an error outcome if the task itself failed).
    tick : callable, optional
        Called with the number of running tasks after each completion.
    """
    from distributed import as_completed

    # The limits first: one worker derives them while the others estimate the costs.
    limits: dict[tuple[str, tuple[str, ...]], Any] = {}
    for job in jobs:
        slot = (job.design.name, job.options.methods)
        if job.options.methods and slot not in limits:
            limits[slot] = client.submit(derive_limits, job.design, job.options.methods, pure=False,
                                         key=f"limits-{job.design.name or 'machine'}-{job.key[:12]}",
                                         priority=10**9 + 1)
    costs = estimated_costs(client, jobs)
    futures = {}
    for job, cost in sorted(zip(jobs, costs), key=lambda pair: -pair[1]):
        dependency = limits.get((job.design.name, job.options.methods)) if job.options.methods else None
        # One key prefix for all jobs: Dask then treats them as one group of root tasks and
        # queues them on the scheduler by priority (the estimated cost) instead of assigning
        # each to a worker when it is submitted.
        future = client.submit(run_job, job, dependency, pure=False, key=f"job-{job.key}",
                               priority=cost, retries=1)
        futures[future] = job
    for future in as_completed(list(futures)):
        job = futures[future]
        try:
            outcome = future.result()
        except Exception as error:  # noqa: BLE001 - a lost task is a row, never a crash
            outcome = Outcome(row={"program": job.program, "design": job.design.name, **job.design.values,
                                   "status": "error",
                                   "error": f"{job.program}: error: the task failed on the cluster "
                                            f"({type(error).__name__}: {error})"},
                              report={}, files={}, cacheable=False)
        done(job, outcome)
        future.release()
        if tick is not None:
            tick(running_count(client))


def estimated_costs(client: Any, jobs: list[Job]) -> list[int]:
    """Each job's estimated cost (:func:`~contourfeed.batch.jobs.estimate_cost`), computed on the
    workers before the jobs are submitted, so that the costliest start first; 0 where an
    estimate failed (the job then runs last, and reports its own error)."""
    futures = client.map(estimate_cost, jobs, key=[f"estimate-{job.key}" for job in jobs], pure=False,
                         priority=10**9)
    costs = []
    for future in futures:
        try:
            costs.append(int(future.result()))
        except Exception:  # noqa: BLE001 - an estimate only orders the jobs
            costs.append(0)
        future.release()
    return costs


def run_serial(jobs: list[Job], done: Callable[[Job, Outcome], None]) -> None:
    """The same jobs one after the other in this process (the reference for tests and benchmarks)."""
    limits: dict[tuple[str, tuple[str, ...]], Any] = {}
    for job in jobs:
        dependency = None
        if job.options.methods:
            slot = (job.design.name, job.options.methods)
            if slot not in limits:
                limits[slot] = derive_limits(job.design, job.options.methods)
            dependency = limits[slot]
        done(job, run_job(job, dependency))


__all__ = ["Design", "connect", "default_workers", "run_jobs", "run_serial"]
