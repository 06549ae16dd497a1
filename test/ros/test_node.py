"""In-process tests of the node: its own context per test, parameter overrides, an explicit executor."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest
from rclpy.parameter import Parameter
from std_srvs.srv import SetBool, Trigger

from crane_wind_sim import config
from crane_wind_sim.core import ParameterError, Simulation
from crane_wind_sim.messages import cdr, interface
from crane_wind_sim.ros.diagnostics import Level
from crane_wind_sim.ros.node import CraneSimNode
from crane_wind_sim.scenarios import offline
from crane_wind_sim.stamps import stamp_ns

from .support import RELIABLE_WIND, ROOT, TOPIC, Harness, all_finite, overrides, probing, running, send, step

T = interface.TYPESTORE.types
DT_NS = 10_000_000
LOCKSTEP = {'lockstep': True, **RELIABLE_WIND}


def header(frame: str = ''):
    """Return a header stamped 0."""
    return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=frame)


def wind_speed(v: float):
    """Return a wind/speed message."""
    return T['std_msgs/msg/Float64'](data=v)


def wind_velocity(x: float, y: float, z: float, frame: str = 'world'):
    """Return a wind/velocity message."""
    return T['geometry_msgs/msg/Vector3Stamped'](header=header(frame), vector=T['geometry_msgs/msg/Vector3'](x=x, y=y, z=z))


def joint_command(names: list[str], position: list[float] = (), velocity: list[float] = ()):
    """Return a joint_commands message."""
    return T['sensor_msgs/msg/JointState'](
        header=header(), name=list(names),
        position=np.array(position, dtype=np.float64), velocity=np.array(velocity, dtype=np.float64),
        effort=np.array([], dtype=np.float64),
    )


def commands(values: list[float]):
    """Return a ~/commands message."""
    layout = T['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
    return T['std_msgs/msg/Float64MultiArray'](layout=layout, data=np.array(values, dtype=np.float64))


def listen_outputs(h: Harness) -> None:
    """Collect every output topic."""
    for t in interface.OUTPUTS.values():
        h.listen(interface.resolve(t.name), t.msgtype)


def wait_outputs(h: Harness, count: int) -> None:
    """Spin until every output topic has count messages."""
    h.wait_for(
        lambda: all(len(b) >= count for b in h.received.values()),
        what=f'{count} messages on every output',
    )


def outputs_finite(h: Harness) -> bool:
    """Return whether every number received on the outputs is finite."""
    return all(all_finite(h.received[interface.resolve(t.name)]) for t in interface.OUTPUTS.values())


def status(h: Harness, suffix: str):
    """Return the node's status whose name ends with suffix (without starting a new period)."""
    (s,) = [s for s in h.node.diagnostic_statuses(mark=False) if s.name.endswith(suffix)]
    return s


# Parameters -----------------------------------------------------------------------------


def test_parameters_are_declared_from_the_table(ros_domain_id: int) -> None:
    """Every config parameter is declared with its type, description, range and read-only flag."""
    with running({'load.mass': 900.0}, ros_domain_id) as h:
        node = h.node
        for spec in config.PARAMETERS:
            assert node.has_parameter(spec.name), spec.name
        (d,) = node.describe_parameters(['load.mass'])
        assert d.read_only
        assert d.description == config.SPECS['load.mass'].description
        assert d.floating_point_range[0].to_value == 1.0e7
        assert node.get_parameter('load.mass').value == 900.0
        assert node.simulation.params.load.mass == 900.0
        assert node.has_parameter('qos_overrides./load/pose.publisher.reliability')


