"""Speed of the core with each model addition on: hook block, wind on the rope, both (prints, asserts nothing).

    .venv/bin/python benchmarks/additions_bench.py [--duration 40]

The paper's crane slews at 0.2 rad/s for 10 s and pays out rope at 0.15 m/s from 20 s to 30 s in a
wind of 12 m/s (relative velocity, power-law profile), advanced in one compiled block of
Simulation.advance; best of 5 (after a warm-up run, so compilation is not counted).
"""

from __future__ import annotations

import argparse
import time

from crane_wind_sim.core.params import AeroParams, HookParams, RopeParams, SimParams
from crane_wind_sim.core.simulation import Simulation

CASES = {
    'off (the default model)': {},
    'hook block 300 kg, 0.5 m^2, sling 2 m': {'hook': HookParams(mass=300.0, drag_area=0.5, sling_length=2.0)},
    'wind on the rope (D 30 mm, C_D 1.2)': {'rope': RopeParams(diameter=0.03, drag_coefficient=1.2)},
    'both': {'hook': HookParams(mass=300.0, drag_area=0.5, sling_length=2.0),
             'rope': RopeParams(diameter=0.03, drag_coefficient=1.2)},
}


def _run(params: SimParams, n: int) -> float:
    sim = Simulation(params)
    dt = params.integrator.dt_ns * 1e-9

    def before(k: int) -> None:
        t = k * dt
        sim.set_wind((12.0, 0.0, 0.0))
        sim.command_velocity('slew', 0.2 if t < 10.0 else 0.0)
        sim.command_velocity('winch', 0.15 if 20.0 <= t < 30.0 else 0.0)

    start = time.perf_counter()
    sim.advance(n, before, snapshots=False)
    return time.perf_counter() - start


def main() -> None:
    """Print the real-time factors."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=40.0)
    duration = parser.parse_args().duration
    aero = AeroParams(relative_velocity=True, profile='power_law')
    for name, changes in CASES.items():
        params = SimParams(aero=aero, **changes)  # type: ignore[arg-type]
        n = round(duration * params.integrator.rate_hz)
        _run(params, 10)
        best = min(_run(params, n) for _ in range(5))
        print(f'{name:40s} {duration:.0f} s in {1000 * best:7.1f} ms: {duration / best:7.0f}x real time')


if __name__ == '__main__':
    main()
