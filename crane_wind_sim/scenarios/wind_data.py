"""Recorded anemometer data: Campbell Scientific TOA5 files."""

from __future__ import annotations

import csv
import math
from datetime import datetime
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputError


class WindRecord(NamedTuple):
    """A three-axis anemometer record."""

    time: np.ndarray
    """Seconds from the first sample."""
    velocity: np.ndarray
    """(n, 3) air velocity in the sonic head's axes (x, y horizontal, z vertical), m/s."""
    good: np.ndarray
    """Samples the instrument flagged good (diagnostic word 0)."""
    start: datetime
    """Local time of the first sample."""

    @property
    def horizontal_speed(self) -> np.ndarray:
        """Return |(Ux, Uy)|, m/s."""
        return np.hypot(self.velocity[:, 0], self.velocity[:, 1])


def read_toa5(path: str | Path) -> WindRecord:
    """Read a TOA5 file with columns TIMESTAMP, Ux, Uy, Uz (and diag_csat if present).

    Raises:
        InputError: The file is missing, not TOA5, lacks a column or has a malformed row.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding='utf-8', errors='replace').splitlines()
    except OSError as exc:
        msg = f'{path}: cannot read: {exc.strerror or exc}'
        raise InputError(msg) from None
    rows = list(csv.reader(lines))
    if len(rows) < 5 or not rows[0] or rows[0][0] != 'TOA5':
        msg = f'{path}: not a TOA5 file (first field must be "TOA5")'
        raise InputError(msg)
    header = rows[1]
    try:
        cols = [header.index(c) for c in ('TIMESTAMP', 'Ux', 'Uy', 'Uz')]
    except ValueError:
        msg = f'{path}: TOA5 header lacks one of TIMESTAMP, Ux, Uy, Uz: {header!r}'
        raise InputError(msg) from None
    diag = header.index('diag_csat') if 'diag_csat' in header else None
    stamps, vel, good = [], [], []
    for n, row in enumerate(rows[4:], start=5):
        try:
            stamps.append(datetime.fromisoformat(row[cols[0]]))
            v = [float(row[c]) for c in cols[1:]]
            ok = diag is None or float(row[diag]) == 0.0
        except (ValueError, IndexError):
            msg = f'{path}: line {n}: malformed row {",".join(row)[:80]!r}'
            raise InputError(msg) from None
        good.append(ok and all(math.isfinite(x) for x in v))
        vel.append(v)
    t0 = stamps[0]
    time = np.array([(s - t0).total_seconds() for s in stamps])
    if np.any(np.diff(time) <= 0.0):
        k = int(np.argmax(np.diff(time) <= 0.0))
        msg = f'{path}: line {k + 6}: timestamps do not increase'
        raise InputError(msg)
    return WindRecord(time, np.array(vel), np.array(good), t0)
