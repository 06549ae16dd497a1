"""``simulate`` and ``validate`` on a moving base: a bag of base accelerations and a sea state."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import BagWriter, read_messages
from crane_wind_sim.bag.validate import validate
from crane_wind_sim.messages.interface import INPUTS, TYPESTORE, resolve
from crane_wind_sim.stamps import split

if TYPE_CHECKING:
    from pathlib import Path

T = TYPESTORE.types


def _accel(time_ns: int, x: float, y: float) -> object:
    v3 = T['geometry_msgs/msg/Vector3']
    sec, nanosec = split(time_ns)
    header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec), frame_id='world')
    return T['geometry_msgs/msg/AccelStamped'](
        header=header, accel=T['geometry_msgs/msg/Accel'](linear=v3(x=x, y=y, z=0.0), angular=v3(x=0.0, y=0.0, z=0.0)))


def test_simulate_a_moving_base_and_validate_it(tmp_path: Path) -> None:
    """A base/acceleration bag and a heave/pitch sea state: simulate carries the tip; validate reproduces it exactly."""
    topic = resolve(INPUTS['base_acceleration'].name)
    inputs = tmp_path / 'base_inputs'
    with BagWriter(inputs) as writer:
        writer.add_topic(topic, INPUTS['base_acceleration'].msgtype)
        for t, x, y in ((500_000_000, 0.6, 0.0), (2_000_000_000, -0.6, 0.2), (3_500_000_000, 0.0, 0.0)):
            writer.write(topic, t, _accel(t, x, y))
    out = tmp_path / 'run'
    assert main(['simulate', '--scenario', 'paper-crane-cycle', '--inputs', str(inputs), '--duration', '5',
                 '-p', 'base.heave.amplitude:=0.4', '-p', 'base.heave.period:=5.0',
                 '-p', 'base.pitch.amplitude:=0.02', '-p', 'base.pitch.period:=6.0',
                 '--out', str(out), '--quiet']) == 0
    tips = np.array([[m.msg.point.x, m.msg.point.y, m.msg.point.z]
                     for m in read_messages(out, topics={'/crane/boom_tip': 'geometry_msgs/msg/PointStamped'})])
    assert np.ptp(tips[:, 2]) > 0.3  # the heave lifts and lowers the tip
    report = validate(out)
    assert report.reproduced, [q for q in report.quantities if q.max > 0.0]
    assert all(q.max == 0.0 for q in report.quantities)


def test_a_still_base_leaves_its_topic_out_of_the_bag(tmp_path: Path) -> None:
    """Without base inputs the bag of simulate has no base/acceleration topic (what it held before the base)."""
    out = tmp_path / 'still'
    assert main(['simulate', '--scenario', 'paper-wind-tunnel', '--duration', '0.5', '--out', str(out), '--quiet']) == 0
    topics = {m.topic for m in read_messages(out)}
    assert resolve(INPUTS['base_acceleration'].name) not in topics
