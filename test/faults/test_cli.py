"""Faults at the crane-wind-sim command: bad input bags, bad messages in them, a full disk, bad bags to plot.

Beyond test/test_cli.py (missing, corrupt, wrong-typed input bags, NaN, unknown parameter) and
test/bag/test_bad_bags.py (bad bags given to play, validate and record --recover).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import pytest
import yaml

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import STATE_KEY, BagWriter, read_messages
from crane_wind_sim.scenarios.builtin import SCENARIOS
from crane_wind_sim.testing.messages import wind_speed, wind_velocity

from .support import (
    Child,
    commands,
    file_size_limit,
    joint_command,
    one_line,
    run_cli,
    tmpfs,
)

TUNNEL = ['simulate', '--params', str(SCENARIOS['paper-wind-tunnel'].param_path()), '--quiet']


def input_bag(path: Path, messages: list[tuple[str, str, float, Any]]) -> Path:
    """Write a bag of (topic, type, time s, message)."""
    with BagWriter(path) as writer:
        for topic, msgtype in dict.fromkeys((t, m) for t, m, _, _ in messages):
            writer.add_topic(topic, msgtype)
        for topic, _, t, msg in messages:
            writer.write(topic, round(t * 1e9), msg)
    return path


def speeds(path: Path, count: int = 100) -> Path:
    """Write a bag of wind speeds every 10 ms."""
    return input_bag(path, [('/wind/speed', 'std_msgs/msg/Float64', k * 0.01, wind_speed(1.0)) for k in range(count)])


def error_line(capsys: pytest.CaptureFixture[str]) -> str:
    """Return the one line a failed command wrote on stderr."""
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


# Bad input bags ------------------------------------------------------------------------------


def truncated(tmp: Path) -> tuple[Path, str]:
    bag = speeds(tmp / 'truncated')
    data = bag / 'truncated.mcap'
    data.write_bytes(data.read_bytes()[: data.stat().st_size // 2])
    return bag, 'cannot open bag: File end magic is invalid.'


def killed(tmp: Path) -> tuple[Path, str]:
    bag = speeds(tmp / 'killed')
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
    meta['rosbag2_bagfile_information']['custom_data'] = {STATE_KEY: 'recording'}
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(meta))
    return bag, 'incomplete bag: its recorder was killed before closing it; recover'


def not_a_bag(tmp: Path) -> tuple[Path, str]:
    bag = tmp / 'plain'
    bag.mkdir()
    (bag / 'notes.txt').write_text('wind')
    return bag, 'directory without metadata.yaml, not a rosbag2 bag'


def wrong_command_type(tmp: Path) -> tuple[Path, str]:
    bag = input_bag(tmp / 'commands', [('/joint_commands', 'std_msgs/msg/Float64', 0.0, wind_speed(1.0))])
    return bag, "topic '/joint_commands' has type 'std_msgs/msg/Float64', expected 'sensor_msgs/msg/JointState'"


BAD_BAGS = {f.__name__: f for f in (truncated, killed, not_a_bag, wrong_command_type)}


@pytest.mark.parametrize('kind', sorted(BAD_BAGS))
def test_simulate_refuses_a_bad_input_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str) -> None:
    """Exit 2, one line naming the bag and the problem, no output bag."""
    bag, problem = BAD_BAGS[kind](tmp_path)
    out = tmp_path / 'out'
    assert main([*TUNNEL, '--inputs', str(bag), '--duration', '0.2', '--out', str(out)]) == 2
    line = error_line(capsys)
    assert line.startswith(f'crane-wind-sim: error: {bag}: '), line
    assert problem in line
    assert not out.exists()


def test_an_empty_input_bag_is_no_input(tmp_path: Path) -> None:
    """A bag with the input topics but no message: calm air, no command, every tick written, exit 0."""
    bag = tmp_path / 'empty'
    with BagWriter(bag) as writer:
        writer.add_topic('/wind/speed', 'std_msgs/msg/Float64')
        writer.add_topic('/joint_commands', 'sensor_msgs/msg/JointState')
    out = tmp_path / 'out'
    assert main([*TUNNEL, '--inputs', str(bag), '--duration', '0.2', '--out', str(out)]) == 0
    winds = [m.msg.vector.x for m in read_messages(out, topics={'/load/wind': 'geometry_msgs/msg/Vector3Stamped'})]
    assert winds == [0.0] * 20


BAD_MESSAGES = {
    'absurd_wind': (('/wind/speed', 'std_msgs/msg/Float64', wind_speed(1e6)),
                    'wind/speed at t = 0.1 s: wind speed 1e+06 m/s is absurd (limit 150 m/s)'),
    'negative_wind': (('/wind/speed', 'std_msgs/msg/Float64', wind_speed(-2.0)),
                      'wind/speed at t = 0.1 s: wind speed must not be negative, got -2.0 m/s'),
    'wrong_frame': (('/wind/velocity', 'geometry_msgs/msg/Vector3Stamped', wind_velocity(1.0, 0.0, 0.0, frame_id='map')),
                    "wind/velocity at t = 0.1 s: wind velocity in frame 'map'; expected 'world'"),
    'inf_wind': (('/wind/velocity', 'geometry_msgs/msg/Vector3Stamped', wind_velocity(math.inf, 0.0, 0.0)),
                 'wind/velocity at t = 0.1 s: wind velocity is not finite: [inf, 0.0, 0.0]'),
    'unknown_joint': (('/joint_commands', 'sensor_msgs/msg/JointState', joint_command(['jib'], velocity=[0.1])),
                      "joint_commands at t = 0.1 s: joint_commands names unknown joint(s) ['jib']"),
    'short_array': (('/crane_wind_sim/commands', 'std_msgs/msg/Float64MultiArray', commands([0.1, 0.0])),
                    'at t = 0.1 s: ~/commands has 2 entries, expected 4'),
}


@pytest.mark.parametrize('kind', sorted(BAD_MESSAGES))
def test_simulate_stops_at_a_bad_message_naming_topic_and_time(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                               kind: str) -> None:
    """A bad message in an input bag: exit 2, one line with its topic, its time and the problem; no bag."""
    (topic, msgtype, msg), problem = BAD_MESSAGES[kind]
    bag = input_bag(tmp_path / 'in', [('/wind/speed', 'std_msgs/msg/Float64', 0.0, wind_speed(3.0)),
                                      (topic, msgtype, 0.1, msg)])
    out = tmp_path / 'out'
    assert main([*TUNNEL, '--inputs', str(bag), '--duration', '0.5', '--out', str(out)]) == 2
    line = error_line(capsys)
    assert line.startswith('crane-wind-sim: error: ') and problem in line, line
    assert not out.exists()


# A full disk ---------------------------------------------------------------------------------


def test_simulate_on_a_full_disk_leaves_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Output onto a 1 MiB tmpfs: exit 2, one line naming ENOSPC, no bag and no partial directory left."""
    with tmpfs(tmp_path / 'disk') as disk:
        out = disk / 'out'
        assert main([*TUNNEL, '--duration', '60', '--out', str(out)]) == 2
        line = error_line(capsys)
        assert re.fullmatch(rf'crane-wind-sim: error: {re.escape(str(out))}: .*No space left on device.*', line), line
        assert list(disk.iterdir()) == []


