"""Run independent pieces of one computation on every core: forked worker processes.

A stage whose work splits into independent pieces (the feed fit's chunks of parts) gives
:func:`fork_map` a function of the piece's index. The workers are forked from the calling
process, so they start at once with everything it has built (the path, its dynamics, compiled
kernels) and only the indices and the results cross between processes. The result of each
piece is the same as in the calling process: the same code runs on the same data, and the
caller makes each piece a function of its index alone (no state carried from piece to piece).

Forking needs a platform that forks (Linux, macOS) and a process allowed to have children
(not a daemon, such as a Dask worker under its nanny) outside an :func:`in_process` block (a
batch's job: the batch itself uses the cores, and a forked child would hold the worker's
connections open); otherwise, or with one job, the pieces run here one after the other. A
worker that fails, or dies, hands its pieces back: they run here, where a genuine error is
raised as the caller's own. A worker ends with the process that forked it (Linux), so a
caller killed in the middle leaves none behind.

:func:`start` runs one function in a forked worker while the caller goes on with other work
(verification reads the output's comments while it interprets the program), with the same
rules: no worker where forking is not possible, a failed worker's function run again here.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Generic, TypeVar

T = TypeVar("T")

#: The function of the current :func:`fork_map` (the forked workers inherit it).
_TASK: Callable[[int], object] | None = None

#: Depth of the :func:`in_process` blocks being run.
_IN_PROCESS = 0


class _Failed:
    """A piece that raised in a worker (it runs again in the caller, which raises there)."""


def available_cores() -> int:
    """The CPUs this process may run on (its affinity where the platform tells it)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def can_fork() -> bool:
    """True where :func:`fork_map` can use worker processes here."""
    return (_IN_PROCESS == 0 and "fork" in multiprocessing.get_all_start_methods()
            and not multiprocessing.current_process().daemon)


@contextmanager
def in_process() -> Iterator[None]:
    """Every :func:`fork_map` inside the block runs its pieces here (a batch's jobs: one
    program per worker process, each on its own core)."""
    global _IN_PROCESS
    _IN_PROCESS += 1
    try:
        yield
    finally:
        _IN_PROCESS -= 1


def _end_with(parent: int) -> None:
    """Initializer of a forked worker: the kernel ends it when its parent ends (Linux's
    PR_SET_PDEATHSIG), and it ends at once if the parent is gone already."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:
        os._exit(1)


def _call(index: int) -> tuple[int, object]:
    assert _TASK is not None
    try:
        return index, _TASK(index)
    except BaseException:  # noqa: BLE001 - the caller runs the piece again and raises its own error
        return index, _Failed()


def fork_map(function: Callable[[int], T], count: int, jobs: int) -> Iterator[tuple[int, T]]:
    """Yield ``(index, function(index))`` for every index in ``range(count)``.

    Parameters
    ----------
    function : callable
        ``function(index)``, a function of the index alone (see the module notes).
    count : int
        Number of pieces.
    jobs : int
        Worker processes (at most ``count``); 1 (or a process that cannot fork) runs the
        pieces here in order.

    Yields
    ------
    (int, result)
        In order of completion with workers, in index order without.
    """
    global _TASK
    jobs = min(int(jobs), int(count))
    if jobs <= 1 or not can_fork():
        for index in range(count):
            yield index, function(index)
        return
    previous, _TASK = _TASK, function
    pending: set[int] = set(range(count))
    try:
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("fork"),
                                   initializer=_end_with, initargs=(os.getpid(),))
    except (OSError, ValueError):
        pool = None
    try:
        if pool is not None:
            futures: set[Future[tuple[int, object]]] = {pool.submit(_call, index) for index in range(count)}
            try:
                while futures:
                    done, futures = wait(futures, return_when=FIRST_COMPLETED)
                    for future in done:
                        index, result = future.result()
                        if isinstance(result, _Failed):
                            continue
                        pending.discard(index)
                        yield index, result  # type: ignore[misc]
            except BrokenProcessPool:
                pass  # a worker died: what it had not returned runs here
        for index in sorted(pending):
            yield index, function(index)
    finally:
        _TASK = previous
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


class Deferred(Generic[T]):
    """``function()`` running in a forked worker while the caller goes on (:func:`start`)."""

    def __init__(self, function: Callable[[], T]) -> None:
        global _TASK
        self._function = function
        self._pool: ProcessPoolExecutor | None = None
        self._future: Future[tuple[int, object]] | None = None
        if not can_fork():
            return
        previous, _TASK = _TASK, lambda index: function()
        try:
            # the worker is forked inside submit (the fork start method launches its workers
            # at the first submit), so it inherits _TASK as set here
            self._pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork"),
                                             initializer=_end_with, initargs=(os.getpid(),))
            self._future = self._pool.submit(_call, 0)
        except (OSError, ValueError, RuntimeError):
            self._close()
        finally:
            _TASK = previous

    def _close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool, self._future = None, None

    def cancel(self) -> None:
        """The result is no longer wanted (the caller failed): the worker is left to end on its
        own, without waiting; nothing after :meth:`result`."""
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool, self._future = None, None

    def result(self) -> T:
        """The function's result: the worker's, or computed here (no worker, or the worker
        failed or died: a genuine error is raised here as the caller's own)."""
        future, value = self._future, None
        try:
            if future is not None:
                try:
                    _, value = future.result()
                except BrokenProcessPool:
                    value = _Failed()
        finally:
            self._close()
        if future is None or isinstance(value, _Failed):
            return self._function()
        return value  # type: ignore[return-value]


def start(function: Callable[[], T]) -> Deferred[T]:
    """Start ``function()`` in a forked worker (one core more for the caller's next steps);
    ``.result()`` waits for it. Where forking is not possible (see :func:`can_fork`) the
    function runs at ``.result()``, here."""
    return Deferred(function)
