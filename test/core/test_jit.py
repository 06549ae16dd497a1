"""The compiled and the plain-Python core give the same trajectory."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from crane_wind_sim.core import jit

_SCRIPT = """
import json, math
from crane_wind_sim.core import SimParams, Simulation
from crane_wind_sim.core.jit import ENABLED
sim = Simulation(SimParams())
sim.set_wind((9.0, 2.0, 0.0))
sim.command_velocity('slew', 0.2)
sim.command_velocity('luff', 0.02)
for _ in range(150):
    snap = sim.step()
print(json.dumps({'jit': ENABLED, 'state': sim.state.tolist(), 'tension': snap.tension}))
"""


def _run(no_jit: bool) -> dict:
    env = dict(os.environ)
    env.pop('CRANE_WIND_SIM_NO_JIT', None)
    if no_jit:
        env['CRANE_WIND_SIM_NO_JIT'] = '1'
    out = subprocess.run([sys.executable, '-c', _SCRIPT], capture_output=True, text=True, env=env,
                         timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not jit.ENABLED, reason='numba is not installed')
def test_compiled_equals_python() -> None:
    """1.5 s of slewing in wind: compiled and plain Python agree to 1e-12 (rounding only)."""
    compiled = _run(no_jit=False)
    plain = _run(no_jit=True)
    assert compiled['jit'] and not plain['jit']
    np.testing.assert_allclose(compiled['state'], plain['state'], rtol=1e-12, atol=1e-12)
    assert compiled['tension'] == pytest.approx(plain['tension'], rel=1e-12)


def test_compiled_tick_equals_the_python_tick() -> None:
    """The tick in machine code and the tick in Python (plans, pieces, DOPRI5 per piece) agree."""
    from crane_wind_sim.core import SimParams, Simulation
    from crane_wind_sim.core.stepper import integrate

    def python_dopri5(*args, **kwargs):
        return integrate(*args, **kwargs)

    sims = [Simulation(SimParams()), Simulation(SimParams(), integrator=python_dopri5)]
    for sim in sims:
        sim.set_wind((9.0, 2.0, 0.0))
        sim.command_velocity('slew', 0.2)
        sim.command_position('luff', 0.4)
        sim.command_velocity('winch', 0.1)
        for k in range(230):
            if k == 77:
                sim.command_velocity('slew', -0.1)
            sim.advance()
    compiled, python = sims
    assert compiled.last_tick == python.last_tick
    np.testing.assert_allclose(compiled.state, python.state, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(compiled.snapshot().joint_positions, python.snapshot().joint_positions,
                               rtol=1e-13, atol=1e-13)
