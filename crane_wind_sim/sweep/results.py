"""Where a sweep keeps its results: an append-only journal of finished runs and the table made from it.

A sweep's directory holds:
    sweep.json    the spec's canonical form and digest: a resumed sweep must have the same
    runs.jsonl    the journal: one JSON line per finished run (ok or failed), appended and flushed as
                  each run ends, in the order they end; the last line for a run counts. A line cut
                  short by a kill is dropped (and cut off the file) when the journal is read again.
    .lock         held (flock) while a sweep runs in the directory: a second one is refused
    results.csv   the table: one row a run, sorted by run index: run, point, replicate, seed, the
                  spec's parameters in its order, the metrics (metrics.METRICS), status, error.
Floats are written with repr (they read back exactly); a list value (load.size) as JSON.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import IO, Any

from ..errors import SweepError
from .metrics import metrics_of
from .runs import RunDef
from .simulate import RunResult
from .spec import SweepSpec

MANIFEST = 'sweep.json'
JOURNAL = 'runs.jsonl'
TABLE = 'results.csv'
LOCK = '.lock'
FORMAT = 1
"""Version of the directory's layout."""


def write_manifest(out: Path, spec: SweepSpec) -> None:
    """Write sweep.json (the spec's canonical form and digest) into out."""
    doc = {'format': FORMAT, 'name': spec.name, 'source': spec.source, 'digest': spec.digest,
           'total': spec.total, 'spec': spec.canonical()}
    _write_atomic(out / MANIFEST, json.dumps(doc, indent=1, sort_keys=True) + '\n')


def read_manifest_digest(out: Path) -> str | None:
    """Return the digest recorded in out/sweep.json, None if there is none.

    Raises:
        SweepError: The file is not a sweep manifest.
    """
    path = out / MANIFEST
    if not path.exists():
        return None
    try:
        doc = json.loads(path.read_text(encoding='utf-8'))
        return str(doc['digest'])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        msg = f'{path}: not a sweep manifest ({exc})'
        raise SweepError(msg) from None


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f'.{path.name}.partial')
    tmp.write_text(text, encoding='utf-8')
    os.replace(tmp, path)


class Journal:
    """The append-only journal of finished runs (runs.jsonl)."""

    def __init__(self, path: Path) -> None:
        """Use the journal at path (created on the first append)."""
        self.path = path
        self._file: IO[str] | None = None

    def read(self) -> dict[int, RunResult]:
        """Return the finished runs by index (the last line of a run wins); cut off a torn last line.

        Raises:
            SweepError: A line other than the last is not a journal record.
        """
        out: dict[int, RunResult] = {}
        if not self.path.exists():
            return out
        data = self.path.read_bytes()
        good = 0
        lines = data.split(b'\n')
        for n, line in enumerate(lines):
            last = n == len(lines) - 1
            if not line.strip():
                if not last:
                    good += len(line) + 1
                continue
            try:
                if last:  # no newline after it: written in part when the sweep was killed
                    msg = 'torn line'
                    raise ValueError(msg)
                rec = json.loads(line)
                result = RunResult(int(rec['run']), int(rec['seed']), str(rec['status']),
                                   rec.get('metrics'), str(rec.get('error', '')))
            except (ValueError, KeyError, TypeError) as exc:
                if last:
                    break
                msg = f'{self.path}: line {n + 1} is not a journal record ({exc})'
                raise SweepError(msg) from None
            out[result.number] = result
            good += len(line) + 1
        if good < len(data):
            with self.path.open('r+b') as f:
                f.truncate(good)
        return out

    def append(self, result: RunResult) -> None:
        """Append a finished run and flush it to the operating system."""
        if self._file is None:
            self._file = self.path.open('a', encoding='utf-8')
        rec: dict[str, Any] = {'run': result.number, 'seed': result.seed, 'status': result.status}
        if result.metrics is not None:
            rec['metrics'] = result.metrics
        if result.error:
            rec['error'] = result.error
        self._file.write(json.dumps(rec) + '\n')
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        if self._file is not None:
            self._file.close()
            self._file = None


def columns(spec: SweepSpec) -> list[str]:
    """Return the table's columns."""
    return ['run', 'point', 'replicate', 'seed', *(n for n, _ in spec.parameters),
            *(m.name for m in metrics_of(stability_in(spec))), 'status', 'error']


def stability_in(spec: SweepSpec) -> bool:
    """Tell whether stability.enabled is set in the sweep's base or swept (its table has the margin)."""
    return bool(spec.base.get('stability.enabled', False)) or any(n == 'stability.enabled' for n, _ in spec.parameters)


def _cell(value: Any) -> str:
    if value is None:
        return ''
    if isinstance(value, bool):
        return 'True' if value else 'False'
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return str(value)


def row(run: RunDef, result: RunResult) -> dict[str, Any]:
    """Return a run's row of the table, as values (not text)."""
    out: dict[str, Any] = {'run': run.number, 'point': run.point, 'replicate': run.replicate, 'seed': run.seed}
    out.update(run.values)
    for m in metrics_of(True):
        out[m.name] = None if result.metrics is None else result.metrics.get(m.name)
    out['status'] = result.status
    out['error'] = result.error
    return out


def table_text(spec: SweepSpec, rows: Iterable[Mapping[str, Any]]) -> str:
    """Return the table as CSV text, rows in the order given."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator='\n')
    cols = columns(spec)
    writer.writerow(cols)
    for r in rows:
        writer.writerow([_cell(r.get(c)) for c in cols])
    return buf.getvalue()


def write_table(path: Path, spec: SweepSpec, rows: Iterable[Mapping[str, Any]]) -> None:
    """Write the table to path (through a temporary file, so that it is never seen half written)."""
    _write_atomic(path, table_text(spec, rows))


def read_table(path: Path) -> list[dict[str, str]]:
    """Return the rows of a results table as text, by column.

    Raises:
        SweepError: The file cannot be read.
    """
    try:
        with path.open(encoding='utf-8', newline='') as f:
            return list(csv.DictReader(f))
    except OSError as exc:
        msg = f'{path}: cannot read: {exc.strerror or exc}'
        raise SweepError(msg) from None