@pytest.mark.parametrize(
    ('params', 'match'),
    [
        ({'bogus': 1.0}, "unknown parameter 'bogus'"),
        ({'load.mass': 1200}, r"'load.mass' must be a double"),
        ({'rope.length': 50.0}, 'outside the winch limits'),
        ({'qos_overrides./nowhere.publisher.depth': 3}, r"unknown parameter 'qos_overrides./nowhere.publisher.depth'"),
        ({'anemometers.topics': ['wind/mast'], 'anemometers.types': ['gust'], 'anemometers.heights': [2.0]},
         r'anemometers.types\[0\]'),
    ],
)
def test_bad_parameters_at_start_are_refused(ros_domain_id: int, params: dict[str, Any], match: str) -> None:
    """Unknown names and invalid values stop the node at construction with the name in the error."""
    with probing(ros_domain_id) as h, pytest.raises(ParameterError, match=match):
        CraneSimNode(context=h.context, parameter_overrides=overrides(params))


def test_runtime_changes_are_validated_and_apply_at_the_next_tick(ros_domain_id: int) -> None:
    """A valid change takes effect at the next tick; invalid ones are rejected with a reason."""
    with running(LOCKSTEP, ros_domain_id) as h:
        node = h.node
        (ok,) = node.set_parameters([Parameter('load.drag_coefficient', value=2.0)])
        assert ok.successful
        assert node.simulation.params.load.drag_coefficient == 1.05
        step(h)
        assert node.simulation.params.load.drag_coefficient == 2.0

        rejected = {
            'joints.winch.min': (50.0, 'joints.winch.min = 50.0 is greater than joints.winch.max'),
            'joints.winch.max': (1.0, 'rope.length = 3.0 m lies outside the winch limits'),
            'wind.direction': (math.nan, 'must not be NaN'),
            'air.density': (-1.0, 'out of range'),
            'load.mass': (5.0, 'read-only'),
            'wind.stale_policy': ('freeze', 'must be one of hold, zero'),
        }
        for name, (value, reason) in rejected.items():
            (result,) = node.set_parameters([Parameter(name, value=value)])
            assert not result.successful, name
            assert reason in result.reason, (name, result.reason)
        (wrong_type,) = node.set_parameters([Parameter('air.density', value=1)])
        assert not wrong_type.successful
        assert 'Wrong parameter type' in wrong_type.reason
        step(h)
        assert node.simulation.params.crane.limits[3].min == 0.1
        assert node.get_parameter('joints.winch.min').value == 0.1


def test_runtime_change_over_the_parameter_service(ros_domain_id: int) -> None:
    """A remote set_parameters gets the node's reason back."""
    from rclpy.parameter_client import AsyncParameterClient

    with running(LOCKSTEP, ros_domain_id) as h:
        client = AsyncParameterClient(h.probe, '/crane_wind_sim')
        h.wait_for(client.services_are_ready, what='parameter services')
        future = client.set_parameters([Parameter('joints.luff.max', value=-1.0)])
        h.wait_for(future.done, what='set_parameters')
        (result,) = future.result().results
        assert not result.successful
        assert 'joints.luff.min = 0.0 is greater than joints.luff.max = -1.0' in result.reason


# Lockstep and determinism ---------------------------------------------------------------


def scenario() -> list[offline.InputMessage]:
    """Return inputs on every input topic, at times off the tick grid, clamped commands included."""
    ms = 1_000_000
    return [
        offline.InputMessage(0, 'wind_speed', wind_speed(4.0)),
        offline.InputMessage(35 * ms, 'joint_commands', joint_command(['slew', 'winch'], velocity=[0.2, -0.1])),
        offline.InputMessage(104 * ms, 'wind_speed', wind_speed(9.5)),
        offline.InputMessage(181 * ms, 'wind_velocity', wind_velocity(6.0, -3.0, 0.5)),
        offline.InputMessage(250 * ms, 'commands', commands([0.1, 0.05, 0.01, 0.0])),
        offline.InputMessage(333 * ms, 'wind_speed', wind_speed(14.0)),
        offline.InputMessage(402 * ms, 'joint_commands', joint_command(['luff'], position=[0.6])),
        offline.InputMessage(455 * ms, 'commands', commands([5.0, -5.0, 0.0, 2.0])),  # clamped
        offline.InputMessage(560 * ms, 'wind_speed', wind_speed(2.0)),
    ]


