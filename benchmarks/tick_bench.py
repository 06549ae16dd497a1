"""The node's tick in one process: back to back and after a 10 ms sleep (prints figures; asserts nothing).

    .venv/bin/python benchmarks/tick_bench.py

What the node's loop calls per tick: Simulation.advance(applied=sim.applied()), the kernel for
n = 1, and its record. Back to back, the best of five runs of 2000 ticks; after a sleep (the
node's loop sleeps between ticks, so its caches are cold), the median of 50 ticks. The default
parameters, a slew and a wind held.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from crane_wind_sim.core import SimParams, Simulation


def main() -> None:
    sim = Simulation(SimParams())
    sim.set_wind((8.0, 1.0, 0.0))
    sim.command_velocity('slew', 0.1)

    def tick() -> None:
        sim.advance(applied=sim.applied())

    for _ in range(200):
        tick()
    runs = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(2000):
            tick()
        runs.append((time.perf_counter() - start) / 2000)
    cold = []
    for _ in range(50):
        time.sleep(0.01)
        start = time.perf_counter()
        tick()
        cold.append(time.perf_counter() - start)
    print(f"the node's tick: {min(runs) * 1e6:.1f} us back to back (best of 5 x 2000), "
          f'{statistics.median(cold) * 1e6:.0f} us after a 10 ms sleep (median of 50)')


if __name__ == '__main__':
    main()
