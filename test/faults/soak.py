"""The soak: the node in lockstep at 1 kHz under gusty wind and a working cycle, recorded by ``record``.

What runs: the node in-process (the fastest lockstep), the paper's crane, rate_hz 1000,
steps_per_call ticks per ~/step; inputs on its topics in lockstep (a gusty wind on wind/speed at
10 Hz, the Kaimal turbulence of IEC 61400-1 class A about 10 m/s, seeded; the paper's working
cycle and its reverse on joint_commands at 10 Hz, 80 s a period, so the crane comes back);
``crane-wind-sim record`` in a subprocess records the inputs, load/pose, crane/boom_tip,
joint_states and /diagnostics. The recorder sets the pace (see LEAD_TICKS).

What is checked, and printed: every ~/step succeeds and advances exactly steps_per_call ticks
(no missed tick, no failed tick); the rope constraint error of every tick, from the recorded
pose, boom tip and winch position, stays below MAX_CONSTRAINT_ERROR_M; the resident memory of
the node's process and of the recorder, sampled every sample_s of sim time, grows by less than
MAX_GROWTH_MB from the first sample (the recorder by its MCAP chunk index besides); the bag closes complete (SIGINT, exit 0) with one message
per tick on every recorded output, stamped k dt for k = 1..N, and every input sent.

Run the hour (1.5 to 2 hours of wall time on two shared cores, a bag of about 2 GB in --dir):

    .venv/bin/python -m test.faults.soak --duration 3600 --dir /tmp/soak
    .venv/bin/python -m pytest test/faults/test_soak.py -m soak     # the same, as a test

The short variant in test_soak.py (20 s of sim time) runs by default.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml
from std_srvs.srv import Trigger

from crane_wind_sim.bag import bag_info, read_messages
from crane_wind_sim.bag.keys import PARAMS_KEY
from crane_wind_sim.control.cycle import PAPER_CYCLE, cycle_velocities, scaled
from crane_wind_sim.core import JOINT_NAMES
from crane_wind_sim.core.rotation import quat_to_matrix
from crane_wind_sim.core.wind import TURBULENCE_CLASSES, Kaimal
from crane_wind_sim.messages import interface
from crane_wind_sim.stamps import stamp, stamp_ns

from ..ros.support import RELIABLE_WIND, ROOT, running
from .support import snapshot_counts

T = interface.TYPESTORE.types
RATE_HZ = 1000.0
DT_NS = 1_000_000
INPUT_PERIOD_NS = 100_000_000
"""Wind and commands are sent every 0.1 s of sim time."""
CYCLE_S = 40.0
FLUSH_S = 0.05
"""The recorder's flush interval: how often its metadata snapshot shows how far it has got, s."""
LEAD_TICKS = 80
"""The most ticks the node may be ahead of the recorder's last snapshot.

The recorder keeps at most bag.record.SUBSCRIPTION_DEPTH messages a topic that it has not taken
yet; any more and DDS drops the oldest, unreported. Above about 4000 messages a second (on two
shared cores) it falls behind, so the soak waits for it.
"""
MAX_CONSTRAINT_ERROR_M = 1e-6
MAX_GROWTH_MB = 50.0
CHUNK_INDEX_BYTES = 300
"""What the recorder's memory may grow by per MCAP chunk (one a flush): the chunk index rosbags keeps
for the bag's summary (measured: about 220 bytes)."""
RECORDER = 'crane_wind_sim_recorder'
RECORDED = ('pose', 'boom_tip', 'joint_states')
"""The outputs recorded: what the rope constraint needs, every tick (the recorder's pace is the limit)."""
OUTPUT_TOPICS = {interface.resolve(interface.OUTPUTS[k].name): interface.OUTPUTS[k].msgtype for k in RECORDED}
INPUT_TOPICS = {'wind_speed': '/wind/speed', 'joint_commands': '/joint_commands'}
POSE, TIP, JOINTS = '/load/pose', '/crane/boom_tip', '/joint_states'


class MemorySample(NamedTuple):
    """Resident memory at one sim time."""

    sim_s: float
    node_mb: float
    recorder_mb: float


