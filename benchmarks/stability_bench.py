"""The core's speed with the outrigger reactions and the tipping margin on and off (prints, asserts nothing).

    .venv/bin/python benchmarks/stability_bench.py [--rate 100] [--duration 40]

paper-crane-cycle's parameters with its joint commands held (slew at 0.2 rad/s), in calm air: the
real-time factor tick by tick (Simulation.advance(), each record filled, as the node steps), in
blocks with every record filled (advance(n, snapshots=True), as simulate writes every tick's
outputs) and in blocks that fill none (the state only, as a sweep between its samples). Best of 5.
"""

from __future__ import annotations

import argparse
import time

from crane_wind_sim import config
from crane_wind_sim.core import Simulation
from crane_wind_sim.resources import share_path

BLOCK = 1000


def _values(rate: float, on: bool) -> dict:
    values = config.resolve([share_path('msg_config', 'paper_crane.yaml')], [f'rate_hz:={rate!r}'])
    values['stability.enabled'] = on
    return values


def _time(values: dict, ticks: int, mode: str) -> float:
    sim = Simulation(config.to_sim_params(values))
    sim.command_velocity('slew', 0.2)
    start = time.perf_counter()
    if mode == 'tick':
        for _ in range(ticks):
            sim.advance()
    else:
        for k in range(0, ticks, BLOCK):
            sim.command_velocity('slew', 0.2)  # fresh, so that the dead-man timeout does not stop it
            sim.advance(min(BLOCK, ticks - k), snapshots=mode == 'filled')
    return time.perf_counter() - start


def main() -> None:
    """Print the real-time factors with stability off and on."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate', type=float, default=100.0)
    parser.add_argument('--duration', type=float, default=40.0)
    args = parser.parse_args()
    ticks = round(args.duration * args.rate)
    for on in (False, True):
        _time(_values(args.rate, on), 10, 'tick')  # load the compiled code before timing
    print(f'paper-crane-cycle parameters, slewing, {args.duration:g} s at {args.rate:g} Hz ({ticks} ticks), best of 5')
    print(f'{"path":<28} {"off x real time":>16} {"on x real time":>15} {"on / off":>9}')
    for mode, label in (('tick', 'tick by tick, filled'), ('filled', f'blocks of {BLOCK}, all filled'),
                        ('state', f'blocks of {BLOCK}, none filled')):
        walls = [min(_time(_values(args.rate, on), ticks, mode) for _ in range(5)) for on in (False, True)]
        off, on = (args.duration / w for w in walls)
        print(f'{label:<28} {off:>16.0f} {on:>15.0f} {on / off:>9.3f}')


if __name__ == '__main__':
    main()
