"""Faults at the node: bad input on every topic, silence, floods, stamps, divergence (docs/faults.md).

The node runs in-process in lockstep (its own context, parameter overrides, an explicit executor)
unless a test needs it alive on its own clock; those start it in a subprocess over real DDS.
Cases already asserted elsewhere (test/ros/test_node.py, test_process.py) are not repeated.
"""

from __future__ import annotations

import math
import time
from typing import Any

import pytest
from rclpy.parameter import Parameter

from crane_wind_sim.core import DivergenceError, IntegrationError
from crane_wind_sim.core.divergence import kinetic_energy_bound
from crane_wind_sim.core.inputs import ABSURD_WIND
from crane_wind_sim.core.kernel import MIN_TIP_HEIGHT
from crane_wind_sim.messages import interface
from crane_wind_sim.ros import node as node_module
from crane_wind_sim.ros.diagnostics import Level
from crane_wind_sim.testing.messages import stamp_ns, wind_speed, wind_velocity

from ..ros.support import BEST_EFFORT, RELIABLE_WIND, TOPIC, all_finite, probing, running, send, step
from .support import (
    DIAGNOSTICS,
    STARTUP_S,
    commands,
    diagnostic_seen,
    joint_command,
    latest_statuses,
    node_process,
    reset,
    status,
)

LOCKSTEP = {'lockstep': True, **RELIABLE_WIND}
DT_NS = 10_000_000
WIND = 'crane_wind_sim: wind input wind'
INTEGRATOR = 'crane_wind_sim: integrator'


def listen_outputs(h: Any) -> None:
    """Collect every output topic."""
    for t in interface.OUTPUTS.values():
        h.listen(interface.resolve(t.name), t.msgtype)


OUTPUT_NAMES = [interface.resolve(t.name) for t in interface.OUTPUTS.values()]


def wait_outputs(h: Any, count: int) -> None:
    """Spin until every output topic has count messages."""
    h.wait_for(lambda: all(len(h.received[t]) >= count for t in OUTPUT_NAMES), what=f'{count} messages on every output')


def outputs_finite(h: Any) -> bool:
    """Return whether every number received on the outputs is finite."""
    return all(all_finite(h.received[interface.resolve(t.name)]) for t in interface.OUTPUTS.values())


def load_wind(h: Any) -> tuple[float, float, float]:
    """Return the last load/wind received."""
    v = h.received['/load/wind'].messages[-1].vector
    return (v.x, v.y, v.z)


# Bad values on every input topic, beyond test/ros/test_node.py's BAD ------------------------------

MORE_BAD = [
    ('wind_velocity', wind_velocity(-math.inf, 0.0, 0.0), 'wind velocity is not finite: [-inf, 0.0, 0.0]'),
    ('wind_velocity', wind_velocity(0.0, 0.0, 151.0), 'wind speed 151 m/s is absurd (limit 150 m/s)'),
    ('wind_velocity', wind_velocity(3.0, 0.0, 0.0, frame_id='base_link'), "wind velocity in frame 'base_link'; expected 'world'"),
    ('wind_speed', wind_speed(-math.inf), 'wind speed is not finite: -inf'),
    ('wind_speed', wind_speed(150.5), 'wind speed 150.5 m/s is absurd (limit 150 m/s)'),
    ('joint_commands', joint_command(['slew', 'luff'], position=[0.1]), 'joint_commands has 2 names but 1 position and 0 velocity entries'),
    ('joint_commands', joint_command(['slew'], position=[0.1, 0.2]), 'joint_commands has 1 names but 2 position and 0 velocity entries'),
    ('joint_commands', joint_command(['slew', 'slew'], velocity=[0.1, 0.2]), "joint_commands names a joint twice: ['slew', 'slew']"),
    ('joint_commands', joint_command(['luff'], position=[0.5], velocity=[0.01]),
     'joint_commands luff has both a position and a velocity; give one, NaN for the other'),
    ('joint_commands', joint_command(['winch'], velocity=[-math.inf]), 'joint_commands winch is infinite'),
    ('joint_commands', joint_command(['Slew'], velocity=[0.1]), "unknown joint(s) ['Slew']"),
    ('commands', commands([0.1, 0.0, 0.0, 0.0, 0.0]), '~/commands has 5 entries, expected 4'),
    ('commands', commands([]), '~/commands has 0 entries, expected 4'),
    ('commands', commands([0.0, 0.0, 0.0, -math.inf]), '~/commands winch velocity is not finite: -inf'),
]


