"""How long an animation of the paper's crane cycle takes to write, and what it costs in memory.

    .venv/bin/python benchmarks/animate_bench.py

Simulates paper-crane-cycle offline (40 s) into a temporary bag, then writes its GIF at the demo's
speed (2x, 10 frames a second: 200 frames) and at real time (400 frames), each in a process of its
own, and prints the frames, wall time, frames per second of wall time, file size and the process's
peak resident memory beside that of drawing the PNGs alone (`plot` without --animate). Prints,
asserts nothing.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = """
import resource, sys, time
from crane_wind_sim.visualisation.animate import animate_bag
from crane_wind_sim.visualisation.plot import plot_bag
bag, out, speed = sys.argv[1], sys.argv[2], float(sys.argv[3])
start = time.perf_counter()
if speed > 0.0:
    frames = animate_bag(bag, out, speed=speed).frames
else:
    frames = len(plot_bag(bag, out))
wall = time.perf_counter() - start
print(frames, wall, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
"""


def _child(bag: Path, out: Path, speed: float) -> tuple[int, float, float]:
    done = subprocess.run([sys.executable, '-c', CHILD, str(bag), str(out), str(speed)], capture_output=True,
                          text=True, check=True)
    frames, wall, rss = done.stdout.split()
    return int(frames), float(wall), float(rss)


def main() -> int:
    """Run the benchmark and print its table."""
    from crane_wind_sim.app.cli import main as cli

    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'cycle'
        started = time.perf_counter()
        if cli(['simulate', '--scenario', 'paper-crane-cycle', '--out', str(bag), '--quiet']) != 0:
            return 1
        print(f'paper-crane-cycle simulated in {time.perf_counter() - started:.1f} s')
        print(f'{"what":34} {"frames":>7} {"wall s":>8} {"frames/s":>9} {"MB file":>8} {"peak RSS MB":>12}')
        n, wall, rss = _child(bag, Path(tmp) / 'plots', 0.0)
        print(f'{"plot, 4 PNGs (no animation)":34} {"":>7} {wall:8.2f} {"":>9} {"":>8} {rss:12.0f}')
        for speed in (2.0, 1.0):
            gif = Path(tmp) / f'cycle_x{speed:g}.gif'
            n, wall, rss = _child(bag, gif, speed)
            size = gif.stat().st_size / 1e6
            print(f'{f"GIF at {speed:g}x, 10 fps":34} {n:7d} {wall:8.2f} {n / wall:9.1f} {size:8.2f} {rss:12.0f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
