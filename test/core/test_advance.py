"""Simulation.advance(n, before_tick) in blocks against advance() tick by tick: the planning of a block's inputs,
its cuts and its failures change no number (docs/exactness.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim import config
from crane_wind_sim.core import DivergenceError, IntegrationError, Simulation
from crane_wind_sim.core.snapshot import records
from crane_wind_sim.scenarios.builtin import SCENARIOS


def _params(*overrides: str):
    return config.to_sim_params(config.resolve([SCENARIOS['paper-crane-cycle'].param_path()], list(overrides)))


def _inputs(k: int, sim: Simulation) -> None:
    """Tick k's inputs: gusty wind every 5 ticks, commands that change and then stop (they go stale)."""
    if k % 5 == 0:
        sim.set_wind((8.0 + 6.0 * math.sin(0.05 * k), 2.0 * math.cos(0.11 * k), 0.3))
    if k < 300 and k % 20 == 0:
        sim.command_velocity('slew', 0.2 if k < 150 else -0.1)
        sim.command_velocity('winch', 0.15 * math.sin(0.01 * k))
    if k == 320:
        sim.command_position('telescope', 9.0)
    if k == 420:
        sim.command_position('luff', 0.5)


SETUPS = [
    (),
    ('wind.timeout:=0.3', 'wind.stale_policy:=zero', 'commands.timeout:=0.25'),
    ('wind.profile:=power_law', 'wind.anemometer_mount:=boom_tip', 'aero.relative_velocity:=true'),
    ('rope.model:=elastic', 'integrator.rtol:=1e-6', 'integrator.atol:=1e-8'),
]
"""The configurations blocks are held to advance() in: the defaults, stale inputs, a tip anemometer
with relative wind, the elastic rope with tight tolerances."""


def _per_tick(params, n: int) -> tuple[Simulation, list[np.ndarray], list]:
    sim = Simulation(params)
    states, snaps = [], []
    for k in range(n):
        _inputs(k, sim)
        sim.advance()
        states.append(sim.state)
        snaps.append(sim.snapshot())
    return sim, states, snaps


@pytest.mark.parametrize('overrides', SETUPS)
def test_batch_equals_per_tick_to_the_bit(overrides: tuple[str, ...]) -> None:
    """States, snapshots, the time and what follows are bit for bit those of advance() tick by tick."""
    params = _params(*overrides)
    n = 600
    ref, states, snaps = _per_tick(params, n)
    sim = Simulation(params)
    batch = sim.advance(250, lambda k: _inputs(k, sim))
    rest = sim.advance(n - 250, lambda k: _inputs(250 + k, sim), snapshots=False)
    got = np.vstack([batch.records()['state'], rest.records()['state']])
    np.testing.assert_array_equal(got, np.array(states))
    assert sim.time_ns == ref.time_ns
    assert sim.snapshot() == ref.snapshot()
    assert sim.last_tick == ref.last_tick
    assert np.isnan(rest.records()['tension']).all()  # not filled: asked for none
    sim.fill(rest)
    assert [batch.snapshot(k) for k in range(250)] + [rest.snapshot(k) for k in range(n - 250)] == snaps
    # The per-tick path goes on from where the batch stopped, as from its own.
    for s in (sim, ref):
        s.set_wind((3.0, 0.0, 0.0))
        s.advance()
    assert sim.snapshot() == ref.snapshot()


def test_stale_inputs_fall_as_they_do_tick_by_tick() -> None:
    """With timeouts, the batch sees commands fall to zero and the wind to calm at the same tick."""
    params = _params('wind.timeout:=0.3', 'wind.stale_policy:=zero', 'commands.timeout:=0.25')
    sim = Simulation(params)
    held = sim.plan(600, lambda k: _inputs(k, sim))
    wind_zero = np.flatnonzero(~held.winds.any(axis=1))
    assert wind_zero.size == 0  # the wind comes every 0.05 s: never stale
    slew_hold = np.flatnonzero(held.modes[:, 0] == 0)
    # The last slew command at tick 280 (2.8 s) is stale after 0.25 s: from tick 306 on (age 0.26 s).
    assert slew_hold[0] == 306 and slew_hold.size == 600 - 306