@pytest.mark.parametrize(('key', 'msg', 'reason'), MORE_BAD, ids=[f'{k}-{i}' for i, (k, _, _) in enumerate(MORE_BAD)])
def test_bad_value_is_refused_whole_and_the_held_input_stays(ros_domain_id: int, key: str, msg: Any, reason: str) -> None:
    """A bad message is counted and named on its topic; the input held before it stays in force."""
    with running(LOCKSTEP, ros_domain_id) as h:
        listen_outputs(h)
        send(h, 'wind_velocity', wind_velocity(6.0, 2.0, 0.0))
        send(h, 'joint_commands', joint_command(['slew'], velocity=[0.1]))
        step(h)
        held = h.node.simulation.input_status().command_modes
        send(h, key, msg)
        (response,) = step(h)
        assert response.success
        counts = h.node.counts()[key]
        assert counts.bad == 1
        assert reason in counts.last_error, counts.last_error
        assert h.node.simulation.input_status().command_modes == held
        wait_outputs(h, 2)
        assert load_wind(h) == (6.0, 2.0, 0.0)
        assert outputs_finite(h)
        diag = status(h, 'wind input wind' if key.startswith('wind') else 'commands')
        assert diag.level == Level.WARN
        assert f'1 bad on {counts.topic} (last: {counts.last_error})' in diag.message


def test_negative_and_absurd_commands_are_clamped_and_reported(ros_domain_id: int) -> None:
    """Negative or absurd targets and speeds act clamped to the limits, each reported with both values."""
    with running({**LOCKSTEP, 'command_interface': 'position'}, ros_domain_id) as h:
        listen_outputs(h)
        send(h, 'joint_commands', joint_command(['winch', 'slew'], velocity=[-1e300, 1e300]))
        send(h, 'commands', commands([-1e9, -50.0, 1e300, -1e300]))  # position targets
        step(h)
        counts = h.node.counts()
        assert counts['joint_commands'].clamped == 2
        assert counts['joint_commands'].last_warning == 'slew velocity command 1e+300 clamped to 0.3'
        assert counts['commands'].clamped == 4
        assert counts['commands'].last_warning == 'winch position command -1e+300 clamped to 0.1'
        assert status(h, 'commands').level == Level.WARN
        assert h.node.simulation.input_status().command_modes == ('position',) * 4
        wait_outputs(h, 1)
        assert outputs_finite(h)


def test_negative_wind_components_are_a_wind_towards_minus_x(ros_domain_id: int) -> None:
    """Negative components are a direction, not a fault: the wind blows towards -x, -y."""
    with running(LOCKSTEP, ros_domain_id) as h:
        listen_outputs(h)
        send(h, 'wind_velocity', wind_velocity(-12.0, -5.0, 0.0))
        step(h)
        wait_outputs(h, 1)
        assert load_wind(h) == (-12.0, -5.0, 0.0)
        force = h.received['/load/wind_force'].messages[-1].wrench.force
        assert force.x < 0.0 and force.y < 0.0
        assert h.node.counts()['wind_velocity'].bad == 0


