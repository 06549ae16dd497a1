"""Every benchmark in turn, each printing its table (prints, asserts nothing).

    .venv/bin/python benchmarks/all.py [--quick]

core_bench (the core's work-precision table beside scipy's solve_ivp, tick by tick and in compiled
blocks), simulate_bench (`crane-wind-sim simulate` end to end on a 400-s crane cycle), mujoco_bench (MuJoCo at
equal accuracy; skipped with a note if MuJoCo is not installed: benchmarks/requirements.txt),
node_bench (the node over DDS beside an empty rclpy node), sweep_bench, animate_bench (the
cycle's GIF), tf_bench, record_bench (the recorder's CPU beside the node) and first_start_bench (the
node's first pose from an empty compile cache and after the precompile), stability_bench (the core
with the outrigger reactions and tipping margin on and off). --quick is passed
to node_bench (shorter runs, 600 s of sim time for the memory figure instead of an hour).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    """Run the benchmarks; return the number that failed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='shorter node runs')
    args = parser.parse_args()
    runs = [['core_bench.py'], ['simulate_bench.py'], ['mujoco_bench.py'],
            ['node_bench.py', *(['--quick'] if args.quick else [])], ['sweep_bench.py'], ['animate_bench.py'],
            ['tf_bench.py'], ['record_bench.py'], ['first_start_bench.py'], ['base_bench.py'], ['stability_bench.py']]
    failed = 0
    for run in runs:
        print(f'\n=== {" ".join(run)} ===', flush=True)
        failed += subprocess.run([sys.executable, str(HERE / run[0]), *run[1:]], check=False).returncode != 0
    return failed


if __name__ == '__main__':
    sys.exit(main())