def test_lockstep_matches_offline_exactly(ros_domain_id: int) -> None:
    """The same inputs through the node in lockstep give the offline simulator's bytes, tick by tick."""
    ticks = 70
    inputs = scenario()
    expected: list[dict[str, bytes]] = []
    sim = Simulation(config.to_sim_params({}))
    offline.run(
        sim, inputs, duration_ns=ticks * DT_NS,
        on_tick=lambda s: expected.append({k: interface.serialize(m) for k, m in cdr.output_messages(s).items()}),
    )
    with running(LOCKSTEP, ros_domain_id) as h:
        listen_outputs(h)
        pending = list(inputs)
        for k in range(ticks):
            while pending and pending[0].time_ns <= k * DT_NS:
                item = pending.pop(0)
                send(h, item.key, item.msg)
            (response,) = step(h)
            assert response.success, response.message
            wait_outputs(h, k + 1)
        for key, t in interface.OUTPUTS.items():
            got = h.received[interface.resolve(t.name)]
            assert len(got) == ticks
            for k in range(ticks):
                assert got.raw[k] == expected[k][key], f'{key} differs at tick {k}'
        assert h.node.counts()['commands'].clamped == 3


def test_wind_step_changes_the_force_at_the_next_tick(ros_domain_id: int) -> None:
    """Calm, then a 12 m/s message: the very next tick has the drag force of 12 m/s."""
    with running(LOCKSTEP, ros_domain_id) as h:
        listen_outputs(h)
        step(h, 3)
        send(h, 'wind_speed', wind_speed(12.0))
        step(h)
        wait_outputs(h, 4)
        forces = h.received['/load/wind_force'].messages
        areas = h.received['/load/effective_area'].messages
        winds = h.received['/load/wind'].messages
        assert [f.wrench.force.x for f in forces[:3]] == [0.0, 0.0, 0.0]
        assert (winds[3].vector.x, winds[3].vector.y) == (12.0, 0.0)
        p = config.to_sim_params({})
        expected = 0.5 * p.aero.air_density * p.load.drag_coefficient * areas[3].data * 12.0 * 12.0
        assert forces[3].wrench.force.x == pytest.approx(expected, rel=1e-12)
        assert forces[3].header.stamp.nanosec == 4 * DT_NS


def test_steps_per_call_and_clock(ros_domain_id: int) -> None:
    """One ~/step advances steps_per_call ticks; /clock follows sim time."""
    from rclpy.qos import qos_profile_sensor_data

    with running({**LOCKSTEP, 'steps_per_call': 5, 'publish_clock': True}, ros_domain_id) as h:
        clock = h.listen('/clock', 'rosgraph_msgs/msg/Clock', qos_profile_sensor_data)
        (response,) = step(h)
        assert response.success
        assert response.message == 't = 0.050000000 s'
        h.wait_for(lambda: any(m.clock.nanosec == 5 * DT_NS for m in clock.messages),
                what='/clock at 0.05 s')
        assert h.node.simulation.time_ns == 5 * DT_NS


def test_services_pause_reset_and_refuse_step_outside_lockstep(ros_domain_id: int) -> None:
    """~/pause stops and resumes the timer loop, ~/reset returns to t = 0, ~/step needs lockstep."""
    with running({'real_time_factor': 5.0}, ros_domain_id) as h:
        node = h.node
        h.wait_for(lambda: node.ticks >= 5, what='ticks')
        refused = h.call(Trigger, '/crane_wind_sim/step', Trigger.Request())
        assert not refused.success
        assert 'lockstep' in refused.message
        paused = h.call(SetBool, '/crane_wind_sim/pause', SetBool.Request(data=True))
        assert paused.success
        assert paused.message.startswith('paused')
        held = node.simulation.time_ns
        for _ in range(20):
            h.spin(0.005)
        assert node.simulation.time_ns == held
        assert status(h, 'integrator').values[0] == ('mode', 'paused')
        reset = h.call(Trigger, '/crane_wind_sim/reset', Trigger.Request())
        assert reset.success
        assert node.simulation.time_ns == 0
        h.call(SetBool, '/crane_wind_sim/pause', SetBool.Request(data=False))
        h.wait_for(lambda: node.simulation.time_ns > 0, what='ticks after resuming')


