"""A few lines that sum a sweep's table up: percentiles of the metrics, how often each limit was passed."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

_ROWS = (
    ('max_deflection_rad', 'max deflection', 180.0 / math.pi, 'deg'),
    ('residual_swing_rad', 'residual swing', 180.0 / math.pi, 'deg'),
    ('max_tension_n', 'max tension', 1e-3, 'kN'),
    ('dynamic_factor', 'dynamic factor', 1.0, 'T/mg'),
    ('min_tension_n', 'min tension', 1e-3, 'kN'),
    ('max_gust_mps', 'max 3-s gust', 1.0, 'm/s'),
    ('max_utilisation_pct', 'load chart', 1.0, '% (max utilisation)'),
)
_LIMITS = (('time_above_10_s', '10 m/s'), ('time_above_17_s', '17 m/s'), ('time_above_20_s', '20 m/s'),
           ('time_above_en13000_s', 'EN 13000'))


def _column(rows: Sequence[Mapping[str, Any]], name: str) -> np.ndarray:
    a = np.asarray([r[name] for r in rows if r.get(name) is not None], dtype=np.float64)
    return a[np.isfinite(a)]


def summary_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Return the summary of a table's rows (as values): median, 95th percentile and maximum of each metric."""
    ok = [r for r in rows if r.get('status') == 'ok']
    lines = [f'{len(ok)} runs ok, {len(rows) - len(ok)} failed']
    if not ok:
        return lines
    lines.append(f'{"":16} {"median":>10} {"p95":>10} {"max":>10}')
    for name, label, k, unit in _ROWS:
        v = _column(ok, name) * k
        if v.size:
            p50, p95 = np.percentile(v, [50.0, 95.0])
            lines.append(f'{label:16} {p50:10.4g} {p95:10.4g} {v.max():10.4g}  {unit}')
    passed = []
    for name, label in _LIMITS:
        v = _column(ok, name)
        passed.append(f'{label} {100.0 * float(np.mean(v > 0.0)) if v.size else 0.0:.1f} %')
    lines.append('runs whose 3-s gust passed ' + ', '.join(passed))
    slack = sum(bool(r.get('slack')) for r in ok)
    lines.append(f'runs in which the rope went slack: {slack} ({100.0 * slack / len(ok):.1f} %)')
    return lines
