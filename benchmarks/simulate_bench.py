"""`crane-wind-sim simulate` end to end on a 400-s crane cycle under real gusts (prints, asserts nothing).

    .venv/bin/python benchmarks/simulate_bench.py [--duration 400] [--repeat 3]

The inputs: the paper's working cycle (slew, telescope, luff, winch, 10 s each) run forth and back
again and again (every other cycle with its speeds reversed, so the crane stays within its limits)
at 20 Hz on joint_commands, under the shipped crane-gust anemometer bag (wind/velocity at 20 Hz,
a real record scaled to an 18 m/s peak), with the paper's crane (msg_config/paper_crane.yaml) at
100 Hz. Every output is written at every tick into MCAP. The figure is the real-time factor of the
whole command, from reading the input bags to the closed output bag, best of --repeat runs, wall
and CPU (the machine is shared: CPU time moves less), for each of a few option sets, beside its
anchor (issue 15: 45x before, at least 400x wanted); last, once, the tick-by-tick loop that
simulate ran before (SimulateOptions(batch=False), writing the same bag).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from crane_wind_sim.bag import BagWriter, read_messages
from crane_wind_sim.bag.shipped import CRANE_GUSTS_BAG
from crane_wind_sim.control.cycle import PAPER_CYCLE, scaled
from crane_wind_sim.messages.interface import INPUTS, input_topics, resolve
from crane_wind_sim.resources import share_path
from crane_wind_sim.scenarios.builtin import crane_cycle_commands

CYCLE_S = 40.0
OPTION_SETS: tuple[tuple[str, list[str] | None], ...] = (
    ('(defaults: every output every tick)', []),
    ('--compression-format zstd', ['--compression-format', 'zstd']),
    ('--compression-format lz4', ['--compression-format', 'lz4']),
    ('--output-rate 20', ['--output-rate', '20']),
    ('--storage sqlite3', ['--storage', 'sqlite3']),
    ('tick by tick (the loop before; once)', None),
)
"""The option sets timed, each on top of the base command."""
ANCHOR_BEFORE = 45.0
"""Real-time factor of simulate on this benchmark before issue 15 (one run, this machine)."""
TARGET = 400.0


def write_inputs(path: Path, duration: float) -> None:
    """Write the benchmark's input bag: the cycle forth and back under the crane gusts, for duration s."""
    messages = []
    cycles = int(-(-duration // CYCLE_S))
    for i in range(cycles):
        moves = scaled(PAPER_CYCLE, 1.0 if i % 2 == 0 else -1.0)
        offset = round(i * CYCLE_S * 1e9)
        for m in crane_cycle_commands(CYCLE_S, moves):
            if m.time_ns == round(CYCLE_S * 1e9) and i + 1 < cycles:
                continue  # the next cycle's first command takes this instant
            messages.append((offset + m.time_ns, m.key, m.msg))
    wind = resolve(INPUTS['wind_velocity'].name)
    for m in read_messages(share_path('bags', CRANE_GUSTS_BAG), topics={wind: INPUTS['wind_velocity'].msgtype}):
        if m.time_ns <= round(duration * 1e9):
            messages.append((m.time_ns, 'wind_velocity', m.msg))
    messages.sort(key=lambda m: m[0])
    with BagWriter(path, overwrite=True) as writer:
        for key in sorted({m[1] for m in messages}):
            writer.add_topic(resolve(INPUTS[key].name), INPUTS[key].msgtype)
        for t, key, msg in messages:
            writer.write(resolve(INPUTS[key].name), t, msg)


def run(argv: list[str]) -> tuple[float, float]:
    """Run the command once; return its wall time and CPU time, s."""
    from crane_wind_sim.app.cli import main

    start, cpu = time.perf_counter(), time.process_time()
    code = main(argv)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    if code != 0:
        msg = f'simulate exited {code}'
        raise SystemExit(msg)
    return wall, cpu


def timed(fn: Callable[[], object]) -> tuple[float, float]:
    """Call fn once; return its wall and CPU time, s."""
    start, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - start, time.process_time() - cpu


def main() -> None:
    """Print the real-time factors."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=400.0)
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--profile', action='store_true', help='print a cProfile of one default run instead')
    args = parser.parse_args()
    assert input_topics()
    with tempfile.TemporaryDirectory() as tmp:
        inputs = Path(tmp) / 'inputs'
        write_inputs(inputs, args.duration)
        base = ['simulate', '--params', str(share_path('msg_config', 'paper_crane.yaml')), '--inputs', str(inputs),
                '--duration', f'{args.duration:g}', '--quiet', '--overwrite', '--out', str(Path(tmp) / 'out')]
        run([*base, '--duration', '1'])  # compile and load before timing
        if args.profile:
            import cProfile
            import pstats

            prof = cProfile.Profile()
            prof.enable()
            run(base)
            prof.disable()
            pstats.Stats(prof).sort_stats('tottime').print_stats(25)
            return
        print(f'simulate, {args.duration:g} s crane cycle under real gusts, paper_crane.yaml at 100 Hz, '
              f'every output every tick, MCAP; best of {args.repeat}')
        print(f'{"options":<40} {"wall s":>7} {"x real time":>11} {"CPU s":>7} {"x (CPU)":>8}   anchor')
        for label, extra in OPTION_SETS:
            if extra is None:  # the tick-by-tick loop, as simulate ran before issue 15
                from crane_wind_sim.bag.simulate import SimulateOptions, simulate

                options = SimulateOptions(params=(share_path('msg_config', 'paper_crane.yaml'),), inputs=(inputs,),
                                          duration_s=args.duration, out=Path(tmp) / 'out', overwrite=True, batch=False)
                wall, cpu = timed(lambda options=options: simulate(options))
            else:
                wall, cpu = min(run([*base, *extra]) for _ in range(args.repeat))
            print(f'{label:<40} {wall:7.3f} {args.duration / wall:11.1f} {cpu:7.3f} {args.duration / cpu:8.1f}   '
                  f'{ANCHOR_BEFORE:g}x before, >= {TARGET:g}x wanted')


if __name__ == '__main__':
    main()
