"""Speed of the core with the moving base off and on, on paper-crane-cycle (prints, asserts nothing).

    .venv/bin/python benchmarks/base_bench.py [--rate 100] [--duration 40]

Real-time factor tick by tick (Simulation.advance, as the node steps) and in compiled blocks
(offline.batches, as simulate runs), best of 5, for: a still base (the default: the kernel never
evaluates the base), a base driven by a constant acceleration, and a sea state (heave, roll and
pitch) with that acceleration. The base's cost is its transform in every right-hand side
evaluation (core/base.py) and, with a moving tip, whatever more steps the integrator takes.
"""

from __future__ import annotations

import argparse
import time

from reference import load_scenario

from crane_wind_sim import config
from crane_wind_sim.core import Simulation
from crane_wind_sim.scenarios import offline

SETUPS: dict[str, tuple[list[str], tuple[float, float, float]]] = {
    'still base (off)': ([], (0.0, 0.0, 0.0)),
    'base acceleration': ([], (0.3, -0.1, 0.0)),
    'sea state + acceleration': (['base.heave.amplitude:=1.0', 'base.heave.period:=8.0', 'base.roll.amplitude:=0.05',
                                  'base.roll.period:=10.0', 'base.pitch.amplitude:=0.03', 'base.pitch.period:=7.0'],
                                 (0.3, -0.1, 0.0)),
}


def _run(values: dict, inputs: list, duration_ns: int, accel: tuple[float, float, float], *, blocks: bool) -> tuple:
    sim = Simulation(config.to_sim_params(values))
    sim.set_base_acceleration(accel)
    start = time.perf_counter()
    evals = 0
    if blocks:
        for ticks in offline.batches(sim, inputs, duration_ns=duration_ns):
            evals += ticks.evaluations
    else:
        for _ in offline.ticks(sim, inputs, duration_ns=duration_ns):
            evals += sim.last_tick.evaluations
    return time.perf_counter() - start, evals


def main() -> None:
    """Print the real-time factors."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate', type=float, default=100.0)
    parser.add_argument('--duration', type=float, default=40.0)
    args = parser.parse_args()
    scenario = load_scenario(rate=args.rate, duration=args.duration)
    print(f'paper-crane-cycle, {args.duration:g} s at {args.rate:g} Hz; real-time factor, best of 5')
    print(f'{"setup":<28}{"tick by tick":>14}{"blocks":>12}{"evaluations":>14}')
    for name, (overrides, accel) in SETUPS.items():
        values = dict(scenario.values)
        for item in overrides:
            key, _, value = item.partition(':=')
            values[key] = config.check_value(key, float(value))
        factors = []
        for blocks in (False, True):
            best = min(_run(values, scenario.inputs, scenario.duration_ns, accel, blocks=blocks) for _ in range(5))
            factors.append((args.duration / best[0], best[1]))
        print(f'{name:<28}{factors[0][0]:>13.0f}x{factors[1][0]:>11.0f}x{factors[1][1]:>14d}')


if __name__ == '__main__':
    main()
