"""Tests of wind-source specs: parsing, recorded files, input messages, and `simulate --wind`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import read_custom_data, read_messages
from crane_wind_sim.core.wind import EOG_PERIOD, ExtremeOperatingGust, Kaimal, Ramp, Recorded
from crane_wind_sim.messages.interface import INPUTS, OUTPUTS, resolve
from crane_wind_sim.scenarios.builtin import crane_cycle_wind
from crane_wind_sim.scenarios.wind_data import read_toa5
from crane_wind_sim.scenarios.wind_spec import input_messages, messages, parse_wind_spec
from crane_wind_sim.stamps import stamp_ns

RECORD = Path('/work/shared/data/wind/TOA5_6843.ts_Above_2012_06_07_1245.dat')
needs_record = pytest.mark.skipif(not RECORD.is_file(), reason='the shared anemometer record is not here')


def test_parse_kinds() -> None:
    """Each kind gives its source with the values of the spec and the defaults of SPEC_HELP."""
    eog = parse_wind_spec('eog:mean=10,gust=6,start=5')
    assert eog.source == ExtremeOperatingGust(10.0, 6.0, 5.0, EOG_PERIOD)
    assert (eog.towards, eog.topic, eog.rate_hz) == (0.0, 'velocity', 20.0)
    np.testing.assert_allclose(eog.world(5.0 + EOG_PERIOD / 2), [[10.0 + 0.74 * 6.0, 0.0, 0.0]])
    assert parse_wind_spec('ramp:final=5.3,duration=12').source == Ramp(0.0, 5.3, 0.0, 12.0)
    k = parse_wind_spec('kaimal:mean=12,class=A,height=20,seed=7,duration=60').source
    assert isinstance(k, Kaimal) and (k.intensity, k.height, k.seed, k.duration) == (0.16, 20.0, 7, 60.0)
    assert parse_wind_spec(' Constant : speed = 4 , topic = both ').keys() == ('wind_speed', 'wind_velocity')


def test_directions_in_a_spec() -> None:
    """from_deg is meteorological (from the north: towards -Y); towards is ENU, rad."""
    north = parse_wind_spec('constant:speed=5,from_deg=0')
    np.testing.assert_allclose(north.world(0.0), [[0.0, -5.0, 0.0]], atol=1e-14)
    west = parse_wind_spec('constant:speed=5,from_deg=270')
    assert west.towards == 0.0
    up = parse_wind_spec(f'constant:speed=5,towards={math.pi / 2}')
    np.testing.assert_allclose(up.world(0.0), [[0.0, 5.0, 0.0]], atol=1e-14)


@pytest.mark.parametrize(
    ('text', 'match'),
    [
        ('breeze:speed=3', "unknown kind 'breeze'"),
        ('eog:mean=10', 'eog needs gust='),
        ('eog:mean=10,gust=x', r"gust='x' is not a number"),
        ('constant:speed=3,gust=2', "unknown key 'gust' for constant"),
        ('constant:speed', "'speed' is not KEY=VALUE"),
        ('constant:speed=1,speed=2', 'speed given twice'),
        ('constant:speed=1,towards=0,from_deg=10', 'not both'),
        ('constant:speed=1,topic=radio', 'topic must be one of'),
        ('constant:speed=1,rate=0', r'rate must be in \(0, 1e4\]'),
        ('constant:speed=-1', 'constant speed must not be negative'),
        ('kaimal:mean=10,class=Z', 'turbulence class must be one of'),
        ('file:path=/nonexistent/wind.csv', 'cannot read'),
    ],
)
def test_bad_specs_are_refused(text: str, match: str) -> None:
    """A bad spec says what is wrong."""
    with pytest.raises(ValueError, match=match):
        parse_wind_spec(text)


def test_csv_files(tmp_path: Path) -> None:
    """A CSV of time,speed or time,u,v,w is a recorded source: linear between samples, held outside."""
    (tmp_path / 's.csv').write_text('time,speed\n10.0,2.0\n11.0,4.0\n13.0,0.0\n')
    spec = parse_wind_spec(f'file:path={tmp_path / "s.csv"},scale=2')
    np.testing.assert_allclose(spec.world([-1.0, 0.0, 0.5, 2.0, 9.0])[:, 0], [4.0, 4.0, 6.0, 4.0, 0.0])
    (tmp_path / 'v.csv').write_text('time,u,v,w\n0,3,4,1\n1,3,-4,0\n')
    vec = parse_wind_spec(f'file:path={tmp_path / "v.csv"},mode=vector')
    np.testing.assert_allclose(vec.world(0.5), [[3.0, 0.0, 0.5]], atol=1e-12)
    speed = parse_wind_spec(f'file:path={tmp_path / "v.csv"}')
    np.testing.assert_allclose(speed.world(0.0), [[5.0, 0.0, 0.0]])
    (tmp_path / 'bad.csv').write_text('t,wind\n0,1\n')
    with pytest.raises(ValueError, match='needs a header with time,speed'):
        parse_wind_spec(f'file:path={tmp_path / "bad.csv"}')


def _toa5(path: Path, rows: list[tuple[str, float, float, float, int]]) -> Path:
    head = [
        '"TOA5","x","CR3000","x","x","x","x","ts"',
        '"TIMESTAMP","RECORD","Ux","Uy","Uz","diag_csat"',
        '"TS","RN","m/s","m/s","m/s","m/s"',
        '"","","Smp","Smp","Smp","Smp"',
    ]
    body = [f'"{t}",{k},{ux},{uy},{uz},{d}' for k, (t, ux, uy, uz, d) in enumerate(rows)]
    path.write_text('\n'.join(head + body) + '\n')
    return path


def test_toa5_drops_bad_samples(tmp_path: Path) -> None:
    """A TOA5 sample flagged bad (diag_csat != 0) is dropped: the series is linear across it."""
    path = _toa5(tmp_path / 'w.dat', [
        ('2012-06-07 12:45:00.0', 3.0, 4.0, 0.0, 0),
        ('2012-06-07 12:45:00.05', 99.0, 0.0, 0.0, 61440),
        ('2012-06-07 12:45:00.1', 6.0, 8.0, 0.0, 0),
    ])
    spec = parse_wind_spec(f'file:path={path}')
    np.testing.assert_allclose(spec.world([0.0, 0.05, 0.1])[:, 0], [5.0, 7.5, 10.0])


@needs_record
def test_recorded_series_from_the_shared_toa5() -> None:
    """The shared record: sample times give the record's horizontal speed exactly, midpoints the mean of two.

    Resampling is linear interpolation in time; start= shifts the record so that t = 0 is its start s.
    """
    rec = read_toa5(RECORD)
    good = np.flatnonzero(rec.good)
    src = parse_wind_spec(f'file:path={RECORD},start=510').source
    assert isinstance(src, Recorded)
    i = good[(good > 100) & (good < 17000)][::997]
    t = rec.time[i] - 510.0
    np.testing.assert_array_equal(src.sample(t)[:, 0], rec.horizontal_speed[i])
    both = i[np.isin(i + 1, good)]
    mid = src.sample(0.5 * (rec.time[both] + rec.time[both + 1]) - 510.0)[:, 0]
    np.testing.assert_allclose(mid, 0.5 * (rec.horizontal_speed[both] + rec.horizontal_speed[both + 1]), rtol=1e-12)
    end = rec.time[good[-1]] - 510.0
    assert src.sample(end + 100.0)[0, 0] == rec.horizontal_speed[good[-1]]


@needs_record
def test_recorded_spec_reproduces_the_crane_cycle_wind() -> None:
    """file:...,start=510,scale=S gives the crane-cycle scenario's gusts (made from the same record)."""
    msgs, scale = crane_cycle_wind(RECORD, 40.0)
    spec = parse_wind_spec(f'file:path={RECORD},start=510,scale={scale!r},topic=speed')
    t = np.array([m.time_ns for m in msgs]) * 1e-9
    np.testing.assert_allclose(spec.world(t)[:, 0], [m.msg.data for m in msgs], rtol=1e-12, atol=1e-12)


