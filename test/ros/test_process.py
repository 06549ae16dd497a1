"""Tests of the node's executable in a subprocess, over real DDS, each on its own domain id."""

from __future__ import annotations

import math
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

from crane_wind_sim.messages import interface
from crane_wind_sim.stamps import stamp_ns
from crane_wind_sim.testing import Received

from .support import BEST_EFFORT, Process, all_finite, probing, ros_args, run_to_exit

T = interface.TYPESTORE.types
DIAGNOSTICS = 'diagnostic_msgs/msg/DiagnosticArray'
STARTUP_S = 60.0
"""Time allowed for the first outputs: a cold numba cache compiles the core first."""


# Every test here runs the colcon-installed executable, as `ros2 run crane_wind_sim crane_sim` does.
pytestmark = pytest.mark.usefixtures('installed_node')

def statuses(box: Received) -> dict[str, tuple[int, str, dict[str, str]]]:
    """Return the latest (level, message, values) of every status name received on /diagnostics."""
    out = {}
    for msg in box.messages:
        for s in msg.status:
            out[s.name] = (s.level, s.message, {kv.key: kv.value for kv in s.values})
    return out


def write_params(path: Path, body: str) -> Path:
    """Write a ROS 2 parameter file for the node."""
    path.write_text('/**/crane_wind_sim:\n  ros__parameters:\n' + body, encoding='utf-8')
    return path


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT, signal.SIGHUP], ids=['SIGTERM', 'SIGINT', 'SIGHUP'])
def test_executable_publishes_in_sim_time_and_stops_cleanly(ros_domain_id: int, sig: int) -> None:
    """The executable publishes outputs, /clock and /diagnostics in sim time; SIGTERM/SIGINT/SIGHUP exit 0."""
    node = Process(ros_args({'publish_clock': True, 'diagnostics_rate_hz': 5.0}))
    try:
        with probing(ros_domain_id) as h:
            pose = h.listen('/load/pose', 'geometry_msgs/msg/PoseStamped')
            clock = h.listen('/clock', 'rosgraph_msgs/msg/Clock', BEST_EFFORT)
            diagnostics = h.listen('/diagnostics', DIAGNOSTICS)
            h.wait_for(lambda: len(pose) >= 20 and len(clock) >= 20 and diagnostics, timeout=STARTUP_S, what='outputs')
            stamps = [stamp_ns(m.header.stamp) for m in h.received['/load/pose'].messages]
            assert all(s % 10_000_000 == 0 for s in stamps)
            assert stamps == sorted(stamps)
            ticks = [stamp_ns(m.clock) for m in h.received['/clock'].messages]
            assert set(stamps) & set(ticks)
            got = statuses(diagnostics)
            assert 'crane_wind_sim: integrator' in got
            assert got['crane_wind_sim: wind input wind'][0] == 3  # STALE: nothing sent yet
    finally:
        code, _, err = node.stop(sig)
    assert code == 0, err
    assert 'Traceback' not in err


@pytest.mark.parametrize(
    ('body', 'match'),
    [
        ('    load:\n      mass: 1200.0\n      colour: red\n', "unknown parameter 'load.colour'"),
        ('    load:\n      mass: 1200\n', "'load.mass' must be a double"),
        ('    rope:\n      length: 55.0\n', 'outside the winch limits'),
        ('    rate_hz: 0.0\n', 'rate_hz must be positive'),
        ('    qos_overrides:\n      /load/pose:\n        publisher:\n          durability: transient_local\n',
         "unknown parameter 'qos_overrides./load/pose.publisher.durability'"),
    ],
)
def test_bad_parameter_files_exit_non_zero_with_one_line(tmp_path: Path, body: str, match: str) -> None:
    """An unknown or invalid parameter ends the executable at once with one line naming it."""
    params = write_params(tmp_path / 'p.yaml', body)
    result = run_to_exit(['--ros-args', '--params-file', str(params)])
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith('crane_sim: error: ')
    assert match in lines[0]


