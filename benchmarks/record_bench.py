"""The recorder's pace beside the node (prints figures; asserts nothing).

    .venv/bin/python benchmarks/record_bench.py [--seconds S]

For each node rate (100 Hz, the default, and 500 Hz), the node and ``crane-wind-sim record`` (its
default topics) run in subprocesses on a domain id of their own. After a warm-up, over S seconds of
recording: the messages the recorder wrote a second, the CPU it used (share of one core, from
/proc), the CPU per thousand messages, and the node's CPU beside it. The recorder must keep pace
with the node on a machine busy with other work: its CPU per message is the figure to watch.
"""

from __future__ import annotations

import argparse
import itertools
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from crane_wind_sim.ros.launch import domain_ids  # noqa: E402

WARM_UP_S = 8.0
_domain = itertools.cycle(domain_ids())


def cpu_seconds(pid: int) -> float:
    """Return the user + system CPU time of a process, s."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def snapshot_messages(bag: Path) -> int:
    """Return the message count of a recording's metadata.yaml flush snapshot (0 before the first)."""
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())
        return int(info['rosbag2_bagfile_information']['message_count'])
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return 0


def measure(rate_hz: float, seconds: float) -> dict[str, float]:
    """Run the node at rate_hz and the recorder; return the recorder's figures over seconds."""
    env = {**os.environ, 'ROS_DOMAIN_ID': str(next(_domain)), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'rec'
        node = subprocess.Popen([sys.executable, '-m', 'crane_wind_sim.ros.executable', '--ros-args', '-p',
                                 f'rate_hz:={rate_hz}'], env=env, stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        recorder = subprocess.Popen([sys.executable, '-m', 'crane_wind_sim', 'record', '-o', str(bag)], env=env,
                                    stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + 60.0
            while snapshot_messages(bag) == 0:
                if time.monotonic() > deadline:
                    msg = 'the recorder wrote nothing within 60 s'
                    raise RuntimeError(msg)
                time.sleep(0.2)
            time.sleep(WARM_UP_S)
            start, rec0, node0, n0 = time.monotonic(), cpu_seconds(recorder.pid), cpu_seconds(node.pid), snapshot_messages(bag)
            time.sleep(seconds)
            elapsed = time.monotonic() - start
            rec_cpu = cpu_seconds(recorder.pid) - rec0
            node_cpu = cpu_seconds(node.pid) - node0
            written = snapshot_messages(bag) - n0
        finally:
            for proc in (recorder, node):
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
    return {'rate': written / elapsed, 'recorder': rec_cpu / elapsed, 'per_k': 1000 * rec_cpu / max(written, 1),
            'node': node_cpu / elapsed}


def main() -> int:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=15.0, help='measured recording time, s (default 15)')
    args = parser.parse_args()
    print(f'recorder beside the node, {args.seconds:g} s after {WARM_UP_S:g} s of warm-up (default topics)')
    print(f'{"node rate":>10} {"messages/s":>11} {"recorder CPU":>13} {"CPU ms / 1000 msgs":>19} {"node CPU":>9}')
    for rate_hz in (100.0, 500.0):
        f = measure(rate_hz, args.seconds)
        print(f'{rate_hz:>7g} Hz {f["rate"]:>11.0f} {100 * f["recorder"]:>12.1f}% {1000 * f["per_k"]:>19.1f}'
              f' {100 * f["node"]:>8.1f}%', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