def test_as_fast_as_possible_outruns_real_time(ros_domain_id: int) -> None:
    """real_time_factor 0 runs many ticks per wall second; diagnostics show the achieved factor."""
    import time

    with running({'real_time_factor': 0.0}, ros_domain_id) as h:
        node = h.node  # its loop runs from the start: measure from a mark, not from t = 0
        node.diagnostic_statuses()
        start, sim0 = time.monotonic(), node.simulation.time_ns
        h.wait_for(lambda: node.simulation.time_ns >= sim0 + 2_000_000_000, timeout=20.0, what='2 s of sim time')
        wall = time.monotonic() - start
        values = dict(status(h, 'integrator').values)
        assert values['mode'] == 'as fast as possible'
        assert float(values['real_time_factor achieved']) > 1.5
        assert wall < 2.0 / 1.5


def test_inputs_wait_at_most_about_a_period_for_their_tick(ros_domain_id: int) -> None:
    """In real time an input waits for the next tick only: /diagnostics reports the wait from its
    arrival to the start of the tick that applied it, and its median is under one period (10 ms).

    The median, not the largest: this machine's CPU can be taken away for tens of ms.
    """
    with running({'real_time_factor': 1.0}, ros_domain_id) as h:
        node = h.node
        assert dict(status(h, 'integrator').values)['input wait p50 (ms)'] == 'n/a'  # none yet
        for i in range(20):
            send(h, 'wind_speed', wind_speed(3.0 + i % 2))
            time.sleep(0.0037 * (i % 5))  # arrive at varying phases of the tick
        h.wait_for(lambda: len(node._queue) == 0, what='the inputs to be applied')
        values = dict(status(h, 'integrator').values)
        p50, p99 = float(values['input wait p50 (ms)']), float(values['input wait p99 (ms)'])
        assert 0.0 <= p50 <= 10.0 and p50 <= p99, values


def test_a_fault_in_the_loop_is_reported_and_the_loop_goes_on(ros_domain_id: int) -> None:
    """An unexpected exception in a real-time tick (a bug, not the core's errors) does not end the
    loop's thread: it is counted as a failed tick, named on /diagnostics (ERROR), and once the
    fault is gone ticks go on and the status is OK again."""
    with running({'real_time_factor': 1.0}, ros_domain_id) as h:
        node = h.node
        h.wait_for(lambda: node.ticks >= 2, what='ticks')
        tick = node._tick
        broken = [True]

        def faulty() -> bool:
            if broken[0]:
                raise RuntimeError('a bug in a tick')
            return tick()

        node._tick = faulty
        h.wait_for(lambda: node._failed >= 2, what='failed ticks')  # called again after the pause
        s = status(h, 'integrator')
        assert s.level == Level.ERROR
        assert s.message == 'internal error in the loop: RuntimeError: a bug in a tick; holding the last good state'
        assert node._loop.running
        before = node.ticks
        broken[0] = False
        h.wait_for(lambda: node.ticks >= before + 3, what='ticks after the fault')
        s = status(h, 'integrator')  # WARN at most: the faults' pauses cost ticks (overruns)
        assert s.level != Level.ERROR and 'internal error' not in s.message, s.message