def test_input_messages() -> None:
    """Messages every 1/rate from 0 to the duration, on the spec's topics, with the source's values."""
    spec = parse_wind_spec('eog:mean=8,gust=4,start=1,topic=both,rate=10,from_deg=180')
    msgs = input_messages(spec, duration=2.0, frame_id='map')
    assert [m.time_ns for m in msgs[::2]] == [k * 100_000_000 for k in range(21)]
    assert [m.key for m in msgs[:2]] == ['wind_speed', 'wind_velocity']
    for speed, vel in zip(msgs[::2], msgs[1::2]):
        expected = spec.world(vel.time_ns * 1e-9)[0]
        v = vel.msg.vector
        np.testing.assert_allclose((v.x, v.y, v.z), expected, atol=1e-15)
        assert speed.msg.data == pytest.approx(math.hypot(v.x, v.y), rel=1e-15)
        assert vel.msg.header.frame_id == 'map'
        assert stamp_ns(vel.msg.header.stamp) == vel.time_ns
        assert v.x == pytest.approx(0.0, abs=1e-12) and v.y > 0.0  # from the south: towards +Y
    (key, msg), = messages(spec, 1_500_000_000, stamp_ns=7)[1:]
    assert key == 'wind_velocity' and msg.header.stamp.nanosec == 7
    assert msg.vector.y == pytest.approx(spec.world(1.5)[0, 1])


def test_simulate_with_wind(tmp_path: Path) -> None:
    """simulate --wind feeds the source at its rate, in place of the scenario bag's wind."""
    out = tmp_path / 'out'
    spec = 'ramp:final=5.3,duration=12,topic=speed,rate=20'
    code = main(['simulate', '--scenario', 'paper-wind-tunnel', '--wind', spec, '-p', 'rate_hz:=50.0',
                 '--duration', '1.0', '--out', str(out), '--quiet'])
    assert code == 0
    speeds = list(read_messages(out, topics={resolve(INPUTS['wind_speed'].name): INPUTS['wind_speed'].msgtype}))
    assert [m.time_ns for m in speeds] == [k * 50_000_000 for k in range(20)]
    ramp = parse_wind_spec(spec)
    np.testing.assert_allclose([m.msg.data for m in speeds], ramp.world(np.arange(20) * 0.05)[:, 0], rtol=1e-15)
    wind = {m.time_ns: m.msg.vector.x for m in read_messages(out, topics={'/load/wind': OUTPUTS['wind'].msgtype})}
    assert wind[520_000_000] == pytest.approx(5.3 * 0.5 / 12.0, rel=1e-12)  # applied from the 0.5 s sample on
    custom = read_custom_data(out)
    assert custom['crane_wind_sim.wind'] == spec
    assert custom['crane_wind_sim.scenario'] == 'paper-wind-tunnel'


def test_simulate_with_a_bad_wind_spec(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A bad --wind spec ends with one line on stderr and exit 2."""
    code = main(['simulate', '--scenario', 'paper-wind-tunnel', '--wind', 'eog:mean=10', '--duration', '1.0',
                 '--out', str(tmp_path / 'o'), '--quiet'])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'eog needs gust=' in err[0]
