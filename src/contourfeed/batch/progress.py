"""Progress over the jobs of a batch or sweep: done, failed and running counts.

On a terminal a tqdm bar on stderr; otherwise one line per finished job on stderr (CI logs).
"""

from __future__ import annotations

import sys
from typing import Any, TextIO


class Progress:
    """Counts of done, failed (infeasible or error), skipped (up to date) and running jobs.

    Parameters
    ----------
    total : int
        Jobs in the batch.
    unit : str
        ``"program"`` or ``"run"``.
    enabled : bool
        False: count silently.
    stream : file, optional
        Default stderr.
    """

    def __init__(self, total: int, unit: str = "program", enabled: bool = True, stream: TextIO | None = None) -> None:
        self.total = total
        self.done = self.failed = self.skipped = self.running = 0
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.bar: Any = None
        if enabled and self.stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc="contourfeed", unit=unit, file=self.stream)

    def counts(self) -> str:
        return (f"done {self.done}, failed {self.failed}, running {self.running}"
                + (f", up to date {self.skipped}" if self.skipped else ""))

    def finished(self, label: str, status: str, detail: str = "", cached: bool = False) -> None:
        """One job finished with ``status`` (ok, infeasible, error)."""
        self.done += 1
        self.skipped += cached
        self.failed += status != "ok"
        self.running = max(0, min(self.running, self.total - self.done))
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(self.counts())
        elif self.enabled:
            print(f"[{self.done}/{self.total}] {label}: {status}{' (up to date)' if cached else ''}"
                  f"{' ' + detail if detail else ''} ({self.counts()})", file=self.stream, flush=True)

    def set_running(self, running: int) -> None:
        self.running = running
        if self.bar is not None:
            self.bar.set_postfix_str(self.counts())

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
