"""Tests of the bags shipped in bags/: the anemometer records and the golden outputs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import bag_info, read_custom_data, read_messages
from crane_wind_sim.bag.keys import PARAMS_KEY
from crane_wind_sim.bag.qos import dump_qos, qos_profile
from crane_wind_sim.bag.shipped import (
    ANEMOMETER_BAG,
    CRANE_GUST_PEAK,
    CRANE_GUSTS_BAG,
    GOLDEN_BAGS,
    anemometer_messages,
)
from crane_wind_sim.resources import share_path
from crane_wind_sim.scenarios.wind_data import read_toa5

BAGS = share_path('bags')
TOA5 = Path(__file__).resolve().parents[3] / 'shared' / 'data' / 'wind' / 'TOA5_6843.ts_Above_2012_06_07_1245.dat'
VELOCITY = {'/wind/velocity': 'geometry_msgs/msg/Vector3Stamped'}


def velocities(bag: Path) -> tuple[np.ndarray, np.ndarray]:
    """Return the log times (s) and the (n, 3) wind vectors of an anemometer bag."""
    rows = [(m.time_ns, m.msg.vector.x, m.msg.vector.y, m.msg.vector.z) for m in read_messages(bag, topics=VELOCITY)]
    arr = np.array(rows, dtype=float)
    return arr[:, 0] * 1e-9, arr[:, 1:]


def test_bags_directory_stays_small() -> None:
    """bags/ holds a few MB at most."""
    total = sum(p.stat().st_size for p in BAGS.rglob('*') if p.is_file())
    assert total < 4_000_000


def test_anemometer_bag_is_the_record_in_the_streamwise_world_frame() -> None:
    """18000 samples at 20 Hz from t = 0, best effort, frame world, mean horizontal wind along +X."""
    bag = BAGS / ANEMOMETER_BAG
    info = bag_info(bag)
    (topic,) = info.topics
    assert (topic.topic, topic.msgtype, topic.count) == ('/wind/velocity', VELOCITY['/wind/velocity'], 18000)
    assert dump_qos(topic.qos) == qos_profile(reliability='best_effort', depth=5)
    t, v = velocities(bag)
    np.testing.assert_allclose(np.diff(t), 0.05, atol=1e-6)
    assert t[0] == 0.0
    assert abs(v[:, 1].mean()) < 1e-9 < v[:, 0].mean()
    speed = np.hypot(v[:, 0], v[:, 1])
    assert speed.mean() == pytest.approx(1.77, abs=0.01)
    assert speed.max() == pytest.approx(5.87, abs=0.01)
    first = next(iter(read_messages(bag, topics=VELOCITY)))
    assert first.msg.header.frame_id == 'world'
    assert first.msg.header.stamp.sec == first.msg.header.stamp.nanosec == 0
    custom = read_custom_data(bag)
    assert 'CC0' in custom['crane_wind_sim.wind_source']
    assert 'mean horizontal wind is +X' in custom['crane_wind_sim.wind_axes']
    with AnyReader([bag]) as reader:
        assert reader.message_count == 18000
    with (bag / f'{ANEMOMETER_BAG}.mcap').open('rb') as stream:
        assert sum(1 for _ in make_reader(stream).iter_messages()) == 18000


def test_crane_gusts_are_the_record_scaled_to_the_paper_peak() -> None:
    """The variant is the same record times one factor, peaking at 18 m/s horizontally; it says so."""
    t, real = velocities(BAGS / ANEMOMETER_BAG)
    tg, gusts = velocities(BAGS / CRANE_GUSTS_BAG)
    np.testing.assert_array_equal(t, tg)
    scale = float(read_custom_data(BAGS / CRANE_GUSTS_BAG)['crane_wind_sim.wind_scale'])
    np.testing.assert_allclose(gusts, scale * real, rtol=1e-5)
    assert np.hypot(gusts[:, 0], gusts[:, 1]).max() == pytest.approx(CRANE_GUST_PEAK)
    assert 'scaled to crane-scale gusts' in read_custom_data(BAGS / CRANE_GUSTS_BAG)['crane_wind_sim.wind_scale_note']


@pytest.mark.skipif(not TOA5.is_file(), reason='the raw anemometer record is not beside the repository')
def test_anemometer_bag_is_what_the_generator_makes() -> None:
    """Regenerating from the TOA5 file gives the shipped messages (the bag is up to date)."""
    made = anemometer_messages(read_toa5(TOA5))
    shipped = list(read_messages(BAGS / ANEMOMETER_BAG, topics=VELOCITY))
    assert [t for t, _ in made] == [m.time_ns for m in shipped]
    assert [m for _, m in made] == [m.msg for m in shipped]


@pytest.mark.parametrize('scenario', sorted(GOLDEN_BAGS))
def test_golden_bags_describe_themselves(scenario: str) -> None:
    """A golden bag has the scenario's inputs, the compared outputs and the parameters used."""
    bag = BAGS / GOLDEN_BAGS[scenario]
    topics = {t.topic for t in bag_info(bag).topics}
    assert {'/load/pose', '/rope/tension', '/joint_states', '/load/bryant_angles', '/load/wind', '/wind/speed'} <= topics
    custom = read_custom_data(bag)
    assert custom['crane_wind_sim.scenario'] == scenario
    params = yaml.safe_load(custom[PARAMS_KEY])['/**/crane_wind_sim']['ros__parameters']
    assert params['rate_hz'] == 100.0


def test_anemometer_bag_drives_the_offline_simulator(tmp_path: Path) -> None:
    """The anemometer bag is sim-time input for simulate: its wind reaches the load as recorded."""
    out = tmp_path / 'run'
    assert main(['simulate', '--params', str(share_path('msg_config', 'paper_wind_tunnel.yaml')),
                 '--inputs', str(BAGS / ANEMOMETER_BAG), '--duration', '1.0', '--out', str(out), '--quiet']) == 0
    wind = {m.time_ns: m.msg.vector for m in read_messages(out, topics={'/load/wind': VELOCITY['/wind/velocity']})}
    t, v = velocities(BAGS / ANEMOMETER_BAG)
    at = wind[60_000_000]  # the tick after the sample at 0.05 s
    assert (at.x, at.y, at.z) == tuple(v[1])
    assert math.isclose(np.hypot(at.x, at.y), float(np.hypot(*v[1, :2])))
