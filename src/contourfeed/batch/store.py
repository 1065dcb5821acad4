"""The batch's folder: per-job reports (the resume key), outputs, and the results table.

Layout of ``DIR``: for every job ``NAME`` (the program's stem; a sweep adds its design,
``runs/DESIGN/NAME``) the output program(s) and ``NAME.json``, the report, whose ``batch``
entry holds the job's key and its row. Every file is written atomically (a temporary file
renamed in place), outputs first and the report last: a report with the right key therefore
means complete outputs, and a batch killed at any moment leaves only complete files. A re-run
skips a job whose report has the same key and whose outputs all exist.

``results.csv`` (and ``results.parquet`` when pyarrow is installed) hold one row per job.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

from contourfeed.batch import pipeline
from contourfeed.batch.jobs import BASE_COLUMNS, Job, Outcome
from contourfeed.files import write_bytes, write_text


def report_path(out: Path, job: Job) -> Path:
    """Where the job's report (and resume key) lives."""
    return _folder(out, job) / f"{job.name}.json"


def _folder(out: Path, job: Job) -> Path:
    return out / "runs" / job.design.name if job.design.name else out


def remove_stale_temporaries(out: Path) -> list[Path]:
    """Delete the hidden temporary files (``.NAME.*.tmp``) a killed batch left behind."""
    removed = []
    for folder in [out, out / "figures", *sorted((out / "runs").glob("*"))]:
        for path in folder.glob(".*.tmp"):
            if path.is_file():
                path.unlink()
                removed.append(path)
    return removed


def cached_row(out: Path, job: Job) -> dict[str, Any] | None:
    """The job's row from an earlier run with the same key and complete outputs, else None."""
    path = report_path(out, job)
    try:
        entry = json.loads(path.read_text())["batch"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if entry.get("key") != job.key:
        return None
    if not all((path.parent / name).is_file() for name in entry.get("files", [])):
        return None
    return dict(entry["row"])


def save(out: Path, job: Job, outcome: Outcome) -> None:
    """Write the outputs, then the report (both atomically); an uncacheable outcome (a bug, a
    task lost on the cluster) gets no key, so a re-run computes it again."""
    folder = _folder(out, job)
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in outcome.files.items():
        pipeline.check_writable(folder / name, inputs=(job.program,))
        write_bytes(folder / name, data, force=True)
    document = {"batch": {"key": job.key if outcome.cacheable else None, "program": job.program,
                          "design": job.design.name, "values": job.design.values,
                          "options": job.options.to_json_dict(), "files": sorted(outcome.files),
                          "row": _clean(outcome.row)}, **outcome.report}
    target = report_path(out, job)
    pipeline.check_writable(target, inputs=(job.program,))
    write_text(target, json.dumps(document, indent=1, default=_json_default) + "\n", force=True)


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def _clean(row: dict[str, Any]) -> dict[str, Any]:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}


def columns(rows: list[dict[str, Any]], keys: tuple[str, ...] = ()) -> list[str]:
    """The table's columns: program and design, the varied keys, the base columns, then the
    method columns in their first appearance's order."""
    head = ["program", "design", *keys]
    names = head + [c for c in BASE_COLUMNS if c not in head]
    for row in rows:
        names += [c for c in row if c not in names]
    return names


def write_results(out: Path, rows: list[dict[str, Any]], keys: tuple[str, ...] = ()) -> list[Path]:
    """``results.csv`` (and ``results.parquet`` if pyarrow is installed), atomically."""
    names = columns(rows, keys)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=names, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _csv_cell(row.get(k)) for k in names})
    written = [write_text(out / "results.csv", buffer.getvalue(), force=True)]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    table = pa.Table.from_pylist([{k: _clean(row).get(k) for k in names} for row in rows])
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    written.append(write_bytes(out / "results.parquet", sink.getvalue().to_pybytes(), force=True))
    return written


def _csv_cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return value


def read_results(path: Path) -> list[dict[str, Any]]:
    """``results.csv`` back as rows (numbers as float, empty cells as None)."""
    rows = []
    with open(path, newline="") as stream:
        for raw in csv.DictReader(stream):
            row: dict[str, Any] = {}
            for k, v in raw.items():
                if v == "":
                    row[k] = None
                    continue
                try:
                    row[k] = float(v) if k not in ("program", "design", "status", "verification", "error",
                                                   "warning") else v
                except ValueError:
                    row[k] = v
            rows.append(row)
    return rows
