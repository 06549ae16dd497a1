"""offline.batches against offline.ticks: the same ticks, states and input order, exactly (docs/exactness.md)."""

from __future__ import annotations

import numpy as np

from crane_wind_sim import config
from crane_wind_sim.bag.simulate import read_inputs
from crane_wind_sim.core import Simulation
from crane_wind_sim.scenarios.builtin import SCENARIOS
from crane_wind_sim.scenarios.offline import InputMessage, batches, ticks


def test_batches_are_the_ticks_of_ticks() -> None:
    """paper-crane-cycle for 25 s in blocks of 700 ticks: states, the pull order and the warnings match."""
    scenario = SCENARIOS['paper-crane-cycle']
    values = config.resolve([scenario.param_path()], ['joints.slew.max_velocity:=0.15'])  # clamps: warnings
    inputs = read_inputs([scenario.inputs_path()])
    duration_ns = 25_000_000_000

    ref = Simulation(config.to_sim_params(values))
    states, warned, pulled = [], [], []

    def fed():
        for k, m in enumerate(inputs):
            pulled.append((ref.time_ns, k))
            yield m

    for _ in ticks(ref, fed(), duration_ns=duration_ns, on_warning=lambda t, w: warned.append((t, w))):
        states.append(ref.state)

    sim = Simulation(config.to_sim_params(values))
    got_warned, got_pulled = [], []
    index = {id(m): k for k, m in enumerate(inputs)}

    def on_pull(tick: int, m: InputMessage) -> None:
        got_pulled.append((tick * sim.params.integrator.dt_ns, index[id(m)]))

    blocks = list(batches(sim, inputs, duration_ns=duration_ns, block_ticks=700,
                          on_warning=lambda t, w: got_warned.append((t, w)), on_pull=on_pull))
    assert [b.rows.shape[0] for b in blocks] == [700, 700, 700, 400]
    np.testing.assert_array_equal(np.vstack([b.records()['state'] for b in blocks]), np.array(states))
    assert sim.snapshot() == ref.snapshot()
    assert warned and got_warned == warned
    assert got_pulled == pulled