def test_malformed_parameter_file_and_stray_arguments(tmp_path: Path) -> None:
    """A file rcl cannot parse, and arguments outside --ros-args, end with one line and code 2."""
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters: [unclosed\n', encoding='utf-8')
    for args in (['--ros-args', '--params-file', str(bad)], ['--speed', '3']):
        result = run_to_exit(args)
        assert result.returncode == 2
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert result.stderr.startswith('crane_sim: error: ')


def speed(v: float) -> bytes:
    """Return the CDR of a wind/speed message."""
    return interface.serialize(T['std_msgs/msg/Float64'](data=v))


def joints(names: list[str], velocity: list[float]) -> bytes:
    """Return the CDR of a joint_commands message."""
    head = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id='')
    msg = T['sensor_msgs/msg/JointState'](
        header=head, name=names, position=np.array([], dtype=np.float64),
        velocity=np.array(velocity, dtype=np.float64), effort=np.array([], dtype=np.float64),
    )
    return interface.serialize(msg)


def array(values: list[float]) -> bytes:
    """Return the CDR of a ~/commands message."""
    layout = T['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
    return interface.serialize(T['std_msgs/msg/Float64MultiArray'](layout=layout, data=np.array(values, dtype=np.float64)))


def test_flood_of_good_and_bad_input_leaves_the_node_running(ros_domain_id: int) -> None:
    """A 10 kHz flood mixing good and bad messages on every input: ticks go on, no NaN, all reported."""
    node = Process(ros_args({'diagnostics_rate_hz': 4.0}))
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    try:
        with probing(ros_domain_id) as h:
            outputs = {
                t.name: h.listen('/' + t.name, t.msgtype)
                for t in interface.OUTPUTS.values()
            }
            diagnostics = h.listen('/diagnostics', DIAGNOSTICS)
            h.wait_for(lambda: all(outputs.values()), timeout=STARTUP_S, what='every output')
            topics = [
                ('/wind/speed', 'std_msgs/msg/Float64', BEST_EFFORT,
                 [speed(8.0), speed(math.nan), speed(-1.0), speed(1e6), speed(math.inf)]),
                ('/joint_commands', 'sensor_msgs/msg/JointState', reliable,
                 [joints(['slew'], [0.1]), joints(['jib'], [0.1]), joints(['slew', 'luff'], [0.1]), joints(['slew'], [9.0])]),
                ('/crane_wind_sim/commands', 'std_msgs/msg/Float64MultiArray', reliable,
                 [array([0.1, 0.0, 0.0, 0.0]), array([0.1]), array([math.nan, 0.0, 0.0, 0.0]), array([9.0, 0.0, 0.0, 0.0])]),
            ]
            pubs = [(h.publisher(name, msgtype, qos), payloads) for name, msgtype, qos, payloads in topics]
            sent = 0
            period = 1e-4
            start = time.perf_counter()
            while sent < 6000:
                pub, payloads = pubs[sent % len(pubs)]
                pub.publish(payloads[(sent // len(pubs)) % len(payloads)])
                sent += 1
                if sent % 200 == 0:
                    h.spin(0.0)
                while time.perf_counter() < start + sent * period:
                    pass

            def reported() -> bool:
                got = statuses(diagnostics)
                w = got.get('crane_wind_sim: wind input wind', (0, '', {}))[2]
                c = got.get('crane_wind_sim: commands', (0, '', {}))[2]
                return (
                    int(w.get('wind/speed bad', 0)) > 0
                    and int(c.get('joint_commands bad', 0)) > 0
                    and int(c.get('~/commands bad', 0)) > 0
                    and int(c.get('~/commands clamped', 0)) > 0
                )

            h.wait_for(reported, what='diagnostics reporting the bad messages')
            before = len(outputs['load/pose'])
            h.wait_for(lambda: len(outputs['load/pose']) > before + 20, what='ticks after the flood')
            got = statuses(diagnostics)
            w = got['crane_wind_sim: wind input wind'][2]
            assert 'wind/speed' in w['wind/speed last error'] or 'wind speed' in w['wind/speed last error']
            c = got['crane_wind_sim: commands'][2]
            assert 'joint' in c['joint_commands last error']
            assert '~/commands' in c['~/commands last error']
            for t in interface.OUTPUTS.values():
                assert all_finite(outputs[t.name]), f'non-finite number on {t.name}'
    finally:
        code, _, err = node.stop()
    assert code == 0, err
    assert 'Traceback' not in err