def test_divergence_is_refused_with_the_message_and_state_of_the_per_tick_path() -> None:
    """A spin beyond the energy bound: the same DivergenceError, the simulation left at the tick's start."""
    params = _params('initial.angular_velocity:=[0.0, 0.0, 10000.0]')
    sim = Simulation(params)
    before = sim.state
    with pytest.raises(DivergenceError, match=r'energy blow-up at t = 0\.01 s: .* spin 1e\+04 rad/s'):
        sim.advance(10)
    assert sim.time_ns == 0
    np.testing.assert_array_equal(sim.state, before)


def test_step_budget_is_the_per_tick_error() -> None:
    """A step budget of 1 runs out in the first tick, with the same message as advance()."""
    params = _params('integrator.max_steps_per_tick:=1')
    with pytest.raises(IntegrationError) as ref:
        Simulation(params).advance()
    with pytest.raises(IntegrationError) as got:
        Simulation(params).advance(5)
    assert str(got.value) == str(ref.value)


@pytest.mark.parametrize('overrides', SETUPS)
def test_a_tick_with_the_applied_inputs_is_the_tick_with_the_held_ones(overrides: tuple[str, ...]) -> None:
    """advance(applied=sim.applied()), the node's tick: the state, record and statistics of advance() and snapshot()."""
    params = _params(*overrides)
    ref, sim = Simulation(params), Simulation(params)
    for k in range(600):
        _inputs(k, ref)
        _inputs(k, sim)
        assert sim.applied() == ref.applied()
        if k == 400:  # a parameter change between ticks: the kernel's arrays follow it
            changed = _params(*overrides, 'integrator.rtol:=1e-5')
            ref.set_params(changed)
            sim.set_params(changed)
        ref.advance()
        ticks = sim.advance(applied=sim.applied())
        assert ticks.first_not_finite == -1
        np.testing.assert_array_equal(sim.state, ref.state)
        assert ticks.snapshot(0) == ref.snapshot() == sim.snapshot()
        assert sim.last_tick == ref.last_tick
        assert sim.joints == ref.joints


def test_applied_is_the_same_object_until_an_input_or_its_age_changes_it() -> None:
    """applied() is looked at again when an input is set and when a held input comes of age, not each tick."""
    params = _params('commands.timeout:=0.25')
    sim = Simulation(params)
    first = sim.applied()
    sim.advance()
    assert sim.applied() is first
    sim.command_velocity('slew', 0.1)
    moving = sim.applied()
    assert moving is not first and moving.velocity[0] == 0.1
    ticks = 0
    while sim.applied().velocity[0] == 0.1:
        sim.advance()
        ticks += 1
    # Stale once older than 0.25 s: after 26 ticks of 0.01 s (an age of exactly 0.25 s is not stale).
    assert ticks == 26 and sim.applied().velocity[0] == 0.0
    sim.reset()
    assert sim.applied().velocity[0] == 0.0


def test_a_block_fails_as_a_tick_does() -> None:
    """A divergence and a spent step budget in the first tick of a block: advance()'s errors, the state unchanged."""
    for overrides, error in [(('initial.angular_velocity:=[0.0, 0.0, 10000.0]',), DivergenceError),
                             (('integrator.max_steps_per_tick:=1',), IntegrationError)]:
        params = _params(*overrides)
        with pytest.raises(error) as ref:
            Simulation(params).advance()
        sim = Simulation(params)
        before = sim.state
        with pytest.raises(error) as got:
            sim.advance(7)
        assert str(got.value) == str(ref.value)
        assert sim.time_ns == 0
        np.testing.assert_array_equal(sim.state, before)


def test_a_failed_tick_leaves_no_step_behind(monkeypatch: pytest.MonkeyPatch) -> None:
    """A tick whose kernel call fails, then reset(): the next tick starts as a fresh simulation's does."""
    from crane_wind_sim.core import simulation

    params = _params('integrator.rtol:=1e-10', 'integrator.atol:=1e-12', 'initial.rope_angles:=[0.3, 0.2]')
    sim, ref = Simulation(params), Simulation(params)
    for _ in range(3):
        sim.advance()  # a step to try first now held (shorter than a tick)
    held_step = float(records(sim.snapshot_row())['step'])
    assert 0.0 < held_step < params.integrator.dt_ns * 1e-9  # the held step: what this is about
    monkeypatch.setattr(simulation, 'run', lambda *args: 2)  # the step budget ran out
    with pytest.raises(IntegrationError):
        sim.advance()
    monkeypatch.undo()
    sim.reset()
    ref.advance()
    sim.advance()
    np.testing.assert_array_equal(sim.state, ref.state)
    assert sim.snapshot() == ref.snapshot()