def test_out_of_order_stamps_apply_in_arrival_order(ros_domain_id: int) -> None:
    """Header stamps are not used: the message that arrived last is held, whatever its stamp."""
    with running(LOCKSTEP, ros_domain_id) as h:
        listen_outputs(h)
        send(h, 'wind_velocity', wind_velocity(9.0, 0.0, 0.0, stamp=5 * 10**9))
        send(h, 'wind_velocity', wind_velocity(4.0, 0.0, 0.0, stamp=1 * 10**9))  # stamped earlier
        send(h, 'joint_commands', joint_command(['slew'], velocity=[0.2], time_ns=7 * 10**9))
        send(h, 'joint_commands', joint_command(['slew'], velocity=[-0.1], time_ns=2 * 10**9))
        step(h)
        send(h, 'wind_velocity', wind_velocity(7.0, 0.0, 0.0, stamp=10**15))  # far in the future
        step(h)
        wait_outputs(h, 2)
        winds = [m.vector.x for m in h.received['/load/wind'].messages]
        assert winds == [4.0, 7.0]
        joints = h.received['/joint_states'].messages
        assert joints[-1].velocity[0] < 0.0  # slewing at the later-arrived -0.1 rad/s
        assert [stamp_ns(m) for m in joints] == [DT_NS, 2 * DT_NS]  # outputs in sim time all the same
        assert h.node.counts()['wind_velocity'].bad == 0


# Anemometer silence and recovery -----------------------------------------------------------


@pytest.mark.parametrize('policy', ['hold', 'zero'])
def test_anemometer_silence_goes_stale_and_recovers(ros_domain_id: int, policy: str) -> None:
    """Silent past wind.timeout: STALE on /diagnostics and the stale policy applied; a message: OK again."""
    params = {**LOCKSTEP, 'wind.timeout': 0.05, 'wind.stale_policy': policy, 'diagnostics_rate_hz': 50.0}
    with running(params, ros_domain_id) as h:
        listen_outputs(h)
        diagnostics = h.listen('/diagnostics', DIAGNOSTICS)
        send(h, 'wind_speed', wind_speed(8.0))
        step(h)
        h.wait_for(diagnostic_seen(diagnostics, WIND, lambda lv, msg, _: lv == Level.OK and msg == 'OK, 8 m/s'),
                what='wind OK on /diagnostics')
        step(h, 6)  # t = 0.07 s: the reading of t = 0 is 0.07 s old
        h.wait_for(diagnostic_seen(diagnostics, WIND,
                                lambda lv, msg, v: lv == Level.STALE and msg == 'STALE: last message 0.07 s ago'
                                and v['stale'] == 'true'),
                what='wind STALE on /diagnostics')
        got = latest_statuses(diagnostics)
        limits = got['crane_wind_sim: wind limits']
        assert limits[0] == Level.STALE
        assert limits[1].startswith('no fresh wind measurement (last: ')
        wait_outputs(h, 7)
        winds = [m.vector.x for m in h.received['/load/wind'].messages]
        # Stale from t = 0.06 s on (age > 0.05 s): the tick ending at 0.07 s is the first under the policy.
        assert winds[:6] == [8.0] * 6
        assert winds[6] == (8.0 if policy == 'hold' else 0.0)

        send(h, 'wind_speed', wind_speed(5.0))
        step(h)
        h.wait_for(diagnostic_seen(diagnostics, WIND, lambda lv, msg, _: lv == Level.OK and msg == 'OK, 5 m/s'),
                what='wind OK again on /diagnostics')
        wait_outputs(h, 8)
        assert load_wind(h) == (5.0, 0.0, 0.0)
        assert outputs_finite(h)


# Floods -------------------------------------------------------------------------------------