class SoakReport(NamedTuple):
    """What a soak did."""

    sim_s: float
    ticks: int
    wall_s: float
    memory: list[MemorySample]
    max_constraint_error_m: float
    """Over every tick, from the recorded bag."""
    counts: dict[str, int]
    """Messages per topic in the bag."""
    inputs_sent: dict[str, int]
    bag_bytes: int
    recorder_wait_s: float
    """Wall time spent waiting for the recorder (flow control)."""

    def growth_mb(self, which: str, *, since: float = 0.0) -> float:
        """Return the growth of resident memory ('node' or 'recorder') from the first sample at or after since s, MB."""
        values = [getattr(m, f'{which}_mb') for m in self.memory if m.sim_s >= since]
        return max(values) - values[0]

    def summary(self) -> str:
        """Return the figures, one per line."""
        first, last = self.memory[0], self.memory[-1]
        half = 0.5 * self.sim_s
        return '\n'.join([
            f'soak: {self.sim_s:g} s of sim time, {self.ticks} ticks at {RATE_HZ:g} Hz in {self.wall_s:.0f} s wall '
            f'({self.sim_s / self.wall_s:.2f}x real time; {self.recorder_wait_s:.0f} s of it waiting for the recorder)',
            f'node process RSS: {first.node_mb:.1f} MB at {first.sim_s:g} s, {last.node_mb:.1f} MB at '
            f'{last.sim_s:g} s: growth {self.growth_mb("node"):.1f} MB, {self.growth_mb("node", since=half):.1f} MB '
            f'over the second half',
            f'recorder RSS: {first.recorder_mb:.1f} MB, {last.recorder_mb:.1f} MB: growth '
            f'{self.growth_mb("recorder"):.1f} MB, {self.growth_mb("recorder", since=half):.1f} MB over the second half',
            f'max rope constraint error over every tick: {self.max_constraint_error_m:.3e} m',
            f'bag: {sum(self.counts.values())} messages, {self.bag_bytes / 1e6:.0f} MB; '
            f'inputs sent {self.inputs_sent}',
        ])


def rss_mb(pid: int | str = 'self') -> float:
    """Return the resident set size of a process, MB."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return math.nan


def gusts(duration_s: float, *, seed: int = 8) -> Kaimal:
    """Return the soak's wind: class A turbulence about 10 m/s at 10 m, one period of the run."""
    return Kaimal(mean=10.0, intensity=TURBULENCE_CLASSES['A'], height=10.0, seed=seed,
                  duration=max(duration_s, 60.0), dt=0.05)


def cycle_command(t: float) -> list[float]:
    """Return the working cycle's joint velocities at t: the paper's cycle, then its reverse."""
    period = 2.0 * CYCLE_S
    phase = t % period
    if phase < CYCLE_S:
        return cycle_velocities(phase, PAPER_CYCLE)
    return cycle_velocities(phase - CYCLE_S, scaled(PAPER_CYCLE, -1.0))


def _header(time_ns: int):
    return T['std_msgs/msg/Header'](stamp=stamp(time_ns, T['builtin_interfaces/msg/Time']), frame_id='')


def _joint_command(time_ns: int, velocity: list[float]):
    return T['sensor_msgs/msg/JointState'](
        header=_header(time_ns), name=list(JOINT_NAMES), position=np.zeros(0),
        velocity=np.array(velocity, dtype=np.float64), effort=np.zeros(0),
    )


def node_params(steps_per_call: int) -> dict[str, object]:
    """Return the node's parameters for the soak: lockstep at 1 kHz, deep reliable outputs."""
    params: dict[str, object] = {
        'lockstep': True, 'rate_hz': RATE_HZ, 'steps_per_call': steps_per_call,
        'markers.rate_hz': 0.0, 'diagnostics_rate_hz': 1.0, **RELIABLE_WIND,
    }
    for topic in OUTPUT_TOPICS:
        params[f'qos_overrides.{topic}.publisher.depth'] = 1000
    return params


def _snapshot_custom(bag: Path) -> dict[str, str]:
    """Return the custom_data of a recording's last flush snapshot (empty if none)."""
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        return dict(info.get('custom_data') or {})
    except (OSError, TypeError, KeyError, AttributeError, yaml.YAMLError):
        return {}


def constraint_errors(bag: Path, hook: tuple[float, float, float]) -> tuple[float, list[int]]:
    """Return the largest |hook - tip| - chi over the ticks of a bag, and the pose stamps (ns)."""
    pose: dict[int, tuple] = {}
    tip: dict[int, tuple] = {}
    worst = 0.0
    stamps: list[int] = []
    h = np.asarray(hook)

    def settle(t: int) -> None:
        nonlocal worst
        if t in pose and t in tip and t in chi:
            p, q = pose.pop(t)
            r = np.array(quat_to_matrix(q))
            d = p + r @ h - tip.pop(t)
            worst = max(worst, abs(float(np.linalg.norm(d)) - chi.pop(t)))

    chi: dict[int, float] = {}
    topics = {POSE: OUTPUT_TOPICS[POSE], TIP: OUTPUT_TOPICS[TIP], JOINTS: OUTPUT_TOPICS[JOINTS]}
    for m in read_messages(bag, topics=topics):
        stamp = m.msg.header.stamp
        t = stamp_ns(stamp)
        if m.topic == POSE:
            o, pp = m.msg.pose.orientation, m.msg.pose.position
            pose[t] = (np.array((pp.x, pp.y, pp.z)), (o.w, o.x, o.y, o.z))
            stamps.append(t)
        elif m.topic == TIP:
            pt = m.msg.point
            tip[t] = np.array((pt.x, pt.y, pt.z))
        else:
            chi[t] = float(m.msg.position[3])
        settle(t)
    if pose or tip or chi:
        msg = f'{len(pose)} poses, {len(tip)} tips, {len(chi)} joint states without their match'
        raise AssertionError(msg)
    return worst, stamps