def test_simulate_past_a_file_size_limit_leaves_nothing(tmp_path: Path) -> None:
    """RLIMIT_FSIZE of 1 MiB on the process (a quota): exit 2, one line naming EFBIG, nothing left."""
    out = tmp_path / 'disk' / 'out'
    out.parent.mkdir()
    child = Child(['-m', 'crane_wind_sim', *TUNNEL, '--duration', '60', '--out', str(out)], preexec=file_size_limit())
    code, err = child.wait(timeout=120.0)
    assert code == 2, err
    line = one_line(err)
    assert re.fullmatch(rf'crane-wind-sim: error: {re.escape(str(out))}: .*File too large.*', line), line
    assert list(out.parent.iterdir()) == []


# plot -------------------------------------------------------------------------------------------


@pytest.mark.parametrize('kind', ['truncated', 'empty', 'missing'])
def test_plot_refuses_a_bad_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str) -> None:
    """plot: exit 2 and one line naming the bag and the problem; no PNG written."""
    if kind == 'truncated':
        bag, problem = truncated(tmp_path)
    elif kind == 'empty':
        bag = tmp_path / 'empty'
        with BagWriter(bag) as writer:
            writer.add_topic('/load/pose', 'geometry_msgs/msg/PoseStamped')
        problem = 'no messages on /load/pose: nothing to plot'
    else:
        bag, problem = tmp_path / 'nope', 'no such bag, the path does not exist'
    plots = tmp_path / 'plots'
    assert main(['plot', str(bag), '--out', str(plots)]) == 2
    assert error_line(capsys) == f'crane-wind-sim: error: {bag}: {problem}'
    assert not plots.exists() or not any(plots.iterdir())


@pytest.mark.parametrize('args', [
    ['simulate', '--duration', '0.1', '--quiet', '--out', '{blocked}/bag'],
    ['plot', '{golden}', '--out', '{blocked}/plots'],
    ['validate', '{golden}', '--plots', '{blocked}/plots'],
])
def test_an_output_under_a_file_is_one_line(tmp_path: Path, args: list[str]) -> None:
    """An output path that cannot be made (a file where a directory should be): exit 2, one line naming it."""
    from crane_wind_sim.bag.shipped import GOLDEN_BAGS
    from crane_wind_sim.resources import share_path

    blocked = tmp_path / 'afile'
    blocked.write_text('')
    golden = share_path('bags', GOLDEN_BAGS['paper-wind-tunnel'])
    result = run_cli([a.format(blocked=blocked, golden=golden) for a in args])
    assert result.returncode == 2, result.stderr
    assert one_line(result.stderr).startswith(f'crane-wind-sim: error: {blocked}'), result.stderr
    assert 'Traceback' not in result.stderr
