"""The node's first start: from its process start to its first pose (prints figures; asserts nothing).

    .venv/bin/python benchmarks/first_start_bench.py [--runs N]

The package is copied (modification times kept, as an install keeps them) without numba's cache,
then the node is started from the copy and a probe times its first /load/pose:

- cold: an empty cache, as after an install that did not compile (the node compiles its tick);
- after ``crane-wind-sim precompile`` (what dev/bootstrap and setup.py's build run), N times.

Each start has a domain id of its own.
"""

from __future__ import annotations

import argparse
import itertools
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import rclpy  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402

from crane_wind_sim.ros.launch import domain_ids  # noqa: E402

_domain = itertools.cycle(domain_ids())
TIMEOUT_S = 120.0


def first_pose_s(package_parent: Path) -> tuple[float, str]:
    """Start the node from package_parent; return (seconds to its first pose, what it logged)."""
    domain = next(_domain)
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
           'PYTHONPATH': str(package_parent)}
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    probe = Node('first_start_probe', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(probe)
    got: list[float] = []
    probe.create_subscription(PoseStamped, '/load/pose', lambda _m: got or got.append(time.perf_counter()), 10)
    start = time.perf_counter()
    node = subprocess.Popen([sys.executable, '-m', 'crane_wind_sim.ros.executable'], cwd=package_parent, env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        while not got and time.perf_counter() - start < TIMEOUT_S and node.poll() is None:
            executor.spin_once(timeout_sec=0.01)
    finally:
        node.terminate()
        _, err = node.communicate(timeout=30)
        executor.shutdown()
        probe.destroy_node()
        rclpy.shutdown(context=ctx)
    if not got:
        msg = f'no pose within {TIMEOUT_S:g} s:\n{err}'
        raise RuntimeError(msg)
    return got[0] - start, err


def main() -> int:
    """Print the cold and the precompiled first starts."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=3, help='starts after precompile (default 3)')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cold_copy, copy = Path(tmp) / 'cold', Path(tmp) / 'precompiled'
        for where in (cold_copy, copy):
            shutil.copytree(ROOT / 'crane_wind_sim', where / 'crane_wind_sim',
                            ignore=shutil.ignore_patterns('*.nbi', '*.nbc'))
        cold, err = first_pose_s(cold_copy)
        said = [line.split(']: ')[-1] for line in err.splitlines() if 'compil' in line]
        print(f'cold (empty cache):          first pose after {cold:5.1f} s; the node said: {said}')
        t0 = time.perf_counter()
        subprocess.run([sys.executable, '-m', 'crane_wind_sim.precompile'], cwd=copy, check=True,
                       env={**os.environ, 'PYTHONPATH': str(copy)}, capture_output=True)
        print(f'precompile (empty cache):    {time.perf_counter() - t0:5.1f} s')
        for i in range(args.runs):
            warm, err = first_pose_s(copy)
            said = [line for line in err.splitlines() if 'compil' in line]
            print(f'after precompile, start {i + 1}: first pose after {warm:5.1f} s; compiling notices: {len(said)}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