def run_soak(
    duration_s: float, out_dir: Path, *, domain_id: int, steps_per_call: int = 20, sample_s: float = 10.0,
    log: Callable[[str], None] = lambda text: print(text, file=sys.stderr, flush=True),
) -> SoakReport:
    """Run the soak for duration_s of sim time, the bag in out_dir/bag; check and return its figures.

    Raises:
        AssertionError: A check failed (named).
    """
    bag = out_dir / 'bag'
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain_id)}
    calls = round(duration_s * RATE_HZ) // steps_per_call
    ticks = calls * steps_per_call
    wind = gusts(duration_s)
    sent = dict.fromkeys(INPUT_TOPICS, 0)
    memory: list[MemorySample] = []
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'crane_wind_sim', 'record', '-o', str(bag), '--flush-interval', str(FLUSH_S),
         *OUTPUT_TOPICS, *INPUT_TOPICS.values(), '/diagnostics'],
        cwd=ROOT, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )
    try:
        with running(node_params(steps_per_call), domain_id) as h:
            node = h.node
            hook = node.simulation.params.load.hook_offset
            pubs = {key: h.publisher(topic, interface.INPUTS[key].msgtype) for key, topic in INPUT_TOPICS.items()}
            watched = [*OUTPUT_TOPICS, *INPUT_TOPICS.values()]

            def recorded() -> bool:
                return all(
                    any(x.node_name == RECORDER for x in h.probe.get_subscriptions_info_by_topic(t)) for t in watched
                )

            h.wait_for(recorded, timeout=60.0, what='the recorder on every topic')
            h.wait_for(lambda: all(pub.get_subscription_count() >= 2 for pub in pubs.values()),
                    what='the inputs matched by the node and the recorder')
            h.wait_for(lambda: PARAMS_KEY in _snapshot_custom(bag), timeout=30.0,
                    what="the node's parameters in the recording")
            start = time.monotonic()
            recorded = 0
            wait_s = 0.0
            next_input = 0
            next_sample = 0.0
            call_ns = steps_per_call * DT_NS
            for i in range(calls):
                now = i * call_ns
                while next_input <= now:
                    t = next_input * 1e-9
                    before = {k: node.counts()[k].received for k in INPUT_TOPICS}
                    speed = max(0.0, float(wind.sample(t)[0, 0]))
                    pubs['wind_speed'].publish(interface.serialize(T['std_msgs/msg/Float64'](data=speed)))
                    pubs['joint_commands'].publish(interface.serialize(_joint_command(next_input, cycle_command(t))))
                    h.wait_for(lambda b=before: all(node.counts()[k].received > b[k] for k in INPUT_TOPICS),
                            what=f'the inputs of t = {t:.1f} s')
                    for k in INPUT_TOPICS:
                        sent[k] += 1
                    next_input += INPUT_PERIOD_NS
                if (i + 1) * steps_per_call - recorded > LEAD_TICKS:
                    # Flow control: the recorder's reader keeps SUBSCRIPTION_DEPTH messages a topic.
                    def caught_up(n: int = (i + 1) * steps_per_call - LEAD_TICKS) -> bool:
                        nonlocal recorded
                        recorded = min(snapshot_counts(bag).get(t, 0) for t in OUTPUT_TOPICS)
                        return recorded >= n

                    waited = time.monotonic()
                    h.wait_for(caught_up, timeout=60.0, what='the recorder to catch up')
                    wait_s += time.monotonic() - waited
                response = h.call(Trigger, '/crane_wind_sim/step', Trigger.Request())
                if not response.success or node.simulation.time_ns != now + call_ns:
                    msg = f'step at t = {now * 1e-9:.3f} s: {response.message} (sim at {node.simulation.time_ns} ns)'
                    raise AssertionError(msg)
                if now * 1e-9 >= next_sample:
                    memory.append(MemorySample(now * 1e-9, rss_mb(), rss_mb(recorder.pid)))
                    next_sample += sample_s
                    if len(memory) % 30 == 0:
                        log(f'soak: {now * 1e-9:.0f} s of {duration_s:g} s, node {memory[-1].node_mb:.1f} MB, '
                            f'recorder {memory[-1].recorder_mb:.1f} MB, {time.monotonic() - start:.0f} s wall')
            wall = time.monotonic() - start
            memory.append(MemorySample(ticks * DT_NS * 1e-9, rss_mb(), rss_mb(recorder.pid)))
            if node.ticks != ticks or node._failed:
                msg = f'{node.ticks} good ticks of {ticks}, {node._failed} failed'
                raise AssertionError(msg)
            expected = {**dict.fromkeys(OUTPUT_TOPICS, ticks), **{INPUT_TOPICS[k]: n for k, n in sent.items()}}

            def flushed() -> bool:
                got = snapshot_counts(bag)
                return all(got.get(t, 0) >= n for t, n in expected.items())

            try:
                h.wait_for(flushed, timeout=60.0 + duration_s / 30.0, what='the recorder to flush every message')
            except AssertionError as err:
                got = snapshot_counts(bag)
                short = {t: (got.get(t, 0), n) for t, n in expected.items() if got.get(t, 0) < n}
                msg = f'{err}: (recorded, sent) {short}'
                raise AssertionError(msg) from None
    finally:
        if recorder.poll() is None:
            recorder.send_signal(signal.SIGINT)
        try:
            _, err = recorder.communicate(timeout=300)
        except subprocess.TimeoutExpired:
            recorder.kill()
            _, err = recorder.communicate()
    if recorder.returncode != 0:
        msg = f'the recorder exited {recorder.returncode}: {err}'
        raise AssertionError(msg)
    info = bag_info(bag)
    counts = {t.topic: t.count for t in info.topics}
    for topic, n in expected.items():
        if counts.get(topic) != n:
            msg = f'{topic}: {counts.get(topic)} messages in the bag, expected {n}'
            raise AssertionError(msg)
    worst, stamps = constraint_errors(bag, hook)
    if stamps != [k * DT_NS for k in range(1, ticks + 1)]:
        missing = sorted(set(range(1, ticks + 1)) - {s // DT_NS for s in stamps})[:5]
        msg = f'pose stamps are not every tick: first missing ticks {missing}'
        raise AssertionError(msg)
    size = sum(f.stat().st_size for f in bag.iterdir())
    return SoakReport(ticks * DT_NS * 1e-9, ticks, wall, memory, worst, counts, sent, size, wait_s)


def check(report: SoakReport) -> None:
    """Assert the soak's bounds on memory and the constraint error.

    The recorder may also grow by its MCAP chunk index, CHUNK_INDEX_BYTES a flush.
    """
    assert report.max_constraint_error_m < MAX_CONSTRAINT_ERROR_M, report.summary()
    assert report.growth_mb('node') < MAX_GROWTH_MB, report.summary()
    index_mb = report.wall_s / FLUSH_S * CHUNK_INDEX_BYTES / 2**20
    assert report.growth_mb('recorder') < MAX_GROWTH_MB + index_mb, report.summary()


def main(argv: list[str] | None = None) -> int:
    """Run the soak from the command line; print its figures; exit 1 if a check fails."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=3600.0, help='sim seconds (default: 3600)')
    parser.add_argument('--dir', type=Path, required=True, help='where the bag goes (must not exist)')
    parser.add_argument('--steps-per-call', type=int, default=20)
    parser.add_argument('--domain-id', type=int, default=222, help='ROS_DOMAIN_ID (default 222: the test suite uses 1..100)')
    parser.add_argument('--keep', action='store_true', help='keep the bag')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    args.dir.mkdir(parents=True)
    try:
        report = run_soak(args.duration, args.dir, domain_id=args.domain_id, steps_per_call=args.steps_per_call)
        print(report.summary())
        for m in report.memory[:: max(1, len(report.memory) // 20)]:
            print(f'  t = {m.sim_s:7.0f} s  node {m.node_mb:7.1f} MB  recorder {m.recorder_mb:7.1f} MB')
        check(report)
    except AssertionError as err:
        print(f'soak: FAILED: {err}', file=sys.stderr)
        return 1
    finally:
        if not args.keep:
            import shutil

            shutil.rmtree(args.dir / 'bag', ignore_errors=True)
    print('soak: passed')
    return 0


if __name__ == '__main__':
    sys.exit(main())
