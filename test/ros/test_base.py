"""The node on a moving base: base/acceleration in, ~/applied/base_acceleration out, and an exact replay."""

from __future__ import annotations

from typing import Any

from crane_wind_sim import config
from crane_wind_sim.messages import interface
from crane_wind_sim.stamps import stamp_ns

from .support import RELIABLE_WIND, running, send, step, write_received

T = interface.TYPESTORE.types
DT_NS = 10_000_000


def base_acceleration(x: float, y: float, z: float, frame: str = 'world') -> Any:
    """Return a base/acceleration message."""
    header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=frame)
    v3 = T['geometry_msgs/msg/Vector3']
    return T['geometry_msgs/msg/AccelStamped'](
        header=header, accel=T['geometry_msgs/msg/Accel'](linear=v3(x=x, y=y, z=z), angular=v3(x=0.0, y=0.0, z=0.0)))


def test_a_run_on_a_moving_base_replays_exactly(ros_domain_id: int, tmp_path) -> None:
    """A sea state and base accelerations: sent on ~/applied where they change, the recording re-simulates to the bit."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from crane_wind_sim.bag.validate import validate

    latched = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    params = {'lockstep': True, **RELIABLE_WIND, 'base.heave.amplitude': 0.5, 'base.heave.period': 4.0,
              'base.roll.amplitude': 0.03, 'base.roll.period': 7.0}
    applied = {k: (interface.resolve(t.name, node=config.NODE_NAME), t.msgtype) for k, t in interface.APPLIED.items()}
    with running(params, ros_domain_id) as h:
        for t in interface.OUTPUTS.values():
            h.listen(interface.resolve(t.name), t.msgtype)
        for topic, msgtype in applied.values():
            h.listen(topic, msgtype, latched)
        step(h, 3)
        send(h, 'base_acceleration', base_acceleration(0.8, -0.2, 0.0))
        step(h, 10)
        send(h, 'base_acceleration', base_acceleration(0.0, 0.0, 0.0, frame=''))
        step(h, 10)
        topic, msgtype = applied['base']
        h.wait_for(lambda: len(h.received[topic]) >= 2, what='two applied base messages')
        pose = h.received[interface.resolve(interface.OUTPUTS['pose'].name)]
        h.wait_for(lambda: len(pose) >= 23, what='23 poses')
        bases = [(stamp_ns(m.header.stamp), m.accel.linear.x) for m in h.received[topic].messages]
        assert bases == [(3 * DT_NS, 0.8), (13 * DT_NS, 0.0)]
        assert h.node.simulation.snapshot().boom_tip[0] > 0.01  # the base carried the tip along x
        bag = write_received(h, tmp_path / 'applied',
                             [*applied.values(), *((interface.resolve(t.name), t.msgtype) for t in interface.OUTPUTS.values())])
    report = validate(bag)
    assert report.time_base == 'applied'
    assert report.reproduced, [q for q in report.quantities if q.max > 0.0]
    assert all(q.max == 0.0 for q in report.quantities)
