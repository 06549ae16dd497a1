"""Tests of the crane-wind-sim command: simulate, plot, and its errors."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import brentq

from crane_wind_sim import config
from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import BagWriter, read_custom_data, read_messages
from crane_wind_sim.bag.keys import PARAMS_KEY
from crane_wind_sim.core import Simulation
from crane_wind_sim.messages.interface import OUTPUTS, TYPESTORE, resolve
from crane_wind_sim.scenarios.builtin import SCENARIOS
from crane_wind_sim.stamps import stamp_ns

T = TYPESTORE.types


def _wind_bag(path: Path, speeds: list[tuple[float, float]], *, msgtype: str = 'std_msgs/msg/Float64') -> Path:
    with BagWriter(path) as w:
        w.add_topic('/wind/speed', msgtype)
        for t, s in speeds:
            msg = T[msgtype](data=s) if msgtype.endswith('Float64') else T[msgtype](data=str(s))
            w.write('/wind/speed', round(t * 1e9), msg)
    return path


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_simulate_writes_a_self_describing_bag(tmp_path: Path, storage: str) -> None:
    """simulate writes every output topic once per tick, in sim time, with the parameters used."""
    inputs = _wind_bag(tmp_path / 'in', [(0.0, 2.0), (0.5, 4.0)])
    out = tmp_path / 'out'
    code = main(['simulate', '--params', str(SCENARIOS['paper-wind-tunnel'].param_path()),
                 '-p', 'rate_hz:=50.0', '--inputs', str(inputs), '--duration', '1.0',
                 '--out', str(out), '--storage', storage, '--quiet'])
    assert code == 0
    msgs = list(read_messages(out))
    by_topic: dict[str, list] = {}
    for m in msgs:
        by_topic.setdefault(m.topic, []).append(m)
    for t in OUTPUTS.values():
        assert len(by_topic[resolve(t.name)]) == 50
    poses = by_topic['/load/pose']
    assert [m.time_ns for m in poses] == [20_000_000 * (k + 1) for k in range(50)]
    assert all(stamp_ns(m.msg.header.stamp) == m.time_ns for m in poses)
    assert [m.msg.data for m in by_topic['/wind/speed']] == [2.0, 4.0]
    # The wind applied at the load follows the input at its timestamp.
    wind = {m.time_ns: m.msg.vector.x for m in by_topic['/load/wind']}
    assert wind[500_000_000] == 2.0 and wind[520_000_000] == 4.0
    values = yaml.safe_load(read_custom_data(out)[PARAMS_KEY])['/**/crane_wind_sim']['ros__parameters']
    assert values['rate_hz'] == 50.0
    assert values['load.mass'] == 0.133


def test_simulate_matches_the_core(tmp_path: Path) -> None:
    """The bag's poses are the core's, stepped with the same inputs."""
    inputs = _wind_bag(tmp_path / 'in', [(0.0, 3.0)])
    out = tmp_path / 'out'
    assert main(['simulate', '--params', str(SCENARIOS['paper-wind-tunnel'].param_path()),
                 '--inputs', str(inputs), '--duration', '0.5', '--out', str(out), '--quiet']) == 0
    poses = [m.msg.pose.position for m in read_messages(out, topics={'/load/pose': OUTPUTS['pose'].msgtype})]
    sim = Simulation(config.to_sim_params(config.resolve([SCENARIOS['paper-wind-tunnel'].param_path()])))
    sim.set_wind_speed(3.0)
    expected = [sim.step().position for _ in range(50)]
    np.testing.assert_array_equal([(p.x, p.y, p.z) for p in poses], expected)


def test_plot_writes_pngs(tmp_path: Path) -> None:
    """plot draws the three path projections and the time series."""
    out = tmp_path / 'run'
    assert main(['simulate', '--scenario', 'paper-wind-tunnel', '--duration', '2.0', '--out', str(out), '--quiet']) == 0
    assert main(['plot', str(out), '--out', str(tmp_path / 'plots')]) == 0
    names = sorted(p.name for p in (tmp_path / 'plots').glob('*.png'))
    assert names == ['path_xy.png', 'path_xz.png', 'path_yz.png', 'time_series.png']
    assert all((tmp_path / 'plots' / n).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' for n in names)


def test_wind_tunnel_deflects_to_the_static_angle(tmp_path: Path) -> None:
    """The tunnel's slow ramp to 5.3 m/s leaves the load swinging about tan(theta) = F/(m g).

    theta solves tan(theta) = 1/2 rho C_D S(theta) V^2 / (m g) with S(theta) = b c cos + a b sin
    (the box tilts with the rope line through its centre of mass); the paper's model has no damping,
    so the load swings about it: the swing's mean is within 1 % of it and its amplitude small.
    """
    out = tmp_path / 'run'
    assert main(['simulate', '--scenario', 'paper-wind-tunnel', '--out', str(out), '--quiet']) == 0
    pose = np.array([(m.time_ns, m.msg.pose.position.x, m.msg.pose.position.z)
                     for m in read_messages(out, topics={'/load/pose': OUTPUTS['pose'].msgtype})], dtype=float)
    late = pose[pose[:, 0] > 14e9]  # wind steady at 5.3 m/s from 12 s
    theta = np.arctan2(late[:, 1], 1.0 - late[:, 2])  # rope hangs from (0, 0, 1)
    mass, a, b, c, speed = 0.133, 0.1, 0.03, 0.07, 5.3

    def force(t: float) -> float:
        return 0.5 * 1.225 * 1.05 * (b * c * math.cos(t) + a * b * math.sin(t)) * speed**2

    static = brentq(lambda t: math.tan(t) - force(t) / (mass * 9.81), 0.0, 1.0)
    assert theta.mean() == pytest.approx(static, rel=1e-2)
    assert theta.max() - theta.min() < 0.1 * static


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'crane_wind_sim', *args], capture_output=True, text=True,
                          timeout=120, check=False)


@pytest.mark.parametrize(
    ('case', 'match'),
    [
        ('missing_bag', r'nope'),
        ('corrupt_bag', r'in: cannot open bag'),
        ('wrong_type', r'/wind/speed.*std_msgs/msg/String.*std_msgs/msg/Float64'),
        ('nan_message', r'wind/speed at t = 0\.2 s: wind speed is not finite'),
        ('unknown_param', r"unknown parameter 'load\.colour'"),
        ('bad_duration', r'--duration must be in'),
    ],
)
def test_bad_input_one_line_error(tmp_path: Path, case: str, match: str) -> None:
    """Bad inputs end with one line on stderr, exit 2 and no traceback; no output bag is left."""
    args = ['simulate', '--scenario', 'paper-wind-tunnel', '--duration', '0.5', '--out', str(tmp_path / 'out')]
    if case == 'missing_bag':
        args += ['--inputs', str(tmp_path / 'nope')]
    elif case == 'corrupt_bag':
        bag = _wind_bag(tmp_path / 'in', [(0.0, 1.0)])
        (bag / 'in.mcap').write_bytes(b'\x89MCAP0\r\n' + b'garbage' * 10)
        args += ['--inputs', str(bag)]
    elif case == 'wrong_type':
        args += ['--inputs', str(_wind_bag(tmp_path / 'in', [(0.0, 1.0)], msgtype='std_msgs/msg/String'))]
    elif case == 'nan_message':
        args += ['--inputs', str(_wind_bag(tmp_path / 'in', [(0.0, 1.0), (0.2, math.nan)]))]
    elif case == 'unknown_param':
        args += ['-p', 'load.colour:=red']
    elif case == 'bad_duration':
        args = [a if a != '0.5' else '-1.0' for a in args]
    proc = _run(*args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith('crane-wind-sim: error: ')
    assert 'Traceback' not in proc.stderr
    assert re.search(match, lines[0]), lines[0]
    assert not (tmp_path / 'out').exists()
