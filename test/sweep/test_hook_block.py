"""A sweep over a hook block: hook.* and sling.* come from the schema, set or swept, and both loops agree."""

from __future__ import annotations

import math
from typing import Any

import pytest

from crane_wind_sim.sweep import run_def, simulate_run

from .support import look_tick_by_tick, spec_of

G = 9.81


def _doc(parameters: dict[str, Any], **top: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {'seed': 3, 'duration': 5.0, 'cycle': 'none',
                           'base': {'scenario': 'paper-crane-cycle'}, 'parameters': parameters}
    doc.update(top)
    return doc


def test_still_air_with_a_hook_block_hangs_at_both_weights() -> None:
    """Calm and no moves with a hook block: the rope carries the hook block and the load, (m + m_h) g."""
    spec = spec_of(_doc({'load.mass': 1200.0, 'hook.mass': 80.0, 'sling.length': 1.5}))
    m = simulate_run(spec, run_def(spec, 0))
    assert m['max_tension_n'] == pytest.approx(1280.0 * G, rel=1e-12)
    assert m['min_tension_n'] == pytest.approx(1280.0 * G, rel=1e-12)


def test_swept_hook_block_gives_the_metrics_of_the_tick_by_tick_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """hook.mass and sling.length swept in a paper cycle in wind: the planned blocks equal the plain loop, exactly."""
    from crane_wind_sim.sweep import simulate as module

    spec = spec_of(_doc({'wind.mean': 12.0, 'hook.mass': {'grid': [40.0, 150.0]}, 'sling.length': 1.5,
                         'hook.size': 0.3}, runs=1, cycle='paper', duration=41.0))
    seen = []
    for number in range(2):
        run = run_def(spec, number)
        fast = simulate_run(spec, run)
        with monkeypatch.context() as m:
            m.setattr(module, '_look', look_tick_by_tick)
            slow = simulate_run(spec, run)
        assert fast.keys() == slow.keys()
        for key in fast:
            assert fast[key] == slow[key] or (math.isnan(fast[key]) and math.isnan(slow[key])), key
        seen.append(fast['max_tension_n'])
    assert seen[0] != seen[1]  # the hook block's mass reached the run
