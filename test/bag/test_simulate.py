"""The offline simulation into a bag: the batched loop against the tick-by-tick one, byte for byte."""

from __future__ import annotations

from pathlib import Path

import pytest

from crane_wind_sim.bag import read_raw
from crane_wind_sim.bag.reader import bag_info
from crane_wind_sim.bag.simulate import SimulateError, SimulateOptions, simulate
from crane_wind_sim.core import InputError
from crane_wind_sim.messages.interface import OUTPUTS, resolve
from crane_wind_sim.resources import share_path
from crane_wind_sim.scenarios.builtin import SCENARIOS


def _both(tmp_path: Path, **options) -> tuple[bytes, bytes]:
    """Return the .mcap bytes of the tick-by-tick and the batched run of the same options."""
    got = []
    for batch in (False, True):
        out = tmp_path / ('batch' if batch else 'tick') / 'bag'
        simulate(SimulateOptions(out=out, batch=batch, **options))
        got.append((out / 'bag.mcap').read_bytes())
        assert (out / 'metadata.yaml').is_file()
    return got[0], got[1]


@pytest.mark.parametrize('options', [
    {'scenario': 'paper-crane-cycle', 'duration_s': 12.0},
    {'scenario': 'paper-wind-tunnel', 'markers': True},
    {'scenario': 'paper-crane-cycle', 'duration_s': 45.5, 'output_rate_hz': 30.0, 'markers': True},
    {'params': (share_path('msg_config', 'paper_crane.yaml'),), 'overrides': ('rate_hz:=250.0', 'frame_id:=map'),
     'wind': 'eog:mean=10,gust=6,start=2', 'inputs': (SCENARIOS['paper-crane-cycle'].inputs_path(),),
     'duration_s': 30.0, 'compression': 'zstd'},
    {'scenario': 'paper-crane-cycle', 'duration_s': 6.0, 'compression': 'lz4'},
])
def test_batched_bag_is_the_tick_by_tick_bag_byte_for_byte(tmp_path: Path, options: dict) -> None:
    """Scenarios, markers, a lower output rate, a 250 Hz run in another frame, both compressions: same bytes."""
    tick, batch = _both(tmp_path, **options)
    assert batch == tick
    assert len(batch) > 10_000


def test_output_rate_records_the_first_tick_of_each_period(tmp_path: Path) -> None:
    """At 30 Hz of a 100 Hz run the outputs come at the first tick of each 1/30 s, on every output topic."""
    out = tmp_path / 'bag'
    simulate(SimulateOptions(scenario='paper-crane-cycle', duration_s=3.0, output_rate_hz=30.0, out=out))
    topic = resolve(OUTPUTS['pose'].name)
    times = [m.time_ns for m in read_raw(out, topics={topic: OUTPUTS['pose'].msgtype})]
    period = round(1e9 / 30.0)
    assert times[0] == 10_000_000
    assert [t // period for t in times] == list(range(len(times)))
    # Ticks end at 0.01 ... 3.00 s; the one at 3.00 s opens the 91st period (3 s = 90 periods + 30 ns).
    assert len(times) == len({(k * 10_000_000) // period for k in range(1, 301)}) == 91
    counts = {t.topic: t.count for t in bag_info(out).topics}
    assert all(counts[resolve(o.name)] == 91 for o in OUTPUTS.values())
    assert bag_info(out).custom_data['crane_wind_sim.output_rate_hz'] == '30'


@pytest.mark.parametrize(('options', 'match'), [
    ({'scenario': 'paper-crane-cycle', 'output_rate_hz': 0.0}, r'--output-rate must be in \(0, rate_hz = 100\] Hz'),
    ({'scenario': 'paper-crane-cycle', 'output_rate_hz': 150.0}, r'--output-rate must be in \(0, rate_hz = 100\] Hz'),
    ({'scenario': 'paper-crane-cycle', 'output_rate_hz': float('nan')}, r'--output-rate must be in'),
    ({'scenario': 'no-such'}, r"unknown scenario 'no-such'"),
    ({'params': (share_path('msg_config', 'paper_crane.yaml'),)}, r'give --duration'),
])
def test_bad_options_are_one_line_errors(tmp_path: Path, options: dict, match: str) -> None:
    """Options that describe no run are refused before anything is written."""
    with pytest.raises(SimulateError, match=match):
        simulate(SimulateOptions(out=tmp_path / 'bag', **options))
    assert not (tmp_path / 'bag').exists()


def test_an_invalid_input_fails_both_loops_alike(tmp_path: Path) -> None:
    """A command of a joint that does not exist: the same InputError from both loops, no bag."""
    from crane_wind_sim.bag import BagWriter
    from crane_wind_sim.messages.interface import TYPESTORE

    T = TYPESTORE.types
    bag = tmp_path / 'inputs'
    with BagWriter(bag) as w:
        w.add_topic('/joint_commands', 'sensor_msgs/msg/JointState')
        header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=1, nanosec=0), frame_id='')
        import numpy as np
        w.write('/joint_commands', 1_234_000_000, T['sensor_msgs/msg/JointState'](
            header=header, name=['boom'], position=np.zeros(0), velocity=np.array([0.1]), effort=np.zeros(0)))
    errors = []
    for batch in (False, True):
        with pytest.raises(InputError) as info:
            simulate(SimulateOptions(params=(share_path('msg_config', 'paper_crane.yaml'),), inputs=(bag,),
                                     duration_s=5.0, out=tmp_path / f'out{batch}', batch=batch))
        errors.append(str(info.value))
        assert not (tmp_path / f'out{batch}').exists()
    assert errors[0] == errors[1]
    assert errors[0].startswith('joint_commands at t = 1.234 s: ')
