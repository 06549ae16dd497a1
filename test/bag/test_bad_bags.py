"""Bad bags given to play, validate and record --recover: one line naming file and problem, exit 2."""

from __future__ import annotations

import re
import sqlite3
from typing import TYPE_CHECKING

import pytest
import yaml
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin, Writer

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import DEFAULT_QOS, STATE_KEY, BagWriter, jazzy_typestore
from crane_wind_sim.scenarios.builtin import SCENARIOS

from .ros_support import run

if TYPE_CHECKING:
    from collections.abc import Callable
    from pathlib import Path

FLOAT64 = 'std_msgs/msg/Float64'
T = jazzy_typestore().types
TUNNEL_PARAMS = str(SCENARIOS['paper-wind-tunnel'].param_path())


def good(path: Path, *, storage: str = 'mcap', count: int = 200, topic: str = '/wind/speed',
         msgtype: str = FLOAT64) -> Path:
    """Write a small valid bag of wind speeds (or strings)."""
    with BagWriter(path, storage=storage) as writer:  # type: ignore[arg-type]
        writer.add_topic(topic, msgtype)
        for i in range(count):
            message = T[msgtype](data=float(i)) if msgtype == FLOAT64 else T[msgtype](data=str(i))
            writer.write(topic, i * 10_000_000, message)
    return path


def storage_file(bag: Path) -> Path:
    """Return the storage file of a bag directory."""
    (path,) = (x for x in bag.iterdir() if x.name != 'metadata.yaml')
    return path


def truncated(tmp: Path) -> tuple[Path, str]:
    bag = good(tmp / 'truncated')
    path = storage_file(bag)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    return bag, 'cannot open bag: .*magic'


def corrupt_db(tmp: Path) -> tuple[Path, str]:
    bag = good(tmp / 'corrupt', storage='sqlite3')
    storage_file(bag).write_bytes(b'this is not a database' * 200)
    return bag, 'cannot (open bag|read).*not a database'


def missing_metadata(tmp: Path) -> tuple[Path, str]:
    bag = good(tmp / 'no_metadata')
    (bag / 'metadata.yaml').unlink()
    return bag, 'directory without metadata.yaml, not a rosbag2 bag'


def wrong_metadata(tmp: Path) -> tuple[Path, str]:
    bag = good(tmp / 'wrong_metadata')
    (bag / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {'version': 9}}))
    return bag, 'cannot open bag: A metadata key is missing'


def unknown_type(tmp: Path) -> tuple[Path, str]:
    bag = tmp / 'unknown_type'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        connection = writer.add_connection(
            '/gust', 'crane_msgs/msg/Gust', msgdef='float64 speed', rihs01='RIHS01_' + '0' * 64
        )
        writer.write(connection, 1, jazzy_typestore().serialize_cdr(T[FLOAT64](data=1.0), FLOAT64))
    with sqlite3.connect(bag / 'unknown_type.db3') as db:
        db.execute('DELETE FROM message_definitions')
    return bag, "topic '/gust': unknown message type 'crane_msgs/msg/Gust'"


def wrong_type(tmp: Path) -> tuple[Path, str]:
    bag = good(tmp / 'wrong_type', msgtype='std_msgs/msg/String')
    return bag, "topic '/wind/speed' has type 'std_msgs/msg/String', expected 'std_msgs/msg/Float64'"


def empty(tmp: Path) -> tuple[Path, str]:
    return good(tmp / 'empty', count=0), '(no messages to play|empty bag, nothing to validate)'


def out_of_order(tmp: Path) -> tuple[Path, str]:
    path = tmp / 'unindexed.mcap'
    store = jazzy_typestore()
    msgdef, _ = store.generate_msgdef(FLOAT64, ros_version=2)
    data = bytes(store.serialize_cdr(T[FLOAT64](data=1.0), FLOAT64))
    with path.open('wb') as stream:
        writer = McapWriter(stream, use_chunking=False)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema(FLOAT64, 'ros2msg', msgdef.encode())
        channel = writer.register_channel('/wind/speed', 'cdr', schema, {'offered_qos_profiles': DEFAULT_QOS})
        for time_ns in (50_000_000, 30_000_000):
            writer.add_message(channel, log_time=time_ns, data=data, publish_time=time_ns)
        writer.finish()  # type: ignore[no-untyped-call]
    return path, 'not in timestamp order'


def killed(tmp: Path) -> tuple[Path, str]:
    bag = good(tmp / 'killed')
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
    meta['rosbag2_bagfile_information']['custom_data'] = {STATE_KEY: 'recording'}
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(meta))
    return bag, 'incomplete bag: its recorder was killed before closing it; recover .* record --recover'


BAD: dict[str, Callable[[Path], tuple[Path, str]]] = {
    f.__name__: f
    for f in (truncated, corrupt_db, missing_metadata, wrong_metadata, unknown_type, wrong_type, empty,
              out_of_order, killed)
}
COMMANDS = {
    'play': lambda bag: ['play', str(bag)],
    'validate': lambda bag: ['validate', str(bag), '--params', TUNNEL_PARAMS, '--no-plots'],
}


@pytest.mark.parametrize('kind', sorted(BAD))
@pytest.mark.parametrize('command', sorted(COMMANDS))
def test_bad_bag_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, kind: str) -> None:
    """Each bad bag ends the command with exit 2 and one line naming the file and the problem."""
    bag, problem = BAD[kind](tmp_path)
    assert main(COMMANDS[command](bag)) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert re.fullmatch(rf'crane-wind-sim: error: {re.escape(str(bag))}: .*({problem}).*', lines[0]), lines[0]
    assert captured.out == ''


@pytest.mark.parametrize(
    ('kind', 'problem'),
    [
        ('missing_metadata', 'not a bag directory with metadata.yaml, nothing to recover'),
        ('wrong_metadata', "metadata.yaml is not rosbag2 metadata: it lacks the key 'relative_file_paths'"),
        ('corrupt_db', 'cannot read database: file is not a database'),
        ('truncated', r'complete bag \(closed by its writer\), nothing to recover'),
    ],
)
def test_recover_bad_bag_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str,
                                        problem: str) -> None:
    """record --recover on a bag it cannot save: one line naming the bag and the problem, exit 2."""
    bag, _ = BAD[kind](tmp_path)
    if kind == 'corrupt_db':  # marked as a killed recording, but its database is garbage
        meta = bag / 'metadata.yaml'
        info = yaml.safe_load(meta.read_text())
        info['rosbag2_bagfile_information']['custom_data'] = {STATE_KEY: 'recording'}
        meta.write_text(yaml.safe_dump(info))
    assert main(['record', '--recover', str(bag)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1
    assert re.fullmatch(rf'crane-wind-sim: error: {re.escape(str(bag))}.*: {problem}', lines[0]), lines[0]


@pytest.mark.parametrize('command', ['play', 'validate', 'record'])
def test_bad_bag_in_a_process_has_no_traceback(tmp_path: Path, command: str) -> None:
    """The executable itself prints one line and exits 2 (no traceback) on a truncated bag."""
    bag, _ = truncated(tmp_path)
    args = {'play': ['play', str(bag)], 'validate': ['validate', str(bag), '--no-plots'],
            'record': ['record', '--recover', str(bag)]}[command]
    result = run(args)
    assert result.returncode == 2, result.stderr
    assert 'Traceback' not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert str(bag) in result.stderr