def test_real_time_factor_change_applies_to_the_loop(ros_domain_id: int) -> None:
    """Setting real_time_factor at run time changes the tick period at the next tick."""
    with running({'real_time_factor': 1.0}, ros_domain_id) as h:
        node = h.node
        h.wait_for(lambda: node.ticks >= 2, what='ticks')
        (result,) = node.set_parameters([Parameter('real_time_factor', value=4.0)])
        assert result.successful
        h.wait_for(lambda: node.schedule.period_ns == 2_500_000, what='the tick period to follow')


# Bad inputs -----------------------------------------------------------------------------


BAD = {
    'wind_speed': [
        (wind_speed(math.nan), 'not finite'),
        (wind_speed(math.inf), 'not finite'),
        (wind_speed(-3.0), 'must not be negative'),
        (wind_speed(1e6), 'absurd'),
    ],
    'wind_velocity': [
        (wind_velocity(math.nan, 0.0, 0.0), 'not finite'),
        (wind_velocity(0.0, math.inf, 0.0), 'not finite'),
        (wind_velocity(1e6, 0.0, 0.0), 'absurd'),
        (wind_velocity(1.0, 0.0, 0.0, 'map'), "frame 'map'"),
    ],
    'joint_commands': [
        (joint_command(['jib'], velocity=[0.1]), "unknown joint(s) ['jib']"),
        (joint_command(['slew', 'luff'], velocity=[0.1]), '2 names but 0 position and 1 velocity'),
        (joint_command(['slew'], velocity=[math.nan]), 'neither a finite position nor a finite velocity'),
        (joint_command(['winch'], position=[math.inf]), 'infinite'),
        (joint_command([], velocity=[]), 'names no joint'),
    ],
    'commands': [
        (commands([0.1, 0.1, 0.1]), 'has 3 entries, expected 4'),
        (commands([0.1, math.nan, 0.0, 0.0]), 'telescope velocity is not finite'),
        (commands([math.inf, 0.0, 0.0, 0.0]), 'not finite'),
    ],
}


def test_bad_input_on_every_topic_is_counted_and_named(ros_domain_id: int) -> None:
    """Every kind of bad message is refused, counted per topic, named in diagnostics; no NaN goes out."""
    with running(LOCKSTEP, ros_domain_id) as h:
        listen_outputs(h)
        send(h, 'wind_speed', wind_speed(11.0))
        ticks = 1
        step(h)
        for key, cases in BAD.items():
            for msg, reason in cases:
                send(h, key, msg)
                (response,) = step(h)
                ticks += 1
                assert response.success
                counts = h.node.counts()[key]
                assert reason in counts.last_error, (key, counts.last_error)
            assert h.node.counts()[key].bad == len(cases)
        # Commands beyond the limits are clamped, applied and reported.
        send(h, 'joint_commands', joint_command(['slew', 'winch'], velocity=[5.0, -9.0]))
        send(h, 'commands', commands([1.0, 1.0, 1.0, 1.0]))
        step(h)
        ticks += 1
        # Bytes that are no message at all.
        h.publish_raw(TOPIC['wind_speed'], 'std_msgs/msg/Float64', b'\x00\x01\x00\x00\x07')
        h.wait_for(lambda: h.node.counts()['wind_speed'].bad == len(BAD['wind_speed']) + 1, what='the malformed message')
        assert 'malformed std_msgs/msg/Float64' in h.node.counts()['wind_speed'].last_error
        step(h)
        ticks += 1
        wait_outputs(h, ticks)
        assert outputs_finite(h)
        assert h.node.simulation.input_status().command_modes == ('velocity', 'velocity', 'velocity', 'velocity')
        counts = h.node.counts()
        assert counts['joint_commands'].clamped == 2
        assert counts['commands'].clamped == 4
        assert counts['joint_commands'].last_warning == 'winch velocity command -9 clamped to -0.3'

        winds = status(h, 'wind input wind')
        assert winds.level == Level.WARN
        assert 'bad on wind/speed' in winds.message
        assert 'bad on wind/velocity' in winds.message
        assert dict(winds.values)['wind/speed bad'] == str(len(BAD['wind_speed']) + 1)
        cmd = status(h, 'commands')
        assert cmd.level == Level.WARN
        assert 'bad on joint_commands' in cmd.message
        assert 'bad on ~/commands' in cmd.message
        assert 'clamped on ~/commands' in cmd.message
        limits = status(h, 'wind limits')  # the default 1.2 t box may be lifted up to 7.4 m/s
        assert limits.level == Level.ERROR
        assert limits.message.startswith('11 m/s: restricted; above the EN 13000 permissible 7.')
        h.node.diagnostic_statuses()
        assert status(h, 'wind input wind').level == Level.OK


