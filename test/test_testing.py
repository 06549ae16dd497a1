"""Tests of the test kit (crane_wind_sim.testing): isolation, lockstep, sim time, recording, the plugin."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from crane_wind_sim import config
from crane_wind_sim.bag import bag_info
from crane_wind_sim.bag.validate import format_report, validate
from crane_wind_sim.core import Simulation
from crane_wind_sim.messages import interface
from crane_wind_sim.resources import share_path
from crane_wind_sim.ros.launch import domain_ids, isolated_domain
from crane_wind_sim.scenarios import offline
from crane_wind_sim.stamps import NS_PER_S as S
from crane_wind_sim.testing import CraneSim, KitError, Probe, bag_inputs, stamp_ns, wind_speed

ROOT = Path(__file__).resolve().parents[1]
CYCLE_INPUTS = share_path('bags', 'paper_crane_cycle_inputs')


def offline_positions(duration_s: float) -> dict[int, tuple[float, float, float]]:
    """Return the load's position at each tick of paper-crane-cycle run offline, by stamp (ns)."""
    values = config.resolve([share_path('msg_config', 'paper_crane.yaml')])
    sim = Simulation(config.to_sim_params(values))
    inputs = [
        offline.InputMessage(t, interface.input_key(topic) or '', msg)
        for t, topic, msg in bag_inputs(CYCLE_INPUTS, duration_s=duration_s)
    ]
    out: dict[int, tuple[float, float, float]] = {}
    offline.run(sim, inputs, duration_ns=round(duration_s * S),
                on_tick=lambda s: out.__setitem__(s.time_ns, s.position))
    return out


def test_isolated_domains_are_exclusive_and_set_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    """Nested blocks hold different ids; ROS_DOMAIN_ID points at the inner one and is restored."""
    monkeypatch.setenv('ROS_DOMAIN_ID', '7')
    with isolated_domain() as first:
        assert os.environ['ROS_DOMAIN_ID'] == str(first)
        assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
        with isolated_domain() as second:
            assert second != first
            assert os.environ['ROS_DOMAIN_ID'] == str(second)
        assert os.environ['ROS_DOMAIN_ID'] == str(first)
        assert first in domain_ids()
    assert os.environ['ROS_DOMAIN_ID'] == '7'


def test_domain_range_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    """CRANE_SIM_DOMAIN_IDS bounds the ids; a malformed range or a full one is an error."""
    monkeypatch.setenv('CRANE_SIM_DOMAIN_IDS', '150-150')
    with isolated_domain() as domain:
        assert domain == 150
        with pytest.raises(KitError, match='every ROS domain id of 150-150 is held'), isolated_domain():
            pass
    monkeypatch.setenv('CRANE_SIM_DOMAIN_IDS', 'ten')
    with pytest.raises(KitError, match="CRANE_SIM_DOMAIN_IDS='ten' is not FIRST-LAST"), isolated_domain():
        pass


def test_probes_publish_listen_with_receive_times_and_wait_on_the_graph(ros_domain_id: int) -> None:
    """A probe's publisher waits for a subscriber; the listener keeps bytes and receive times; graph waits."""
    with Probe(domain_id=ros_domain_id, name='listener') as ear, Probe(domain_id=ros_domain_id, name='talker') as mouth:
        got = ear.listen('probe_test/speed', 'std_msgs/msg/Float64', wait=False)
        assert ear.received == {'/probe_test/speed': got}
        assert ear.listen('/probe_test/speed', 'std_msgs/msg/Float64', wait=False) is got  # once per topic
        mouth.wait_matched('/probe_test/speed', subscribers=1, timeout=10.0)
        assert mouth.others('/probe_test/speed') == (1, 0)
        for value in (1.0, 2.0, 3.0):
            mouth.publish('probe_test/speed', wind_speed(value))
        ear.wait_for(lambda: len(got) == 3, what='three messages')
        assert [m.data for m in got.messages] == [1.0, 2.0, 3.0]
        assert len(got.times_ns) == 3 and got.times_ns == sorted(got.times_ns)
        ear.wait_matched('/probe_test/speed', publishers=1, timeout=10.0)
        assert ear.listen('/probe_test/speed', 'std_msgs/msg/Float64') is got  # a publisher is there
        got.clear()
        assert (got.raw, got.times_ns) == ([], [])


