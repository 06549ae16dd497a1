"""A sweep over the features that are off by default: a hook block, wind on the rope, a sea state, the outriggers.

A run drives core.Simulation (not core.batch), which takes them all, so a spec sets or sweeps
hook.mass, sling.length, rope.diameter, rope.drag_coefficient, base.* and stability.* like any
node parameter.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import pytest

from crane_wind_sim.sweep import run_def, run_sweep, simulate_run
from crane_wind_sim.sweep.metrics import METRICS
from crane_wind_sim.sweep.results import columns

from .support import look_tick_by_tick, small, spec_of

SEA = {
    'base.heave.amplitude': 0.3, 'base.heave.period': 5.0, 'base.roll.amplitude': 0.02, 'base.roll.period': 7.0,
    'base.tilt': [0.0, 0.01],
}
"""A sea state and a tilt (core/base.py)."""


def _doc(**parameters: Any) -> dict[str, Any]:
    """Return a sweep of 4 s at 50 Hz, one slew move, a seeded turbulence, the rope's drag and these parameters."""
    return small(runs=1, duration=4.0, parameters={
        'wind.mean': 8.0, 'wind.turbulence': 'B', 'wind.seed': 5, 'rope.length': 4.0,
        'rope.diameter': 0.02, 'rope.drag_coefficient': 1.2, **parameters,
    })


FEATURES = _doc(**{'hook.mass': {'grid': [0.0, 60.0]}, 'sling.length': 1.5,
                   'stability.enabled': {'grid': [False, True]}, 'stability.boom.mass': 1600.0, **SEA})
"""2 x 2 runs: without and with a hook block, stability off and on (the fastest axis), all on a sea state."""


def test_a_sweep_with_a_hook_block_and_a_sea_state_runs_and_tables_the_margin(tmp_path: Path) -> None:
    """The 4 runs succeed; min_tipping_margin is in the table, filled where stability is on and empty elsewhere."""
    spec = spec_of(FEATURES)
    summary = run_sweep(spec, tmp_path, workers=1, plots=False)
    assert summary.ok == 4 and summary.failed == 0
    with (tmp_path / 'results.csv').open(newline='', encoding='utf-8') as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(columns(spec))
    assert [(r['hook.mass'], r['stability.enabled']) for r in rows] == [
        ('0.0', 'False'), ('0.0', 'True'), ('60.0', 'False'), ('60.0', 'True')]
    for r in rows:
        assert r['status'] == 'ok', r['error']
        if r['stability.enabled'] == 'True':
            assert 1.0 < float(r['min_tipping_margin']) < math.inf  # a stable crane: a finite margin over 1
        else:
            assert r['min_tipping_margin'] == ''


def test_the_features_change_the_motion_and_the_outriggers_do_not() -> None:
    """The hook block and the sea state change the metrics; stability.enabled adds its column and changes none."""
    spec = spec_of(FEATURES)
    runs = [simulate_run(spec, run_def(spec, i)) for i in range(4)]
    motion = [m.name for m in METRICS]
    for off, on in ((runs[0], runs[1]), (runs[2], runs[3])):
        assert 'min_tipping_margin' not in off and on['min_tipping_margin'] > 1.0
        assert [off[k] for k in motion] == [on[k] for k in motion]  # the reactions are a post-process
    assert runs[0]['max_tension_n'] != runs[2]['max_tension_n']  # the hook block weighs on the rope
    still = spec_of(_doc(**{'hook.mass': 60.0, 'sling.length': 1.5}))
    assert simulate_run(still, run_def(still, 0))['max_tension_n'] != runs[2]['max_tension_n']  # the sea state


def test_blocks_give_the_tick_by_tick_metrics_with_the_features(monkeypatch: pytest.MonkeyPatch) -> None:
    """With a hook block, a sea state and the outriggers, the run's planned blocks give a plain loop's metrics exactly."""
    from crane_wind_sim.sweep import simulate as module

    spec = spec_of(_doc(**{'hook.mass': 60.0, 'sling.length': 1.5, 'stability.enabled': True, **SEA}))
    run = run_def(spec, 0)
    fast = simulate_run(spec, run)
    monkeypatch.setattr(module, '_look', look_tick_by_tick)
    slow = simulate_run(spec, run)
    assert fast.keys() == slow.keys() and 'min_tipping_margin' in fast
    for key in fast:
        assert fast[key] == slow[key] or (math.isnan(fast[key]) and math.isnan(slow[key])), key