def test_integration_failure_keeps_the_last_good_state(ros_domain_id: int) -> None:
    """A tick the integrator cannot do is reported as ERROR, publishes nothing and keeps the state."""
    with running(LOCKSTEP, ros_domain_id) as h:
        listen_outputs(h)
        step(h, 2)
        wait_outputs(h, 2)
        node = h.node
        node.set_parameters([
            Parameter('integrator.max_steps_per_tick', value=1),
            Parameter('integrator.rtol', value=1e-14),
            Parameter('integrator.atol', value=1e-16),
        ])
        send(h, 'wind_velocity', wind_velocity(30.0, 20.0, 5.0))
        (response,) = step(h)
        assert not response.success
        assert 'integration failed' in response.message
        assert node.simulation.time_ns == 2 * DT_NS
        integrator = status(h, 'integrator')
        assert integrator.level == Level.ERROR
        assert 'holding the last good state' in integrator.message
        node.set_parameters([Parameter('integrator.max_steps_per_tick', value=10000)])
        (response,) = step(h)
        assert response.success
        wait_outputs(h, 3)
        assert len(h.received['/load/pose']) == 3
        assert status(h, 'integrator').level == Level.OK


def test_further_anemometers_are_fused_by_the_strongest_fresh_reading(ros_domain_id: int) -> None:
    """A mast anemometer and the default input: the faster fresh one wins; a silent one goes STALE."""
    params = {
        **LOCKSTEP,
        'anemometers.topics': ['wind/mast'],
        'anemometers.types': ['velocity'],
        'anemometers.heights': [20.0],
        'qos_overrides./wind/mast.subscription.reliability': 'reliable',
        'wind.timeout': 0.05,
    }
    with running(params, ros_domain_id) as h:
        node = h.node
        assert status(h, 'wind input wind').level == Level.OK  # optional while anemometers are in use
        h.publish('/wind/mast', wind_velocity(0.0, 8.0, 0.0))
        h.wait_for(lambda: node.counts()['anemometer:0'].received == 1, what='the mast reading')
        send(h, 'wind_speed', wind_speed(5.0))
        step(h)
        assert node.simulation.snapshot().wind == (0.0, 8.0, 0.0)
        step(h, 6)  # both readings are now older than 0.05 s
        assert status(h, 'wind input wind/mast').level == Level.STALE
        send(h, 'wind_speed', wind_speed(6.0))
        step(h)
        assert node.simulation.snapshot().wind == (6.0, 0.0, 0.0)
        assert 'm/s: normal work' in status(h, 'wind limits').message  # the 3 s gust, 6 to 8 m/s
        h.publish('/wind/mast', wind_velocity(0.0, 1e6, 0.0))
        h.wait_for(lambda: node.counts()['anemometer:0'].received == 2, what='the absurd mast reading')
        step(h)
        assert 'absurd' in node.counts()['anemometer:0'].last_error
        assert 'bad on wind/mast' in status(h, 'wind input wind/mast').message


