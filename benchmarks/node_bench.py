"""Speed figures of the node's executable over real DDS (prints them; asserts nothing).

    python benchmarks/node_bench.py [--quick]

Each figure runs the executable in a subprocess on a domain id of its own, with a subscriber in
this process on every output (raw CDR, counted only):
- the machine first: the longest gaps a bare busy loop sees between two reads of the clock (the
  CPU taken away from the process), and the period error of a bare Python sleep loop at 100 Hz:
  the floor under any timer figure below;
- the baseline, benchmarks/empty_node.py: an rclpy node whose steady timer only publishes one
  message per tick; its highest sustained rate and its CPU at 100 Hz, beside the node's (ratios);
- the highest sustained rate_hz at real_time_factor 1 (achieved factor >= 0.99, overruns <= 1 %),
  from the node's own /diagnostics figures;
- the timer period error |interval between tick starts - period|, p50 and p99, at 100 Hz and 1 kHz;
- CPU time of the node process per simulated second at 100 Hz (from /proc), in turns with the
  empty node's (the medians, and their ratio);
- latency from publishing a wind/speed message to the first load/wind output that shows it, and
  the share of messages in effect within one tick period;
- the node's resident memory after 10 s and after an hour of sim time (as fast as possible).
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import signal
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from crane_wind_sim.messages import interface  # noqa: E402
from crane_wind_sim.ros.convert import message_class  # noqa: E402
from crane_wind_sim.ros.launch import domain_ids  # noqa: E402

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
_domain = itertools.cycle(domain_ids())  # CRANE_SIM_DOMAIN_IDS, as the tests: runs on one machine keep apart


def machine_gaps(seconds: float) -> tuple[int, float]:
    """Return (gaps over 1 ms, the longest gap in ms) between clock reads of a busy loop."""
    gaps, longest = 0, 0
    end = time.monotonic_ns() + round(seconds * 1e9)
    last = time.monotonic_ns()
    while last < end:
        now = time.monotonic_ns()
        if now - last > 1_000_000:
            gaps += 1
            longest = max(longest, now - last)
        last = now
    return gaps, longest * 1e-6


def sleep_loop(rate: float, seconds: float) -> tuple[float, float, float]:
    """Return the period error p50, p99 (ms) and the CPU share of a bare loop sleeping to absolute
    deadlines and doing nothing else."""
    period = round(1e9 / rate)
    intervals = []
    cpu0 = time.process_time()
    start = last = time.monotonic_ns()
    for n in range(1, round(seconds * rate) + 1):
        time.sleep(max(0.0, (start + n * period - time.monotonic_ns()) * 1e-9))
        now = time.monotonic_ns()
        intervals.append(abs(now - last - period) * 1e-6)
        last = now
    cpu = (time.process_time() - cpu0) / ((last - start) * 1e-9)
    return _pct(intervals, 0.5), _pct(intervals, 0.99), cpu


def node_command() -> list[str]:
    """Return the command that starts the executable (CRANE_SIM_EXECUTABLE overrides)."""
    exe = os.environ.get('CRANE_SIM_EXECUTABLE')
    return [exe] if exe else [sys.executable, '-m', 'crane_wind_sim.ros.executable']


class Run:
    """The executable in a subprocess, and a probe node in this process on the same domain."""

    def __init__(self, params: dict[str, Any], command: list[str] | None = None, *, outputs: bool = True) -> None:
        """Start the node with params (or command) and the probe; subscribe to /diagnostics and
        (outputs=True) to every output."""
        self.domain = next(_domain)
        env = {**os.environ, 'ROS_DOMAIN_ID': str(self.domain), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
        args = ['--ros-args']
        for k, v in params.items():
            args += ['-p', f'{k}:={str(v).lower() if isinstance(v, bool) else v}']
        self.proc = subprocess.Popen(
            command or [*node_command(), *args], cwd=ROOT, env=env, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=self.domain)
        self.probe = Node('bench_probe', context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.probe)
        self.counts = {t.name: 0 for t in interface.OUTPUTS.values()}
        for t in interface.OUTPUTS.values() if outputs else ():
            self.probe.create_subscription(
                message_class(t.msgtype), '/' + t.name, self._counter(t.name), RELIABLE, raw=True
            )
        self.diagnostics: list[Any] = []
        self.probe.create_subscription(
            message_class('diagnostic_msgs/msg/DiagnosticArray'), '/diagnostics',
            lambda data: self.diagnostics.append(interface.deserialize(data, 'diagnostic_msgs/msg/DiagnosticArray')),
            RELIABLE, raw=True,
        )

    def _counter(self, name: str) -> Callable[[bytes], None]:
        def count(_: bytes) -> None:
            self.counts[name] += 1
        return count

    def spin_for(self, seconds: float) -> None:
        """Spin the probe for seconds of wall time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)

    def spin_until(self, condition: Callable[[], bool], timeout: float = 20.0) -> None:
        """Spin the probe until condition holds."""
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                msg = 'timed out'
                raise TimeoutError(msg)
            self.executor.spin_once(timeout_sec=0.005)

    def integrator(self) -> dict[str, str]:
        """Return the values of the last integrator status received."""
        for array in reversed(self.diagnostics):
            for s in array.status:
                if s.name.endswith(': integrator'):
                    return {kv.key: kv.value for kv in s.values}
        return {}

    def rss_mb(self) -> float:
        """Return the node process's resident memory, MB."""
        for line in Path(f'/proc/{self.proc.pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024
        return math.nan

    def cpu_seconds(self) -> float:
        """Return the node process's user + system CPU time, s."""
        fields = Path(f'/proc/{self.proc.pid}/stat').read_text().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')

    def close(self) -> None:
        """Stop the node and the probe."""
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.executor.shutdown()
        self.probe.destroy_node()
        rclpy.shutdown(context=self.ctx)


@contextmanager
def run(params: dict[str, Any], *, outputs: bool = True) -> Iterator[Run]:
    """Yield a started run, with its first diagnostics received (and outputs, if subscribed)."""
    r = Run(params, outputs=outputs)
    try:
        r.spin_until((lambda: r.counts['load/pose'] > 0) if outputs else (lambda: len(r.diagnostics) > 0))
        yield r
    finally:
        r.close()


def sustained(rate: float, seconds: float) -> tuple[float, int, int, float]:
    """Return (achieved real-time factor, overruns, ticks, mean tick ms) of a run at rate_hz."""
    with run({'rate_hz': rate, 'diagnostics_rate_hz': 1.0 / seconds}) as r:
        r.diagnostics.clear()
        r.spin_until(lambda: len(r.diagnostics) >= 2, timeout=4 * seconds + 10)
        v = r.integrator()
    return (
        float(v['real_time_factor achieved']), int(v['overruns since last report']),
        int(round(rate * seconds)), float(v['tick time mean (ms)']),
    )


def period_error(rate: float, seconds: float) -> tuple[str, str]:
    """Return the timer period error p50 and p99 (ms) the node measured at rate_hz."""
    with run({'rate_hz': rate, 'diagnostics_rate_hz': 1.0 / seconds}) as r:
        r.diagnostics.clear()
        r.spin_until(lambda: len(r.diagnostics) >= 2, timeout=4 * seconds + 10)
        v = r.integrator()
    return v['period error p50 (ms)'], v['period error p99 (ms)']


def empty_node(rate: float, seconds: float) -> tuple[float, float]:
    """Return (achieved rate / rate, CPU seconds per second) of benchmarks/empty_node.py at rate."""
    r = Run({}, [sys.executable, str(ROOT / 'benchmarks' / 'empty_node.py'), str(rate)], outputs=False)
    try:
        got = [0.0]  # the last tick count received: counts ticks even if the probe misses messages
        r.probe.create_subscription(
            message_class('std_msgs/msg/Float64'), '/empty/tick',
            lambda data: got.__setitem__(0, interface.deserialize(data, 'std_msgs/msg/Float64').data),
            RELIABLE, raw=True,
        )
        r.spin_until(lambda: got[0] > 0)
        r.spin_for(0.5)
        n0, cpu0, t0 = got[0], r.cpu_seconds(), time.monotonic()
        r.spin_for(seconds)
        n1, cpu1, t1 = got[0], r.cpu_seconds(), time.monotonic()
    finally:
        r.close()
    return (n1 - n0) / (t1 - t0) / rate, (cpu1 - cpu0) / (t1 - t0)


def memory_over_sim_time(sim_seconds: float) -> tuple[float, float, float]:
    """Return the node's RSS (MB) at 10 s and at sim_seconds of sim time, and the wall time, s."""
    with run({'rate_hz': 100.0, 'real_time_factor': 0.0, 'publish_clock': True}) as r:
        stamps = [0]
        r.probe.create_subscription(
            message_class('rosgraph_msgs/msg/Clock'), '/clock',
            lambda data: stamps.__setitem__(0, _clock_ns(data)), BEST_EFFORT, raw=True,
        )
        start = time.monotonic()
        r.spin_until(lambda: stamps[0] >= 10e9, timeout=600)
        early = r.rss_mb()
        r.spin_until(lambda: stamps[0] >= sim_seconds * 1e9, timeout=36000)
        return early, r.rss_mb(), time.monotonic() - start


def cpu_per_sim_second(seconds: float) -> float:
    """Return the node's CPU seconds per simulated second at 100 Hz, real time."""
    with run({'rate_hz': 100.0, 'publish_clock': True}) as r:
        stamps: list[int] = []
        r.probe.create_subscription(
            message_class('rosgraph_msgs/msg/Clock'), '/clock',
            lambda data: stamps.append(_clock_ns(data)), BEST_EFFORT, raw=True,
        )
        r.spin_until(lambda: len(stamps) > 0)
        cpu0, sim0 = r.cpu_seconds(), stamps[-1]
        r.spin_for(seconds)
        cpu1, sim1 = r.cpu_seconds(), stamps[-1]
    return (cpu1 - cpu0) / ((sim1 - sim0) * 1e-9)


def _clock_ns(data: bytes) -> int:
    c = interface.deserialize(data, 'rosgraph_msgs/msg/Clock').clock
    return c.sec * 1_000_000_000 + c.nanosec


def latency(rate: float, trials: int) -> tuple[list[float], dict[str, str]]:
    """Return the wall times (ms) from a wind/speed message to the first load/wind showing it,
    and the node's integrator figures after them (its own 'input wait' from arrival to tick)."""
    # The probe takes only load/wind here: in Python it cannot take every output at 1 kHz without
    # a backlog that would be counted as latency.
    with run({'rate_hz': rate}, outputs=False) as r:
        seen: list[float] = []
        r.probe.create_subscription(
            message_class('geometry_msgs/msg/Vector3Stamped'), '/load/wind',
            lambda data: seen.append(interface.deserialize(data, 'geometry_msgs/msg/Vector3Stamped').vector.x),
            RELIABLE, raw=True,
        )
        pub = r.probe.create_publisher(message_class('std_msgs/msg/Float64'), '/wind/speed', BEST_EFFORT)
        r.spin_until(lambda: pub.get_subscription_count() > 0)
        out = []
        for i in range(trials):
            value = 5.0 + (i % 2) * 5.0
            r.spin_for(0.05 + 0.0137 * (i % 7))  # publish at varying phases of the tick
            seen.clear()
            t0 = time.perf_counter()
            pub.publish(interface.serialize(interface.TYPESTORE.types['std_msgs/msg/Float64'](data=value)))
            r.spin_until(lambda value=value: value in seen, timeout=5.0)
            out.append((time.perf_counter() - t0) * 1e3)
        r.diagnostics.clear()
        r.spin_until(lambda: len(r.diagnostics) > 0)
        return out, r.integrator()


def as_fast_as_possible(seconds: float) -> float:
    """Return the achieved real-time factor at rate_hz 100, real_time_factor 0."""
    with run({'rate_hz': 100.0, 'real_time_factor': 0.0, 'diagnostics_rate_hz': 1.0 / seconds}) as r:
        r.diagnostics.clear()
        r.spin_until(lambda: len(r.diagnostics) >= 2, timeout=4 * seconds + 10)
        return float(r.integrator()['real_time_factor achieved'])


def _pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def main() -> None:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='shorter runs, fewer rates')
    args = parser.parse_args()
    seconds = 2.0 if args.quick else 4.0
    print(f'crane_sim node figures ({os.cpu_count()} CPUs, Python {sys.version.split()[0]}, '
          f'{os.environ.get("RMW_IMPLEMENTATION", "default rmw")})')

    gaps, longest = machine_gaps(seconds)
    p50, p99, bare_cpu = sleep_loop(100.0, 2 * seconds)
    print(f'\nthe machine: a busy loop lost the CPU {gaps} times for over 1 ms in {seconds:g} s, longest {longest:.1f} ms;')
    print(f'  a bare Python sleep loop at 100 Hz: period error p50 {p50:.3f} ms, p99 {p99:.3f} ms, '
          f'CPU {bare_cpu * 100:.1f} % of a core doing nothing')

    print('\nbaseline: benchmarks/empty_node.py (an rclpy timer publishing one Float64 a tick):')
    empty_best, empty_cpu = None, math.nan
    for rate in (100.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0, 5000.0):
        achieved, cpu = empty_node(rate, seconds)
        if rate == 100.0:
            empty_cpu = cpu
        ok = achieved >= 0.99
        empty_best = rate if ok else empty_best
        print(f'  {rate:7g} Hz: achieved {achieved:.4f} of the rate, CPU {cpu * 100:.1f} % of a core'
              f'{"" if ok else "  (not sustained)"}')
        if achieved < 0.8:
            break

    print('\nsustained rate (real_time_factor 1, every output subscribed):')
    print('  rate_hz  achieved_rtf  overruns/ticks  tick_ms')
    best = None
    for rate in (100.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0):
        rtf, overruns, ticks, tick_ms = sustained(rate, seconds)
        ok = rtf >= 0.99 and overruns <= 0.01 * ticks
        best = rate if ok else best
        print(f'  {rate:7g}  {rtf:12.4f}  {overruns:6d}/{ticks:<7d}  {tick_ms:7.3f}{"" if ok else "  (not sustained)"}')
        if not ok and rtf < 0.8:
            break
    print(f'  highest sustained rate_hz: {best:g}' if best else '  none sustained')
    if best and empty_best:
        print(f'  against the empty node ({empty_best:g} Hz): {best / empty_best:.2f}')

    print('\ntimer period error |interval - period| (node-measured):')
    for rate in (100.0, 1000.0):
        p50, p99 = period_error(rate, max(seconds, 1000.0 / rate))
        print(f'  {rate:6g} Hz: p50 {p50} ms, p99 {p99} ms')

    # The CPU figures of this VM vary from run to run by half their value: the node and the empty
    # node are measured in turns, and their medians compared.
    pairs = 3 if args.quick else 6
    print(f'\nCPU at 100 Hz, the node (every output and /clock subscribed) and the empty node in turns, '
          f'{pairs} pairs of {2 * seconds:g} s:')
    empties, nodes = [], []
    for i in range(pairs):
        empties.append(empty_node(100.0, 2 * seconds)[1])
        nodes.append(cpu_per_sim_second(2 * seconds))
        print(f'  pair {i + 1}: node {nodes[-1] * 100:.1f} %, empty node {empties[-1] * 100:.1f} %, '
              f'ratio {nodes[-1] / empties[-1]:.2f}')
    cpu, empty_cpu = statistics.median(nodes), statistics.median(empties)
    print(f'  medians: node {cpu * 100:.1f} % of a core per simulated second, the empty node '
          f'{empty_cpu * 100:.1f} %, ratio {cpu / empty_cpu:.2f}')
    print(f'as fast as possible at 100 Hz: real-time factor {as_fast_as_possible(seconds):.1f}')

    print('\nlatency wind/speed message -> load/wind output (wall, ms):')
    for rate in (100.0, 1000.0):
        ms, figures = latency(rate, 20 if args.quick else 50)
        within = sum(1 for m in ms if m <= 1e3 / rate) / len(ms)
        print(f'  {rate:6g} Hz: p50 {statistics.median(ms):.2f}, p99 {_pct(ms, 0.99):.2f}, '
              f'max {max(ms):.2f} (tick period {1e3 / rate:g} ms; {within:.0%} within one period)')
        print(f'           in the node, arrival to the tick that applied it: p50 {figures["input wait p50 (ms)"]}, '
              f'p99 {figures["input wait p99 (ms)"]}')

    hour = 600.0 if args.quick else 3600.0
    early, late, wall = memory_over_sim_time(hour)
    print(f'\nmemory (RSS) at 100 Hz, as fast as possible, every output subscribed: {early:.1f} MB at 10 s, '
          f'{late:.1f} MB at {hour:g} s of sim time (growth {late - early:+.1f} MB; {wall:.0f} s wall)')


if __name__ == '__main__':
    main()
