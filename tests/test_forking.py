"""`contourfeed.parallel.forking.fork_map`: pieces on forked workers, the same results as here;
a failing piece raises the caller's own error, a dead worker loses nothing, a daemon (a Dask
worker under its nanny) runs the pieces itself."""

from __future__ import annotations

import multiprocessing
import os

import numpy as np
import pytest

from contourfeed.parallel.forking import can_fork, fork_map

pytestmark = pytest.mark.skipif(not can_fork(), reason="the platform does not fork")

DATA = np.random.default_rng(0).normal(size=(40, 1000))  # inherited by the workers, not sent


def _piece(index: int) -> tuple[int, float]:
    return os.getpid(), float(np.sum(np.sin(DATA[index]) * DATA[index]))


def test_results_equal_the_serial_ones_and_come_from_workers() -> None:
    serial = dict(fork_map(_piece, 40, 1))
    parallel = dict(fork_map(_piece, 40, 2))
    assert sorted(parallel) == list(range(40))
    assert [parallel[i][1] for i in range(40)] == [serial[i][1] for i in range(40)]
    assert {serial[i][0] for i in range(40)} == {os.getpid()}
    workers = {parallel[i][0] for i in range(40)}
    assert os.getpid() not in workers and 1 <= len(workers) <= 2


def test_a_failing_piece_raises_the_callers_own_error() -> None:
    def piece(index: int) -> int:
        if index == 3:
            raise ValueError(f"piece {index}: bad input")
        return index

    with pytest.raises(ValueError, match="piece 3: bad input"):
        list(fork_map(piece, 6, 2))


def test_a_worker_that_dies_loses_nothing() -> None:
    parent = os.getpid()

    def piece(index: int) -> tuple[int, int]:
        if index == 2 and os.getpid() != parent:
            os._exit(9)  # killed in the middle of its piece
        return index, index * index

    got = dict(fork_map(piece, 8, 2))
    assert got == {i: (i, i * i) for i in range(8)}


def test_started_function_runs_in_a_worker_while_the_caller_goes_on(tmp_path) -> None:  # noqa: ANN001
    """``start(f).result()``: f's result from a forked worker, computed while the caller did
    its own work (the worker waits for the caller's mark before it returns)."""
    import time

    from contourfeed.parallel.forking import start

    mark = tmp_path / "caller-went-on"

    def function() -> tuple[int, float]:
        deadline = time.monotonic() + 60
        while not mark.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        return os.getpid(), float(np.sum(DATA))

    started = start(function)
    mark.write_text("x")  # the caller's own work
    pid, value = started.result()
    assert pid != os.getpid() and value == float(np.sum(DATA)) and mark.exists()


def test_started_function_that_fails_raises_the_callers_own_error() -> None:
    from contourfeed.parallel.forking import in_process, start

    def function() -> int:
        raise ValueError("bad input")

    with pytest.raises(ValueError, match="bad input"):
        start(function).result()
    with in_process():  # no worker: the function runs at result(), here
        assert start(os.getpid).result() == os.getpid()
    start(lambda: 1).cancel()  # nothing waits for an unwanted result


def _in_daemon(queue) -> None:  # noqa: ANN001
    queue.put({pid for _, (pid, _) in fork_map(_piece, 4, 2)} == {os.getpid()})


def test_a_daemon_process_runs_the_pieces_itself() -> None:
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    process = context.Process(target=_in_daemon, args=(queue,), daemon=True)
    process.start()
    try:
        assert queue.get(timeout=60) is True
    finally:
        process.join(timeout=60)


def test_in_process_blocks_run_the_pieces_here() -> None:
    from contourfeed.parallel.forking import in_process

    with in_process():
        assert not can_fork()
        assert {pid for _, (pid, _) in fork_map(_piece, 6, 2)} == {os.getpid()}
    assert can_fork()


def test_a_batch_job_fits_in_its_own_process(monkeypatch) -> None:  # noqa: ANN001
    """A batch's job never forks (the batch uses the cores; a forked child would keep a Dask
    worker's connections open after the worker is killed)."""
    from contourfeed.batch import jobs
    from contourfeed.parallel import forking

    seen: list[bool] = []

    def fake_run(job, limits, row):  # noqa: ANN001, ANN202
        seen.append(forking.can_fork())
        return row, {}, {}

    monkeypatch.setattr(jobs, "_run", fake_run)

    class _Design:
        name, values, error = "d", {}, None

    class _Job:
        program, design = "p.ngc", _Design()

    jobs.run_job(_Job())  # type: ignore[arg-type]
    assert seen == [False] and forking.can_fork()


_ORPHAN_SCRIPT = """
import os, sys, time
from contourfeed.parallel.forking import fork_map
def piece(i):
    # one write of a whole line (atomic on a pipe): print() writes the number and the newline
    # apart when stdout is unbuffered (PYTHONUNBUFFERED), and two workers interleaved them
    os.write(1, f"{os.getpid()}\\n".encode())
    time.sleep(120)
    return i
for _ in fork_map(piece, 2, 2):
    pass
"""


def test_workers_end_with_a_killed_caller(tmp_path) -> None:  # noqa: ANN001
    import signal
    import subprocess
    import sys
    import time

    def running(pid: int) -> bool:
        try:
            with open(f"/proc/{pid}/stat") as stat:
                return stat.read().split()[2] != "Z"
        except FileNotFoundError:
            return False

    with subprocess.Popen([sys.executable, "-c", _ORPHAN_SCRIPT], stdout=subprocess.PIPE, text=True) as caller:
        try:
            workers = [int(caller.stdout.readline()) for _ in range(2)]  # type: ignore[union-attr]
            assert all(running(pid) for pid in workers)
        finally:
            caller.send_signal(signal.SIGKILL)
            caller.wait(timeout=30)
    deadline = time.monotonic() + 30
    alive = workers
    while alive and time.monotonic() < deadline:
        alive = [pid for pid in alive if running(pid)]
        time.sleep(0.1)
    assert not alive, f"workers {alive} outlived their caller"