def test_markers_are_sent_at_their_sim_time_rate(ros_domain_id: int) -> None:
    """~/markers goes out on the first tick, then once per 1/markers.rate_hz of sim time."""
    with running({**LOCKSTEP, 'markers.rate_hz': 25.0}, ros_domain_id) as h:
        box = h.listen('/crane_wind_sim/markers', 'visualization_msgs/msg/MarkerArray')
        step(h, 10)
        h.wait_for(lambda: len(box) >= 3, what='three marker arrays')
        arrays = h.received['/crane_wind_sim/markers'].messages
        stamps = [a.markers[0].header.stamp.nanosec for a in arrays]
        assert stamps == [10_000_000, 40_000_000, 80_000_000]
        step(h)  # t = 0.11 s: still in the period of 0.08 s
        for _ in range(20):
            h.spin(0.005)
        assert len(box) == 3


@pytest.mark.parametrize('name', ['paper_crane.yaml', 'paper_wind_tunnel.yaml'])
def test_shipped_parameter_files_start_the_node(ros_domain_id: int, name: str) -> None:
    """The parameter files in msg_config/ are accepted as they are."""
    values = config.read_param_file(ROOT / 'msg_config' / name)
    with running({**values, 'lockstep': True}, ros_domain_id) as h:
        (response,) = step(h)
        assert response.success
        assert h.node.simulation.params == config.to_sim_params(values)


# What the node applied ------------------------------------------------------------------


def test_applied_inputs_are_sent_where_they_change_and_replay_exactly(ros_domain_id: int, tmp_path) -> None:
    """~/applied/* say, stamped with the tick that first takes it, what the physics took; replayed, the run is the same.

    Clamping, a position target, the dead-man timeout, stale wind under the zero policy and a
    runtime change all show up at their ticks; a bag of what the node sent re-simulates to the bit.
    """
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from crane_wind_sim.bag import BagWriter
    from crane_wind_sim.bag.validate import validate

    latched = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    params = {**LOCKSTEP, 'commands.timeout': 0.1, 'wind.timeout': 0.15, 'wind.stale_policy': 'zero'}
    applied = {k: (interface.resolve(t.name, node=config.NODE_NAME), t.msgtype) for k, t in interface.APPLIED.items()}
    with running(params, ros_domain_id) as h:
        listen_outputs(h)
        for topic, msgtype in applied.values():
            h.listen(topic, msgtype, latched)
        step(h, 2)
        send(h, 'commands', commands([5.0, 0.05, 0.0, 0.0]))  # slew clamped to its top speed
        send(h, 'wind_speed', wind_speed(7.0))
        step(h, 3)  # ticks 2-4
        send(h, 'joint_commands', joint_command(['luff'], position=[0.6]))
        (ok,) = h.node.set_parameters([Parameter('air.density', value=1.4)])
        assert ok.successful
        step(h, 25)  # ticks 5-29: the velocity commands time out after 0.12 s, the wind after 0.17 s
        h.wait_for(lambda: len(h.received[applied['joint_commands'][0]]) >= 4, what='four applied joint messages')
        pose = h.received[interface.resolve(interface.OUTPUTS['pose'].name)]
        h.wait_for(lambda: len(pose) >= 30, what='30 poses')

        def stamped(key: str) -> list[tuple[int, Any]]:
            topic, msgtype = applied[key]
            msgs = h.received[topic].messages
            return [(stamp_ns(m.stamp if key == 'parameters' else m.header.stamp), m) for m in msgs]

        joints = stamped('joint_commands')
        assert [t for t, _ in joints] == [0, 2 * DT_NS, 5 * DT_NS, 13 * DT_NS]
        assert list(joints[0][1].velocity) == [0.0] * 4 and all(math.isnan(x) for x in joints[0][1].position)
        top = config.to_sim_params({}).crane.limits[0].max_velocity
        assert list(joints[1][1].velocity) == [top, 0.05, 0.0, 0.0]  # after clamping
        luff = joints[2][1]
        assert math.isnan(luff.velocity[2]) and luff.position[2] == 0.6
        assert list(joints[3][1].velocity)[:2] == [0.0, 0.0]  # the dead-man timeout, 0.1 s after 0.02 s
        winds = stamped('wind')
        assert [(t, m.vector.x) for t, m in winds] == [(0, 0.0), (2 * DT_NS, 7.0), (18 * DT_NS, 0.0)]
        events = stamped('parameters')
        recorded = [s for s in config.PARAMETERS if not s.unrecorded(s.default)]  # quiet ones at default left out
        assert events[0][0] == 0 and len(events[0][1].new_parameters) == len(recorded)
        assert [(t, [p.name for p in m.changed_parameters]) for t, m in events[1:]] == [(5 * DT_NS, ['air.density'])]

        bag = tmp_path / 'applied'
        with BagWriter(bag) as writer:
            topics = [*applied.values(), *((interface.resolve(t.name), t.msgtype) for t in interface.OUTPUTS.values())]
            for topic, msgtype in topics:
                writer.add_topic(topic, msgtype)
            for topic, _ in topics:
                for i, data in enumerate(h.received[topic].raw):
                    writer.write_raw(topic, i, data)
    report = validate(bag)
    assert report.time_base == 'applied'
    assert report.parameter_changes == 1
    assert report.reproduced, [q for q in report.quantities if q.max > 0.0]
    assert all(q.max == 0.0 for q in report.quantities)
