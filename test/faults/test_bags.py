"""Faults while recording: a full disk, and SIGTERM or SIGKILL of the recorder and of the node mid-run.

Beyond test/bag/test_record.py (signals to a recorder of a test publisher, the SIGKILL loss bound
with it) and test/bag/test_bad_bags.py (truncated, corrupt, empty, wrong-typed bags to play and
validate). Here the recorder records the live node, at its full rate on every output.
"""

from __future__ import annotations

import re
import signal
import time
from contextlib import nullcontext
from pathlib import Path

import pytest
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import String

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import STATE_KEY, BagError, read_custom_data, read_messages
from crane_wind_sim.testing.messages import stamp_ns

from ..ros.support import RELIABLE, probing
from .support import (
    FULL_DISK_BYTES,
    STARTUP_S,
    file_size_limit,
    node_process,
    one_line,
    recorder_process,
    resize,
    snapshot_counts,
    tmpfs,
)

FLUSH_S = 0.2
SLACK_S = 1.0
"""Time allowed beyond the flush interval between a message's arrival and its flush, on a busy CI."""
POSE = '/load/pose'
POSE_TYPE = {POSE: 'geometry_msgs/msg/PoseStamped'}
DT_NS = 10_000_000


# A full disk ---------------------------------------------------------------------------------


@pytest.mark.parametrize('how', ['tmpfs', 'rlimit'])
def test_full_disk_while_recording_is_reported_and_what_was_flushed_kept(tmp_path: Path, ros_domain_id: int,
                                                                         how: str) -> None:
    """The disk fills mid-recording: one error line naming it, exit 2; the flushed messages are recoverable.

    tmpfs: a 1 MiB tmpfs mounted for the test (root), later grown to 8 MiB (space freed) for the
    recovery in place. rlimit: RLIMIT_FSIZE of 1 MiB on the recorder's process (EFBIG).
    """
    problem = {'tmpfs': 'No space left on device', 'rlimit': 'File too large'}[how]
    disk = tmp_path / 'disk'
    if how == 'rlimit':
        disk.mkdir()
    with tmpfs(disk) if how == 'tmpfs' else nullcontext(disk):
        bag = disk / 'rec'
        recorder = recorder_process(bag, '/big', flush=FLUSH_S,
                                    preexec=file_size_limit() if how == 'rlimit' else None)
        sent = 0
        try:
            with probing(ros_domain_id) as h:
                pub = h.probe.create_publisher(String, '/big', RELIABLE)
                h.wait_for(lambda: pub.get_subscription_count() > 0, timeout=30.0, what='the recorder')
                deadline = time.monotonic() + 60.0
                while recorder.popen.poll() is None and time.monotonic() < deadline:
                    pub.publish(String(data=f'{sent:08d}' + 'x' * 2000))  # 2 kB: 1 MiB in about 500
                    sent += 1
                    h.spin(0.002)
        finally:
            code, err = recorder.stop(signal.SIGINT)
        assert code == 2, err
        line = one_line(err)
        assert re.fullmatch(rf'crane-wind-sim: error: {re.escape(str(bag))}: .*\[Errno \d+\] {problem}', line), line
        flushed = snapshot_counts(bag)['/big']
        assert 0 < flushed < sent
        with pytest.raises(BagError, match='incomplete bag: .*crane-wind-sim record --recover'):
            read_messages(bag)
        if how == 'tmpfs':
            resize(disk, 8 * FULL_DISK_BYTES)
        assert main(['record', '--recover', str(bag)]) == 0
        values = [int(m.msg.data[:8]) for m in read_messages(bag)]
        assert values == list(range(len(values)))  # from the first, nothing lost in between
        assert len(values) >= flushed  # everything its last good flush held


# Signals mid-run ---------------------------------------------------------------------------


def stamps(bag: Path) -> list[int]:
    """Return the /load/pose stamps of a bag, ns."""
    return [stamp_ns(m.msg) for m in read_messages(bag, topics=POSE_TYPE)]


def contiguous(values: list[int]) -> bool:
    """Tell whether stamps are one every tick from the first to the last."""
    return bool(values) and values == list(range(values[0], values[-1] + DT_NS, DT_NS))