def test_a_probe_calls_services_spins_added_nodes_and_fails_waits_by_name(ros_domain_id: int) -> None:
    """call/trigger answer through the probe's executor; a wait out of time fails naming it; close() ends it all."""
    from rclpy.node import Node
    from std_srvs.srv import SetBool, Trigger

    probe = Probe(domain_id=ros_domain_id, timeout=5.0)
    server = Node('server', context=probe.context)
    asked: list[bool] = []

    def answer(request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        asked.append(request.data)
        response.success, response.message = True, 'set'
        return response

    server.create_service(SetBool, '/probe_test/set', answer)
    server.create_service(Trigger, '/probe_test/trigger', lambda _, r: (setattr(r, 'message', 'done'), r)[1])
    probe.add_node(server, own=True)
    with probe:
        assert probe.call(SetBool, '/probe_test/set', SetBool.Request(data=True)).message == 'set'
        assert probe.trigger('/probe_test/trigger').message == 'done'
        assert asked == [True]
        with pytest.raises(AssertionError, match='timed out after 0.2 s waiting for the moon'):
            probe.wait_for(lambda: False, timeout=0.2, what='the moon')
        with pytest.raises(AssertionError, match='waiting for the service /probe_test/absent'):
            probe.trigger('/probe_test/absent', timeout=0.2)
    assert probe.closed and not probe.context.ok()
    probe.close()  # once is enough


def test_lockstep_feed_of_a_bag_matches_the_offline_simulator(crane_sim_factory) -> None:
    """The paper cycle's input bag fed in lockstep gives the offline run's positions, tick by tick."""
    sim = crane_sim_factory(steps_per_call=5)
    assert sim.feed_bag(CYCLE_INPUTS, duration_s=2.0) == 2 * 41  # wind/speed and joint_commands at 20 Hz
    sim.run_for(2.0)
    assert sim.time_ns == 2 * S
    got = {stamp_ns(m): m.pose.position for m in sim.output('pose').messages}
    expected = offline_positions(2.0)
    assert sorted(got) == sorted(expected)
    for t, p in got.items():
        np.testing.assert_allclose([p.x, p.y, p.z], expected[t], rtol=0, atol=1e-12, err_msg=f'at {t} ns')
    slew, speed = sim.joints()['slew']
    assert speed == pytest.approx(0.2)


@pytest.mark.crane_sim(steps_per_call=2, params={'rope.length': 5.0})
def test_the_marker_sets_the_options(crane_sim) -> None:
    """@pytest.mark.crane_sim passes SimOptions; parameters reach the node; a step is steps_per_call ticks."""
    assert crane_sim.node.simulation.params.rope.length == 5.0
    crane_sim.step()
    assert crane_sim.time_ns == 20_000_000
    assert len(crane_sim.output('pose')) == 2
    with pytest.raises(KitError, match='multiple of steps_per_call'):
        crane_sim.step(3)
    crane_sim.command({'winch': 0.1})
    crane_sim.run_until(lambda: crane_sim.joints()['winch'][1] > 0.05, max_s=2.0)
    assert crane_sim.joints()['winch'][0] > 5.0
    assert crane_sim.time < 2.0


def test_waits_fail_naming_what_was_awaited(crane_sim) -> None:
    """wait_for and run_until fail with a message naming what was awaited."""
    with pytest.raises(AssertionError, match='timed out after 0.2 s waiting for the moon'):
        crane_sim.wait_for(lambda: False, timeout=0.2, what='the moon')
    with pytest.raises(AssertionError, match='did not hold within 0.05 s of sim time'):
        crane_sim.run_until(lambda: False, max_s=0.05)


def test_sim_time_with_the_installed_executable(crane_sim_factory, installed_node: Path) -> None:
    """The colcon-installed crane_sim as a subprocess at 4x real time: wind in, /clock followed."""
    sim = crane_sim_factory(lockstep=False, process=True, real_time_factor=4.0, outputs=('pose', 'wind'))
    assert sim.process is not None and sim.process.args[0] == str(installed_node)
    with pytest.raises(KitError, match='needs lockstep'):
        sim.step()
    def wind_x() -> float | None:
        msg = sim.output('wind').latest
        return None if msg is None else msg.vector.x

    def wind_shows(speed: float) -> bool:
        # wind/speed is best effort and the subprocess may still be discovering us: repeat it.
        sim.wind(speed)
        return wind_x() == speed

    sim.wait_for(lambda: wind_shows(12.0), timeout=60.0, what='the wind at the load')
    start = sim.time_ns
    sim.run_for(1.0)
    assert sim.time_ns >= start + S  # in ns: 0.14 + 1.0 > 1.14 in floating point
    sim.feed([(sim.time_ns + S // 2, 'wind/speed', interface.TYPESTORE.types['std_msgs/msg/Float64'](data=3.0))])
    sim.wait_for(lambda: wind_x() == 3.0, what='the fed wind at its sim time')


@pytest.mark.slow
def test_a_recorded_lockstep_run_validates_exactly(crane_sim_factory, tmp_path: Path) -> None:
    """record() captures a lockstep run whole: validate re-simulates it with no error at all."""
    sim = crane_sim_factory(steps_per_call=5)
    sim.feed_bag(CYCLE_INPUTS, duration_s=2.95)
    recording = sim.record(tmp_path / 'run')
    sim.run_for(3.0)
    bag = recording.stop()
    report = validate(bag)
    text = format_report(report)
    assert report.passed, text
    assert report.time_base == 'applied' and report.reproduced, text  # the node's ~/applied/* are recorded
    inputs = {t.topic: t.count for t in bag_info(bag).topics if t.topic in ('/wind/speed', '/joint_commands')}
    assert sum(inputs.values()) == 2 * 60, inputs
    assert all(q.max < 1e-9 for q in report.quantities), text
    assert report.wind_ticks is None or report.wind_ticks[0] == 0, text


@pytest.mark.slow
def test_the_copyable_example_passes(tmp_path: Path) -> None:
    """examples/test_my_controller.py passes as a user runs it: pytest, the plugin, no conftest."""
    result = subprocess.run(
        [sys.executable, '-m', 'pytest', str(ROOT / 'examples' / 'test_my_controller.py'), '-q',
         '-p', 'no:cacheprovider', '--rootdir', str(tmp_path)],
        cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False,
        env={k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'},
    )
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert '1 passed' in result.stdout


def test_close_stops_what_the_test_started(crane_sim_factory) -> None:
    """Processes launched through the kit are stopped when it closes; a dead one is reported."""
    sim: CraneSim = crane_sim_factory()
    sleeper = sim.launch([sys.executable, '-c', 'import time; time.sleep(60)'], name='sleeper')
    quitter = sim.launch([sys.executable, '-c', 'print("bye")'], name='quitter')
    assert quitter.wait(timeout=30.0) == 0
    with pytest.raises(KitError, match='quitter-1 exited with 0:\nbye'):
        quitter.check()
    sim.close()
    assert not sleeper.running
