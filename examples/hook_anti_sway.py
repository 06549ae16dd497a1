"""Anti-sway with a hook block: the residual sway of both modes, unshaped, shaped for one, shaped for both.

The paper's crane with a 300 kg hook block on 6 m of rope and the 1200 kg load 2 m below it on the
sling slews 0.3 rad at 0.2 rad/s. After the stop the load's tangential offset from the tip is fitted
with the two modes' frequencies (core/hook.py's double pendulum: control.shaping
double_pendulum_frequencies, the load's hook point at its centre of mass) and each mode's amplitude
is printed. Run: .venv/bin/python examples/hook_anti_sway.py
"""

from __future__ import annotations

import numpy as np

from crane_wind_sim.control.shaping import (
    InputShaper,
    double_pendulum_frequencies,
    two_mode_impulses,
    zvd_impulses,
)
from crane_wind_sim.core.params import HookParams, LoadParams, RopeParams, SimParams
from crane_wind_sim.core.simulation import Simulation

HOOK, LOAD, ROPE, SLING = 300.0, 1200.0, 6.0, 2.0
SPEED, MOVE, SETTLE = 0.2, 1.5, 20.0


def residual_sway(shaper: InputShaper | None) -> tuple[float, float]:
    """Return the load's residual sway amplitude in each mode (slow, fast) after the move, m."""
    params = SimParams(load=LoadParams(mass=LOAD, hook_offset=(0.0, 0.0, 0.0)), rope=RopeParams(length=ROPE),
                       hook=HookParams(mass=HOOK, sling_length=SLING))
    sim = Simulation(params)
    dt = params.integrator.dt_ns * 1e-9
    delay = shaper.duration if shaper else 0.0
    n = int((MOVE + delay + SETTLE) / dt)

    def before(k: int) -> None:
        t = k * dt
        command = SPEED if t < MOVE else 0.0
        sim.command_velocity('slew', shaper.update(t, command) if shaper else command)

    rec = sim.advance(n, before).records()
    t = np.arange(1, n + 1) * dt
    after = t > MOVE + delay + 1.0
    slew = rec['joint_positions'][after, 0]
    offset = rec['position'][after, :2] - rec['boom_tip'][after, :2]
    tangential = -np.sin(slew) * offset[:, 0] + np.cos(slew) * offset[:, 1]
    w1, w2 = double_pendulum_frequencies(HOOK, ROPE, LOAD, SLING)
    ta = t[after]
    basis = np.column_stack([np.ones_like(ta), np.cos(w1 * ta), np.sin(w1 * ta), np.cos(w2 * ta), np.sin(w2 * ta)])
    coef = np.linalg.lstsq(basis, tangential, rcond=None)[0]
    return float(np.hypot(coef[1], coef[2])), float(np.hypot(coef[3], coef[4]))


def main() -> None:
    """Print the residual sway of both modes for each shaper."""
    w1, w2 = double_pendulum_frequencies(HOOK, ROPE, LOAD, SLING)
    print(f'modes: {w1:.4f} rad/s (period {2 * np.pi / w1:.2f} s), {w2:.4f} rad/s (period {2 * np.pi / w2:.2f} s)')
    for name, shaper in (('unshaped', None), ('ZVD, slow mode', InputShaper(zvd_impulses(w1))),
                         ('ZVD x ZVD, both modes', InputShaper(two_mode_impulses((w1, w2), 'zvd')))):
        slow, fast = residual_sway(shaper)
        print(f'{name:24s} slow {1000 * slow:8.2f} mm   fast {1000 * fast:8.2f} mm')


if __name__ == '__main__':
    main()
