"""Sweeps: many runs of the simulator over grids and distributions of wind, load, rope and cycle.

`crane-wind-sim sweep SPEC.yaml` (cli.py) reads a spec (spec.py), defines its runs with their seeds
(runs.py), executes them here, on local processes or on a Dask cluster (backends.py, execute.py),
each driving the core directly (simulate.py) and keeping its metrics (metrics.py), and writes the
journal, the table (results.py), a summary (summary.py) and the plots (plots.py).
"""

from __future__ import annotations

from ..errors import SpecError, SweepError
from .execute import SweepSummary, run_sweep
from .metrics import METRICS
from .runs import RunDef, run_def, run_defs, run_seed
from .simulate import RunResult, execute_run, simulate_run
from .spec import SWEEP_PARAMETERS, SweepSpec, load_spec, parse_spec
from .summary import summary_lines

__all__ = [
    'METRICS',
    'SWEEP_PARAMETERS',
    'RunDef',
    'RunResult',
    'SpecError',
    'SweepError',
    'SweepSpec',
    'SweepSummary',
    'execute_run',
    'load_spec',
    'parse_spec',
    'run_def',
    'run_defs',
    'run_seed',
    'run_sweep',
    'simulate_run',
    'summary_lines',
]
