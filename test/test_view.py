"""Tests of `crane-wind-sim view`: the live node served to a Foxglove WebSocket client of our own.

The client speaks the part of the Foxglove WebSocket protocol that a viewer needs: the
subprotocol handshake, serverInfo and advertise (JSON), subscribe, and binary message data
(opcode 1, uint32 subscription id, uint64 receive time, the payload). The payloads are decoded
with types built from the advertised schema text alone, as the Foxglove app decodes them.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import queue
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from crane_wind_sim.messages import frames
from crane_wind_sim.visualisation.view import schema_text

from .ros.support import ROOT, Process, ros_args

pytest.importorskip('websockets')
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

from crane_wind_sim.stamps import stamp_ns

STARTUP_S = 60.0
SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']
WATCHED = {
    '/load/pose': 'geometry_msgs/msg/PoseStamped',
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/crane_wind_sim/markers': 'visualization_msgs/msg/MarkerArray',
    '/tf': frames.TF_MSGTYPE,
    '/tf_static': frames.TF_MSGTYPE,
}
MESSAGE_DATA = 1
_HEADER = struct.Struct('<BIQ')


class Viewer:
    """`crane-wind-sim view --port 0` in a subprocess; its stderr lines read by a thread."""

    def __init__(self, env: dict[str, str], *args: str) -> None:
        self.popen = subprocess.Popen(
            [sys.executable, '-m', 'crane_wind_sim', 'view', '--port', '0', *args], cwd=ROOT, env=env,
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.popen.stderr is not None
        for line in self.popen.stderr:
            self.lines.put(line.rstrip('\n'))

    def wait_line(self, pattern: str, timeout: float) -> re.Match[str]:
        """Return the first stderr line (from the start) matching pattern."""
        deadline = time.monotonic() + timeout
        while True:
            for line in self.seen:
                m = re.search(pattern, line)
                if m:
                    return m
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f'no line matching {pattern!r} within {timeout:g} s:\n' + '\n'.join(self.seen))
            try:
                self.seen.append(self.lines.get(timeout=left))
            except queue.Empty:
                continue

    def stop(self) -> int:
        self.popen.terminate()
        try:
            return self.popen.wait(timeout=10.0)
        finally:
            if self.popen.poll() is None:
                self.popen.kill()


def _typestore_from_schemas(channels: dict[str, dict[str, Any]]) -> Any:
    """Return a typestore holding only the types defined by the advertised ros2msg schemas."""
    store = get_typestore(Stores.EMPTY)
    for ch in channels.values():
        text = ch['schema']
        parts = re.split(r'^=+\n', text, flags=re.MULTILINE)
        types = get_types_from_msg(parts[0], ch['schemaName'])
        for part in parts[1:]:
            header, _, body = part.partition('\n')
            name = header.removeprefix('MSG: ').strip()
            package, _, kind = name.partition('/')
            types.update(get_types_from_msg(body, f'{package}/msg/{kind}'))
        store.register(types)
    return store


async def _watch(
    port: int, *, want: int, timeout: float, watched: dict[str, str] = WATCHED
) -> tuple[dict, dict[str, dict], dict[str, list]]:
    """Connect, wait for watched to be advertised, subscribe; return serverInfo, channels, payloads by topic.

    The first connection is retried until timeout: the server may not listen yet.
    """
    deadline = time.monotonic() + timeout
    while True:
        try:
            ws = await connect(f'ws://127.0.0.1:{port}', subprotocols=SUBPROTOCOLS, max_size=None)
            break
        except OSError:
            assert time.monotonic() < deadline, f'nothing listens on port {port}'
            await asyncio.sleep(0.2)
    async with ws:
        assert ws.subprotocol in SUBPROTOCOLS
        info = json.loads(await asyncio.wait_for(ws.recv(), timeout))
        assert info['op'] == 'serverInfo'
        channels: dict[str, dict] = {}
        while not set(watched) <= set(channels):
            assert time.monotonic() < deadline, f'not advertised within {timeout:g} s: {sorted(set(watched) - set(channels))}'
            msg = await asyncio.wait_for(ws.recv(), max(0.1, deadline - time.monotonic()))
            assert isinstance(msg, str)
            doc = json.loads(msg)
            if doc['op'] == 'advertise':
                channels.update({c['topic']: c for c in doc['channels']})
        ids = {topic: i + 1 for i, topic in enumerate(watched)}
        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': ids[t], 'channelId': channels[t]['id']} for t in watched
        ]}))
        topic_of = {i: t for t, i in ids.items()}
        got: dict[str, list] = {t: [] for t in watched}
        statuses: list[str] = []
        while any(len(got[t]) < (1 if t == '/tf_static' else want) for t in watched):
            assert time.monotonic() < deadline, (
                f'within {timeout:g} s: ' + ', '.join(f'{t} {len(v)}' for t, v in got.items()))
            try:
                msg = await asyncio.wait_for(ws.recv(), max(0.1, deadline - time.monotonic()))
            except ConnectionClosed as exc:
                counts = ', '.join(f'{t} {len(v)}' for t, v in got.items())
                msg_ = f'{exc!r} after {counts}; the server said: {statuses or "nothing"}'
                raise AssertionError(msg_) from None
            if isinstance(msg, str):
                doc = json.loads(msg)
                if doc.get('op') == 'status':
                    statuses.append(str(doc.get('message')))
                    unknown = re.fullmatch(r'Unknown channel ID: (\d+)', str(doc.get('message')))
                    if unknown:  # foxglove-sdk records a channel for a client just after advertising it
                        channel = int(unknown.group(1))
                        await asyncio.sleep(0.1)
                        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                            {'id': ids[t], 'channelId': channel} for t in watched if channels[t]['id'] == channel]}))
                continue  # more advertisements, or a status
            op, sub, stamp = _HEADER.unpack_from(msg)
            assert op == MESSAGE_DATA
            got[topic_of[sub]].append((stamp, bytes(msg[_HEADER.size:])))
        return info, channels, got


@pytest.mark.slow
def test_view_serves_the_live_node_to_a_foxglove_client(ros_domain_id: int, msgs_env: dict[str, str]) -> None:
    """Channels advertise each topic's ROS 2 schema and CDR; the messages decode to the node's state."""
    env = {**os.environ, **msgs_env}
    node = Process(ros_args({}), env=env)
    viewer = Viewer(env)
    try:
        port = int(viewer.wait_line(r'on ws://127\.0\.0\.1:(\d+)', 30.0).group(1))
        for topic in WATCHED:
            viewer.wait_line(f'serving {re.escape(topic)} ', STARTUP_S)
        start = time.time_ns()
        info, channels, got = asyncio.run(_watch(port, want=5, timeout=30.0))
    finally:
        code = viewer.stop()
        node.stop()
    assert code == 0, '\n'.join(viewer.seen)
    assert info['name'] == 'crane_wind_sim'
    for topic, msgtype in WATCHED.items():
        ch = channels[topic]
        assert (ch['encoding'], ch['schemaEncoding'], ch['schemaName']) == ('cdr', 'ros2msg', msgtype), topic
        assert ch['schema'] == schema_text(msgtype)
    store = _typestore_from_schemas({t: channels[t] for t in WATCHED})
    decoded = {t: [(s, store.deserialize_cdr(data, WATCHED[t])) for s, data in got[t]] for t in WATCHED}
    for topic, items in decoded.items():
        for stamp, _ in items:
            assert start - 60 * 10**9 < stamp <= time.time_ns(), topic  # receive times, ns since the epoch
    poses = {stamp_ns(m.header.stamp): m for _, m in decoded['/load/pose']}
    assert all(m.header.frame_id == 'world' for m in poses.values())
    assert all(list(m.name) == ['slew', 'telescope', 'luff', 'winch'] for _, m in decoded['/joint_states'])
    for _, array in decoded['/crane_wind_sim/markers']:
        assert {(mk.ns, mk.id) for mk in array.markers} >= {('crane', 2), ('rope', 0), ('load', 0)}
    for _, msg in decoded['/tf']:
        assert [(t.header.frame_id, t.child_frame_id) for t in msg.transforms] == [('world', 'boom_tip'), ('world', 'load')]
    (_, static), *_ = decoded['/tf_static']
    assert [(t.header.frame_id, t.child_frame_id) for t in static.transforms] == [('load', 'hook')]
    # The same tick through two channels: the load's transform is its pose.
    both = [(msg.transforms[1], poses[t]) for _, msg in decoded['/tf']
            if (t := stamp_ns(msg.transforms[1].header.stamp)) in poses]
    assert both
    for tf, pose in both:
        v, p = tf.transform.translation, pose.pose.position
        assert (v.x, v.y, v.z) == (p.x, p.y, p.z)


def test_view_refuses_a_taken_port_with_one_line() -> None:
    """A port already in use ends view at once: one line naming the port, exit 2."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        port = s.getsockname()[1]
        result = subprocess.run(
            [sys.executable, '-m', 'crane_wind_sim', 'view', '--port', str(port)], cwd=ROOT,
            capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=60, check=False,
        )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f'crane-wind-sim: error: cannot serve on 127.0.0.1:{port}')


