"""A real Dask cluster on 127.0.0.1 (``dask scheduler`` and ``dask worker`` processes), stopped by
their process ids; helpers to run the CLI."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from tests.conftest import LINUXCNC_NCFILES, REPO

pytest.importorskip("distributed")

#: Small LinuxCNC examples that optimise on the Hexaglide once placed in its working volume.
EXAMPLES = ("skeleton.ngc", "hole-circle.ngc", "polar.ngc")


def env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(REPO / "src") + os.pathsep + str(REPO),
                DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED="False")


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "contourfeed", *args], capture_output=True, text=True,
                          env=env(), cwd=cwd, timeout=timeout, check=False)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def stop(process: subprocess.Popen) -> None:
    """Stop one process we started, by its id (SIGTERM, then SIGKILL)."""
    if process.poll() is None:
        os.kill(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.kill(process.pid, signal.SIGKILL)
            process.wait(timeout=15)


@dataclass
class Cluster:
    address: str
    scheduler: subprocess.Popen
    workers: list[subprocess.Popen] = field(default_factory=list)
    log: Path | None = None
    logs: list = field(default_factory=list)

    def add_worker(self) -> subprocess.Popen:
        log = open(self.log.parent / f"worker{len(self.workers)}.log", "w")  # noqa: SIM115
        self.logs.append(log)
        worker = subprocess.Popen([sys.executable, "-m", "dask", "worker", self.address,
                                   "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1", "--no-dashboard",
                                   "--memory-limit", "0"], env=env(), stdout=log, stderr=subprocess.STDOUT)
        self.workers.append(worker)
        return worker

    def wait_for_workers(self, n: int, timeout: float = 120) -> None:
        from distributed import Client

        with Client(self.address, timeout="30s") as client:
            client.wait_for_workers(n, timeout=timeout)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1."""
    folder = tmp_path_factory.mktemp("dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    log = folder / "scheduler.log"
    handle = open(log, "w")  # noqa: SIM115
    scheduler = subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1",
                                  "--port", str(port), "--no-dashboard"], env=env(),
                                 stdout=handle, stderr=subprocess.STDOUT)
    c = Cluster(address, scheduler, log=log, logs=[handle])
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.monotonic() > deadline or scheduler.poll() is not None:
                    raise RuntimeError(f"dask scheduler did not start: {log.read_text()}") from None
                time.sleep(0.2)
        c.add_worker()
        c.add_worker()
        c.wait_for_workers(2)
        yield c
    finally:
        for worker in c.workers:
            stop(worker)
        stop(scheduler)
        for handle in c.logs:
            handle.close()


@pytest.fixture(scope="module")
def examples(linuxcnc_ncfiles: Path) -> list[str]:
    return [str(LINUXCNC_NCFILES / name) for name in EXAMPLES]


@pytest.fixture(scope="session")
def faults(linuxcnc_ncfiles: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    folder = tmp_path_factory.mktemp("faults")
    bad = folder / "bad.ngc"
    bad.write_text("G21 G90\nG1 X10 F600\nG1 X[1 +] Y2\nM2\n")
    programs = [str(LINUXCNC_NCFILES / "skeleton.ngc"), str(bad), str(LINUXCNC_NCFILES / "b-index.ngc"),
                str(REPO / "examples" / "paper_path.ngc")]
    done = run_cli("batch", *programs, "--machine", "hexaglide", "--fit", "--workers", "2", "--out",
                   str(folder / "out"), "--methods", "conventional_tool")
    return folder / "out", done


VARY = ("geometry.strut_length=0.8,1.2,1.3", "actuators.force_limit=1200:1800:3")
SWEEP_PROGRAMS = ("skeleton.ngc", "hole-circle.ngc", "daisy.ngc", "spiral.ngc")


@pytest.fixture(scope="session")
def sweep(linuxcnc_ncfiles: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    out = tmp_path_factory.mktemp("sweep") / "out"
    programs = [str(LINUXCNC_NCFILES / n) for n in SWEEP_PROGRAMS] + [str(REPO / "examples" / "paper_path.ngc")]
    args = [a for v in VARY for a in ("--vary", v)]
    done = run_cli("sweep", "--machine", "hexaglide", *args, *programs, "--fit", "--workers", "2", "--out", str(out))
    return out, done
