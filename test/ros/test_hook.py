"""The node with a hook block: hook/pose and sling/tension published, and a live run that replays exactly."""

from __future__ import annotations

from typing import Any

import numpy as np

from crane_wind_sim import config
from crane_wind_sim.core.snapshot import records
from crane_wind_sim.messages import interface

from .support import RELIABLE_WIND, running, send, step, write_received

T = interface.TYPESTORE.types
HOOK = {'hook.mass': 80.0, 'sling.length': 1.5, 'hook.size': 0.3}


def _speed(value: float) -> Any:
    return T['std_msgs/msg/Float64'](data=value)


def _slew(speed: float) -> Any:
    header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id='')
    return T['sensor_msgs/msg/JointState'](header=header, name=['slew'], position=np.array([np.nan]),
                                           velocity=np.array([speed]), effort=np.zeros(0))


def test_a_run_with_a_hook_block_publishes_it_and_replays_exactly(ros_domain_id: int, tmp_path) -> None:
    """Wind and a slew with a hook block: the hook outputs are the node's record; the recording re-simulates to the bit."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from crane_wind_sim.bag.validate import validate

    latched = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    params = {'lockstep': True, **RELIABLE_WIND, **HOOK}
    applied = {k: (interface.resolve(t.name, node=config.NODE_NAME), t.msgtype) for k, t in interface.APPLIED.items()}
    outputs = {**interface.OUTPUTS, **interface.HOOK_OUTPUTS}
    with running(params, ros_domain_id) as h:
        assert list(h.node._publishers_by_key) == list(outputs)
        for t in outputs.values():
            h.listen(interface.resolve(t.name), t.msgtype)
        for topic, msgtype in applied.values():
            h.listen(topic, msgtype, latched)
        step(h, 3)
        send(h, 'wind_speed', _speed(14.0))
        send(h, 'joint_commands', _slew(0.3))
        step(h, 30)
        hook = h.received[interface.resolve(interface.HOOK_OUTPUTS['hook_pose'].name)]
        sling = h.received[interface.resolve(interface.HOOK_OUTPUTS['sling_tension'].name)]
        h.wait_for(lambda: len(hook) >= 33 and len(sling) >= 33, what='33 hook poses and sling tensions')
        rec = records(h.node.simulation.snapshot_row())
        last = hook.messages[-1].pose.position
        assert [last.x, last.y, last.z] == rec['hook_position'].tolist()
        force = sling.messages[-1].wrench.force
        assert [force.x, force.y, force.z] == rec['sling_force'].tolist()
        assert abs(force.x) + abs(force.y) > 1.0  # the wind leans the sling
        bag = write_received(h, tmp_path / 'applied',
                             [*applied.values(), *((interface.resolve(t.name), t.msgtype) for t in outputs.values())])
    report = validate(bag)
    assert report.time_base == 'applied'
    assert report.reproduced, [q for q in report.quantities if q.max > 0.0]
    assert all(q.max == 0.0 for q in report.quantities)


def test_a_node_without_a_hook_block_has_no_hook_outputs(ros_domain_id: int) -> None:
    """By default the node's publishers are OUTPUTS alone."""
    with running({'lockstep': True}, ros_domain_id) as h:
        assert list(h.node._publishers_by_key) == list(interface.OUTPUTS)