def test_queue_overflow_drops_the_oldest_and_counts_them(ros_domain_id: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """A 10 kHz burst between two ticks past the input queue: the oldest dropped and counted, the newest wins."""
    monkeypatch.setattr(node_module, 'QUEUE_SIZE', 50)
    params = {**LOCKSTEP, 'qos_overrides./joint_commands.subscription.depth': 1000}
    with running(params, ros_domain_id) as h:
        pub = h.publisher(TOPIC['joint_commands'], 'sensor_msgs/msg/JointState')
        sent = 300
        start = time.perf_counter()
        for k in range(sent):  # the newest of all slews backwards, every other one forwards
            v = -0.3 if k == sent - 1 else k * 1e-3
            pub.publish(interface.serialize(joint_command(['slew'], velocity=[v])))
            while time.perf_counter() < start + (k + 1) * 1e-4:  # 10 kHz
                pass
        h.wait_for(lambda: h.node.counts()['joint_commands'].received == sent, what='every command')
        counts = h.node.counts()['joint_commands']
        assert counts.dropped == sent - 50
        (response,) = step(h)
        assert response.success
        assert h.node.simulation.snapshot().joint_velocities[0] < 0.0  # the newest is in force
        values = dict(status(h, 'commands').values)
        assert values['joint_commands dropped'] == str(sent - 50)
        assert values['joint_commands received'] == str(sent)


def test_wind_velocity_flood_at_10khz_leaves_the_node_running(ros_domain_id: int) -> None:
    """10 kHz of good and bad wind vectors at a live node: it keeps ticking, counts them, publishes no NaN."""
    node = node_process({'diagnostics_rate_hz': 4.0})
    try:
        with probing(ros_domain_id) as h:
            pose = h.listen('/load/pose', 'geometry_msgs/msg/PoseStamped')
            wind = h.listen('/load/wind', 'geometry_msgs/msg/Vector3Stamped')
            diagnostics = h.listen('/diagnostics', DIAGNOSTICS)
            h.wait_for(lambda: len(pose) > 5, timeout=STARTUP_S, what='the node ticking')
            pub = h.publisher(TOPIC['wind_velocity'], 'geometry_msgs/msg/Vector3Stamped', BEST_EFFORT)
            payloads = [interface.serialize(m) for m in (
                wind_velocity(6.0, 0.0, 0.0), wind_velocity(math.nan, 0.0, 0.0), wind_velocity(1e6, 0.0, 0.0),
                wind_velocity(0.0, math.inf, 0.0), wind_velocity(2.0, 0.0, 0.0, frame_id='map'),
            )]
            after = interface.serialize(wind_velocity(3.0, 0.0, 0.0))
            sent, start = 0, time.perf_counter()
            before = len(pose)
            while sent < 5000:
                pub.publish(payloads[sent % len(payloads)])
                sent += 1
                if sent % 200 == 0:
                    h.spin(0.0)
                while time.perf_counter() < start + sent * 1e-4:
                    pass

            def reported() -> bool:
                w = latest_statuses(diagnostics).get(WIND, (0, '', {}))[2]
                return int(w.get('wind/velocity bad', 0)) > 0
            h.wait_for(reported, what='the bad wind vectors on /diagnostics')
            h.wait_for(lambda: len(pose) > before + 30, what='ticks after the flood')
            level, message, values = latest_statuses(diagnostics)[WIND]
            assert int(values['wind/velocity received']) > 0
            assert any(text in values['wind/velocity last error'] for text in ('not finite', 'absurd', "frame 'map'"))
            assert all_finite(pose)
            assert all_finite(wind)

            def applied() -> bool:  # a good reading after the flood is in force at once (best effort: resent)
                pub.publish(after)
                h.spin(0.01)
                return wind.messages[-1].vector.x == 3.0

            h.wait_for(applied, what='a good reading after the flood in force')
            assert latest_statuses(diagnostics)[INTEGRATOR][0] in (Level.OK, Level.WARN)  # WARN: overruns on 2 cores
    finally:
        code, err = node.stop()
    assert code == 0, err
    assert 'Traceback' not in err


# Numerical divergence -----------------------------------------------------------------------

STIFF = {**LOCKSTEP, 'rope.model': 'elastic', 'rope.stiffness': 1.0e12, 'diagnostics_rate_hz': 50.0}
"""A steel-bar rope: fine at the default tolerances, an explicit integrator's blow-up at loose ones."""


def test_divergence_halts_on_the_last_good_state_until_reset(ros_domain_id: int) -> None:
    """An energy blow-up is refused at its tick: ERROR naming it, nothing more published, ~/reset recovers."""
    with running(STIFF, ros_domain_id) as h:
        node = h.node
        listen_outputs(h)
        odom = h.received['/load/odom']
        diagnostics = h.listen('/diagnostics', DIAGNOSTICS)
        send(h, 'wind_speed', wind_speed(20.0))
        assert all(r.success for r in step(h, 3))
        # Valid runtime values, an extreme combination: tolerances far too loose for this rope.
        results = node.set_parameters([Parameter('integrator.rtol', value=0.1), Parameter('integrator.atol', value=0.1)])
        assert all(r.successful for r in results)
        responses = []
        for _ in range(200):
            (r,) = step(h)
            responses.append(r)
            if not r.success:
                break
        failed = responses[-1]
        assert not failed.success, 'no divergence in 200 ticks'
        assert failed.message.startswith('diverged: energy blow-up at t = ')
        assert 'J above the bound' in failed.message and failed.message.endswith('; ~/reset to recover')
        good_ticks = 3 + len(responses) - 1
        held = node.simulation.time_ns
        assert held == good_ticks * DT_NS  # the state of the last good tick is kept
        # Halted: no tick, no output, the same answer, until ~/reset.
        (again,) = step(h)
        assert not again.success and again.message == failed.message
        assert node.simulation.time_ns == held
        h.wait_for(diagnostic_seen(diagnostics, INTEGRATOR,
                                lambda lv, msg, v: lv == Level.ERROR and msg.startswith('diverged: energy blow-up')
                                and msg.endswith('holding the last good state') and v['failed ticks'] == '1'),
                what='ERROR on /diagnostics')
        wait_outputs(h, good_ticks)
        for _ in range(20):
            h.spin(0.005)
        assert len(odom) == good_ticks
        assert outputs_finite(h)
        bound = kinetic_energy_bound(node.simulation.params, max_wind=ABSURD_WIND, min_tip_height=MIN_TIP_HEIGHT)
        for m in h.received['/load/odom'].messages:
            v = m.twist.twist.linear
            assert 0.5 * 1200.0 * (v.x**2 + v.y**2 + v.z**2) < bound

        assert reset(h).success
        node.set_parameters([Parameter('integrator.rtol', value=1e-8), Parameter('integrator.atol', value=1e-10)])
        assert all(r.success for r in step(h, 2))
        assert node.simulation.time_ns == 2 * DT_NS
        h.wait_for(diagnostic_seen(diagnostics, INTEGRATOR, lambda lv, msg, _: lv == Level.OK), what='OK after the reset')
        wait_outputs(h, good_ticks + 2)
        assert [stamp_ns(m) for m in h.received['/load/pose'].messages[-2:]] == [DT_NS, 2 * DT_NS]


def test_non_finite_state_halts_and_names_it(ros_domain_id: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """A NaN out of the integrator is refused at its tick, named, never published; ~/reset recovers."""
    with running({**LOCKSTEP, 'diagnostics_rate_hz': 50.0}, ros_domain_id) as h:
        node = h.node
        listen_outputs(h)
        step(h, 2)

        def nan_tick(*args: object, **kwargs: object) -> None:
            msg = 'non-finite state at t = 0.0312 s (step 0.00113 s)'
            raise DivergenceError(msg)

        monkeypatch.setattr(node.simulation, 'advance', nan_tick)  # the node's tick
        (r,) = step(h)
        assert not r.success
        assert r.message == 'diverged: non-finite state at t = 0.0312 s (step 0.00113 s); ~/reset to recover'
        assert status(h, 'integrator').level == Level.ERROR
        assert status(h, 'integrator').message == f'{r.message}; holding the last good state'
        monkeypatch.undo()
        (still,) = step(h)
        assert not still.success  # halted until ~/reset, even though the core would step again
        assert reset(h).success
        assert step(h)[0].success
        wait_outputs(h, 3)
        assert outputs_finite(h)
        assert isinstance(DivergenceError('x'), IntegrationError)