@pytest.mark.slow
@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGKILL], ids=['SIGTERM', 'SIGKILL'])
def test_recorder_and_node_stopped_mid_run(tmp_path: Path, ros_domain_id: int, sig: int) -> None:
    """Recorder A gets sig mid-run, then the node; recorder B records throughout.

    SIGTERM: A closes complete (exit 0), the node exits 0. SIGKILL: A's bag is refused until
    ``record --recover``, which keeps every pose that reached a bystander (by its DDS receive
    time) more than a flush interval before the kill. Either way B's bag is complete and readable, its poses one every
    tick, with every pose the bystander saw after B started.
    """
    bag_a, bag_b = tmp_path / 'a', tmp_path / 'b'
    node = node_process({'diagnostics_rate_hz': 1.0})
    rec_a = recorder_process(bag_a, flush=FLUSH_S)
    rec_b = recorder_process(bag_b, flush=FLUSH_S)
    signalled_a = False
    seen: list[tuple[int, bytes]] = []  # (DDS receive time, ns since the epoch; CDR) of every pose the bystander got
    try:
        with probing(ros_domain_id) as h:
            sub = h.probe.create_subscription(
                PoseStamped, POSE, lambda data, info: seen.append((info['received_timestamp'], data)),
                RELIABLE, raw=True,
            )
            h.wait_for(lambda: sub.get_publisher_count() > 0, timeout=STARTUP_S, what='the node')

            def recording() -> bool:
                return all(snapshot_counts(b).get(POSE, 0) > 0 for b in (bag_a, bag_b))

            h.wait_for(recording, timeout=STARTUP_S, what='both recorders recording the node')
            h.wait_for(lambda: len(seen) >= 300 and snapshot_counts(bag_a).get(POSE, 0) >= 300,
                    what='three seconds of poses at the bystander and flushed by A')
            killed_a = time.time_ns()  # the clock of the DDS receive times
            rec_a.popen.send_signal(sig)
            signalled_a = True
            h.wait_for(lambda n=len(seen) + 100: len(seen) >= n, what='a second of poses after recorder A')
            killed_node_ns = time.time_ns()  # the clock of the DDS receive times
            node.popen.send_signal(sig)
            code_node, err_node = node.wait(timeout=30.0)
            killed_node = time.monotonic()
            last = snapshot_counts(bag_b).get(POSE, 0)

            def settled() -> bool:  # B has flushed what it got of the dead node
                nonlocal last
                now = snapshot_counts(bag_b).get(POSE, 0)
                done = now == last and now > 0
                last = now
                return done and time.monotonic() - killed_node > 3 * FLUSH_S

            h.wait_for(settled, what="recorder B's last flush after the node's end")
    finally:
        # After its SIGTERM A finishes its bag by itself, however long a busy machine makes that.
        code_a, err_a = rec_a.wait() if signalled_a else rec_a.stop(signal.SIGINT)
        code_b, err_b = rec_b.stop(signal.SIGINT)
        if node.popen.poll() is None:
            node.stop(signal.SIGKILL)

    if sig == signal.SIGTERM:
        assert code_node == 0, err_node
        assert 'Traceback' not in err_node
        assert code_a == 0, err_a
        assert STATE_KEY not in read_custom_data(bag_a)
    else:
        assert code_node == -signal.SIGKILL
        assert code_a == -signal.SIGKILL
        with pytest.raises(BagError, match='incomplete bag'):
            read_messages(bag_a)
        assert main(['record', '--recover', str(bag_a)]) == 0
    got_a = stamps(bag_a)
    assert contiguous(got_a), 'recorder A lost a pose in between'
    poses = [(t, stamp_ns_of(data)) for t, data in seen]
    bound = killed_a - round((FLUSH_S + SLACK_S) * 1e9)
    expected_a = [s for t, s in poses if got_a[0] <= s and t <= bound]
    assert len(expected_a) > 100  # the bound is tested on something
    assert set(expected_a) <= set(got_a), f'{len(set(expected_a) - set(got_a))} poses lost beyond the bound'

    assert code_b == 0, err_b
    assert STATE_KEY not in read_custom_data(bag_b)
    got_b = stamps(bag_b)
    assert contiguous(got_b), 'recorder B lost a pose in between'
    # What was on the wire when the node died can reach one reader and not the other (a killed
    # writer resends nothing): B is held to every pose the bystander got SLACK_S before that.
    in_flight = killed_node_ns - round(SLACK_S * 1e9)
    assert {s for t, s in poses if s >= got_b[0] and t <= in_flight} <= set(got_b)


def stamp_ns_of(data: bytes) -> int:
    """Return the stamp of a raw PoseStamped, ns."""
    from crane_wind_sim.messages import interface

    return stamp_ns(interface.deserialize(data, POSE_TYPE[POSE]))