def test_load_moment_on_diagnostics_follows_the_chart_parameters(ros_domain_id: int) -> None:
    """The load-moment status is the core's load_moment of the last state; a new chart applies, a bad one is refused."""
    from crane_wind_sim.core.safety import load_moment

    with running(LOCKSTEP, ros_domain_id) as h:
        node = h.node
        step(h, 3)
        snap = node.simulation.snapshot()
        lift = config.to_lift_params(config.defaults())
        expected = load_moment(snap.position, snap.tension, lift.chart, gravity=lift.gravity)
        lm = status(h, 'load moment')
        assert lm.level == Level.OK and lm.message == expected.message
        assert float(dict(lm.values)['utilisation (%)']) == pytest.approx(expected.utilisation, rel=1e-3)
        # 1200 kg against a chart of 1250 kg at every radius: 96 % (WARN); 1000 kg: 120 % (ERROR).
        for rated, level in ((1250.0, Level.WARN), (1000.0, Level.ERROR)):
            (ok,) = node.set_parameters([Parameter('safety.load_chart.rated_loads', value=[rated] * 11)])
            assert ok.successful
            step(h)
            assert status(h, 'load moment').level == level
        (bad,) = node.set_parameters([Parameter('safety.load_chart.radii', value=[1.0, 2.0])])
        assert not bad.successful and 'got 2 and 11' in bad.reason


def test_reset_drops_the_applied_history_a_late_recorder_would_get(ros_domain_id: int) -> None:
    """After ~/reset a subscriber that joins late gets the new run's applied inputs alone, from t = 0."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    latched = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    topic = interface.resolve(interface.APPLIED['joint_commands'].name, node=config.NODE_NAME)
    with running(LOCKSTEP, ros_domain_id) as h:
        step(h, 2)
        send(h, 'joint_commands', joint_command(['slew'], velocity=[0.1]))
        step(h, 3)  # the old run: applied at 0 and at 0.02 s
        assert h.call(Trigger, '/crane_wind_sim/reset', Trigger.Request()).success
        step(h, 1)  # the new run's first tick
        late = h.listen(topic, interface.APPLIED['joint_commands'].msgtype, latched)
        h.wait_for(lambda: len(late) >= 1, what='the new run on a late subscriber')
        for _ in range(20):
            h.spin(0.01)
        msgs = late.messages
        assert [(m.header.stamp.sec, m.header.stamp.nanosec, list(m.velocity)) for m in msgs] == [(0, 0, [0.0] * 4)]
