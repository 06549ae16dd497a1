"""The smallest tipping margin of a run, in the sweep table only with stability.enabled."""

from __future__ import annotations

import numpy as np

from crane_wind_sim import config
from crane_wind_sim.core import Simulation
from crane_wind_sim.core.snapshot import records
from crane_wind_sim.sweep import run_def, simulate_run
from crane_wind_sim.sweep.results import columns

from .support import small, spec_of

ON = {'scenario': 'paper-crane-cycle', 'set': {'rate_hz': 50.0, 'stability.enabled': True}}


def test_column_only_when_enabled() -> None:
    """The table has min_tipping_margin after the other metrics with stability on, and not without."""
    assert 'min_tipping_margin' not in columns(spec_of(small()))
    cols = columns(spec_of(small(base=ON)))
    assert cols[cols.index('min_tipping_margin') - 1] == 'max_utilisation_radius_m'
    assert 'min_tipping_margin' not in simulate_run(spec_of(small()), run_def(spec_of(small()), 0))


def test_smallest_margin_of_a_calm_run_is_that_of_the_pose() -> None:
    """In calm air with no moves the load hangs still: the margin stays that of the first record."""
    spec = spec_of(small(base=ON, cycle=[], parameters={'wind.mean': 0.0, 'rope.length': 3.0}))
    m = simulate_run(spec, run_def(spec, 0))
    values = config.resolve(overrides=('stability.enabled:=true', 'rate_hz:=50.0'))
    row = Simulation(config.to_sim_params(values)).snapshot_row()
    np.testing.assert_allclose(m['min_tipping_margin'], float(records(row)['tipping_margin']), rtol=1e-9)