@pytest.mark.parametrize(('args', 'match'), [
    (['--port', '70000'], '--port must be in [0, 65535], got 70000'),
    (['--duration', '0'], '--duration must be in (0, 1e7] s, got 0.0'),
    (['not/absolute topic'], "invalid topic 'not/absolute topic'"),
    (['--all', '/tf'], 'give topics or --all, not both'),
])
def test_view_bad_options_exit_2_with_one_line(args: list[str], match: str) -> None:
    """Bad options end view before it serves anything: one line, exit 2."""
    result = subprocess.run(
        [sys.executable, '-m', 'crane_wind_sim', 'view', *args], cwd=ROOT,
        capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=60, check=False,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert match in lines[0]


def _interrupted(demo: subprocess.Popen) -> None:
    """Stop the demo as Ctrl-C does (it stops its parts), killed after 30 s."""
    demo.send_signal(signal.SIGINT)
    try:
        demo.wait(timeout=30)
    except subprocess.TimeoutExpired:
        demo.kill()
        demo.wait()


@pytest.mark.slow
def test_demo_view_serves_the_demo_run(tmp_path: Path, msgs_env: dict[str, str]) -> None:
    """demo --view PORT: the viewer joins the demo's domain and serves its node while the cycle runs.

    Ctrl-C once the client has its messages and the demo has said where to connect: the rest of
    the demo (the whole run, its validation) is test_demo's.
    """
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    env = {**os.environ, **msgs_env}
    log = tmp_path / 'demo.err'
    line = f'Foxglove: Open connection, ws://localhost:{port}'
    with log.open('w') as err:
        demo = subprocess.Popen(
            [sys.executable, '-m', 'crane_wind_sim', 'demo', '--view', str(port), '--out', str(tmp_path)],
            cwd=ROOT, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err,
        )
    try:
        watched = {t: WATCHED[t] for t in ('/load/pose', '/joint_states', '/tf')}
        try:
            _, channels, got = asyncio.run(_watch(port, want=20, timeout=120.0, watched=watched))
        except Exception as exc:  # noqa: BLE001 - whatever the client saw, the demo's stderr says why
            _interrupted(demo)
            viewer = tmp_path / 'live-crane-cycle_logs' / 'view.log'
            served = viewer.read_text()[-4000:] if viewer.is_file() else '(no view.log)'
            pytest.fail(f'the Foxglove client: {exc!r}; the demo exited {demo.returncode}:\n{log.read_text()[-4000:]}'
                        f'\nits viewer:\n{served}')
        deadline = time.monotonic() + 120.0
        while line not in log.read_text() and demo.poll() is None:
            assert time.monotonic() < deadline, f'the demo did not say {line!r}:\n{log.read_text()[-4000:]}'
            time.sleep(0.05)
        _interrupted(demo)
    finally:
        if demo.poll() is None:
            _interrupted(demo)
    err = log.read_text()
    assert line in err, err[-4000:]
    assert demo.returncode == 130, err[-4000:]  # interrupted, its parts stopped
    assert (tmp_path / 'live-crane-cycle_logs' / 'view.log').is_file()
    store = _typestore_from_schemas(channels)
    slews = [store.deserialize_cdr(data, WATCHED['/joint_states']).position[0] for _, data in got['/joint_states']]
    assert len(slews) >= 20 and all(math.isfinite(v) for v in slews)
    assert all(len(store.deserialize_cdr(data, frames.TF_MSGTYPE).transforms) == 2 for _, data in got['/tf'])


def test_demo_view_refuses_a_bad_port() -> None:
    """demo --view 0 (or above 65535) ends at once with one line: the demo prints the port to connect to."""
    result = subprocess.run(
        [sys.executable, '-m', 'crane_wind_sim', 'demo', '--view', '0'], cwd=ROOT,
        capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=60, check=False,
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == ['crane-wind-sim: error: --view must be in [1, 65535], got 0 (see crane-wind-sim demo --help)']
