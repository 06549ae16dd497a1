"""Tests of the outputs' and TF's CDR fast path against the rosbags serialisation it stands in for."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crane_wind_sim import config
from crane_wind_sim.core import JOINT_NAMES, Simulation, Snapshot
from crane_wind_sim.core.snapshot import empty_records, records
from crane_wind_sim.messages import frames
from crane_wind_sim.messages.cdr import ClockPacker, InputEncoder, OutputEncoder, TfEncoder
from crane_wind_sim.messages.interface import OUTPUTS, TYPESTORE, deserialize, serialize
from crane_wind_sim.stamps import stamp, stamp_ns
from test.reference_outputs import body_velocity, reference_messages

# Any finite double: hypothesis draws huge, tiny, subnormal, zero and negative zero ones.
finite = st.floats(allow_nan=False, allow_infinity=False)
vec3 = st.tuples(finite, finite, finite)
vec4 = st.tuples(finite, finite, finite, finite)
unit_quaternion = (
    st.tuples(*[st.floats(-1.0, 1.0)] * 4)
    .filter(lambda q: sum(x * x for x in q) > 1e-6)
    .map(lambda q: tuple(x / math.sqrt(sum(y * y for y in q)) for x in q))
)
snapshots = st.builds(
    Snapshot,
    time_ns=st.integers(0, 2**31 * 10**9 - 1),  # builtin_interfaces/Time.sec is an int32
    position=vec3,
    orientation=unit_quaternion,
    velocity=vec3,
    angular_velocity=vec3,
    bryant_angles=vec3,
    tension=finite,
    rope_force=vec3,
    hook=vec3,
    boom_tip=vec3,
    wind=vec3,
    wind_force=vec3,
    effective_area=finite,
    joint_positions=vec4,
    joint_velocities=vec4,
    constraint_error=finite,
    slack=st.booleans(),
)
# Lengths 0..12 put the string's end at every offset mod 8, so every padding before a double occurs.
ascii_frames = st.text(alphabet=st.characters(min_codepoint=0, max_codepoint=127), max_size=12)


def _assert_same_bytes(snap: Snapshot, frame_id: str, load_frame_id: str) -> None:
    encoder = OutputEncoder(frame_id=frame_id, load_frame_id=load_frame_id)
    msgs = reference_messages(snap, frame_id=frame_id, load_frame_id=load_frame_id)
    assert set(msgs) == set(OUTPUTS)
    for key in OUTPUTS:
        assert encoder.encode(snap, key) == serialize(msgs[key]), key


def _simulated_snapshots() -> list[Snapshot]:
    sim = Simulation(config.to_sim_params(config.defaults()))
    sim.set_wind((9.0, -4.0, 0.5))
    sim.command_velocity('slew', 0.2)
    sim.command_velocity('luff', -0.05)
    return [sim.step() for _ in range(300)]


@settings(max_examples=300, deadline=None)
@given(snapshots, ascii_frames, ascii_frames)
def test_encoder_matches_rosbags_for_any_snapshot(snap, frame_id, load_frame_id) -> None:
    """For any snapshot and ASCII frame ids, every output's bytes are those rosbags serialises."""
    _assert_same_bytes(snap, frame_id, load_frame_id)


def test_encoder_matches_rosbags_for_a_simulated_run() -> None:
    """Snapshots of a slewing crane in wind encode as rosbags does and decode to their own values."""
    encoder = OutputEncoder(frame_id='map', load_frame_id='hook_load')
    snaps = _simulated_snapshots()
    assert len({s.time_ns for s in snaps}) == len(snaps)
    assert snaps[0].joint_positions[0] != snaps[-1].joint_positions[0]  # the crane did slew
    for snap in snaps[::10] + [snaps[-1]]:
        _assert_same_bytes(snap, 'map', 'hook_load')
        back = {key: deserialize(encoder.encode(snap, key), topic.msgtype) for key, topic in OUTPUTS.items()}
        for key, msg in back.items():
            if key != 'effective_area':
                assert stamp_ns(msg.header.stamp) == snap.time_ns, key
                assert msg.header.frame_id == ('' if key == 'joint_states' else 'map'), key
        p, q = back['pose'].pose.position, back['pose'].pose.orientation
        assert (p.x, p.y, p.z) == snap.position
        assert (q.w, q.x, q.y, q.z) == snap.orientation
        odom = back['odom']
        assert odom.child_frame_id == 'hook_load'
        assert odom.pose.pose == back['pose'].pose
        lin, ang = odom.twist.twist.linear, odom.twist.twist.angular
        assert (lin.x, lin.y, lin.z) == body_velocity(snap)
        assert (ang.x, ang.y, ang.z) == snap.angular_velocity
        assert not odom.pose.covariance.any() and not odom.twist.covariance.any()
        js = back['joint_states']
        assert list(js.name) == list(JOINT_NAMES)
        assert tuple(js.position) == snap.joint_positions
        assert tuple(js.velocity) == snap.joint_velocities
        assert tuple(js.effort) == (0.0, 0.0, 0.0, snap.tension)
        b = back['bryant_angles'].vector
        assert (b.x, b.y, b.z) == snap.bryant_angles
        for key, value in (('tension', snap.rope_force), ('wind_force', snap.wind_force)):
            f, t = back[key].wrench.force, back[key].wrench.torque
            assert (f.x, f.y, f.z) == value, key
            assert (t.x, t.y, t.z) == (0.0, 0.0, 0.0), key
        tip, w = back['boom_tip'].point, back['wind'].vector
        assert (tip.x, tip.y, tip.z) == snap.boom_tip
        assert (w.x, w.y, w.z) == snap.wind
        assert back['effective_area'].data == snap.effective_area


def test_encoder_matches_rosbags_for_utf8_frame_ids() -> None:
    """Frame ids whose UTF-8 is longer than their characters encode as rosbags does, and decode back."""
    snap = _simulated_snapshots()[-1]
    for frame_id, load_frame_id in (('wörld', 'läst'), ('起重机', 'ü'), ('🏗️', 'Last·1'), ('é' * 7, '')):
        assert len(frame_id.encode()) != len(frame_id) or len(load_frame_id.encode()) != len(load_frame_id)
        _assert_same_bytes(snap, frame_id, load_frame_id)
        odom = deserialize(OutputEncoder(frame_id=frame_id, load_frame_id=load_frame_id).encode(snap, 'odom'),
                           OUTPUTS['odom'].msgtype)
        assert (odom.header.frame_id, odom.child_frame_id) == (frame_id, load_frame_id)


@settings(max_examples=100, deadline=None)
@given(snapshots, st.text(max_size=8), st.text(max_size=8))
def test_encoder_matches_rosbags_for_any_unicode_frame_ids(snap, frame_id, load_frame_id) -> None:
    """For any Unicode frame ids (non-ASCII too), every output's bytes are those rosbags serialises."""
    _assert_same_bytes(snap, frame_id, load_frame_id)


# TF ------------------------------------------------------------------------------------------

transforms7 = st.tuples(*[finite] * 7)
frame_pairs = st.lists(st.tuples(st.text(max_size=12), st.text(max_size=12)), min_size=0, max_size=4)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31 * 10**9 - 1), frame_pairs.flatmap(
    lambda pairs: st.tuples(st.just(pairs), st.lists(transforms7, min_size=len(pairs), max_size=len(pairs)))
))
def test_tf_encoder_matches_rosbags_for_any_frames_and_transforms(time_ns, case) -> None:
    """For any frame ids (0 to 4 transforms, any Unicode), stamps and doubles, TFMessage bytes are rosbags'."""
    pairs, transforms = case
    data = TfEncoder(pairs).encode(time_ns, transforms)
    assert data == serialize(frames.tf_message(time_ns, pairs, transforms))
    back = deserialize(data, frames.TF_MSGTYPE)
    assert [(t.header.frame_id, t.child_frame_id) for t in back.transforms] == list(pairs)
    for t, values in zip(back.transforms, transforms, strict=True):
        assert stamp_ns(t.header.stamp) == time_ns
        v, q = t.transform.translation, t.transform.rotation
        assert (v.x, v.y, v.z, q.x, q.y, q.z, q.w) == values


def test_tf_encoder_matches_rosbags_for_a_simulated_run() -> None:
    """The node's /tf and /tf_static of a slewing crane in wind encode as rosbags does."""
    ids = frames.Frames('map', 'tip', 'hook_load', 'hook')
    dynamic, static = TfEncoder(ids.dynamic()), TfEncoder(ids.static())
    for snap in _simulated_snapshots()[::25]:
        tfs = frames.dynamic_transforms(snap)
        assert dynamic.encode(snap.time_ns, tfs) == serialize(frames.tf_message(snap.time_ns, ids.dynamic(), tfs))
    hook = frames.static_transforms((0.1, -0.2, 0.425))
    assert static.encode(0, hook) == serialize(frames.tf_message(0, ids.static(), hook))


@settings(max_examples=100, deadline=None)
@given(st.lists(snapshots, min_size=1, max_size=3), st.lists(st.text(max_size=12), min_size=3, max_size=3),
       st.lists(st.sampled_from(sorted(OUTPUTS)), max_size=3, unique=True))
def test_row_packer_gives_the_tf_message_of_the_snapshot(snaps, names, keys) -> None:
    """/tf packed from a row (after any outputs) is rosbags' TFMessage of frames.dynamic_transforms."""
    ids = frames.Frames(*names, 'hook')
    tf = TfEncoder(ids.dynamic())
    packer = OutputEncoder().row_packer(keys, tf.row_layout())
    for snap in snaps:
        got = bytes(packer.pack(snap.time_ns, _row(snap))[-1])
        tfs = frames.dynamic_transforms(snap)
        assert got == tf.encode(snap.time_ns, tfs) == serialize(frames.tf_message(snap.time_ns, ids.dynamic(), tfs))


def test_tf_encoder_refuses_a_wrong_number_of_transforms() -> None:
    """A transform too few is a ValueError naming both counts, not a short message."""
    with pytest.raises(ValueError, match='1 transforms for 2 frames'):
        TfEncoder((('world', 'a'), ('world', 'b'))).encode(0, [(0.0,) * 7])


def _row(snap: Snapshot) -> np.ndarray:
    """Return the record (snapshot.TICK, as a float row) of a snapshot, field by field by name."""
    row = empty_records(1)[0]
    rec = records(row)
    for name in Snapshot._fields[1:]:
        rec[name] = float(getattr(snap, name)) if name == 'slack' else getattr(snap, name)
    rec['body_velocity'] = body_velocity(snap)
    return row


@settings(max_examples=100, deadline=None)
@given(st.lists(snapshots, min_size=1, max_size=5), ascii_frames, ascii_frames)
def test_packed_rows_are_the_encoder_s_bytes(snaps, frame_id, load_frame_id) -> None:
    """pack_rows over many snapshots gives, row by row, encode()'s bytes (and so rosbags')."""
    encoder = OutputEncoder(frame_id=frame_id, load_frame_id=load_frame_id)
    rows = np.array([_row(s) for s in snaps])
    times = np.array([s.time_ns for s in snaps], dtype=np.int64)
    assert all(Snapshot.of(s.time_ns, r) == s for s, r in zip(snaps, rows))
    for key in OUTPUTS:
        packed = encoder.pack_rows(key, times, rows)
        assert [p.tobytes() for p in packed] == [encoder.encode(s, key) for s in snaps], key


@settings(max_examples=100, deadline=None)
@given(st.lists(snapshots, min_size=1, max_size=4), ascii_frames, ascii_frames,
       st.lists(st.sampled_from(sorted(OUTPUTS)), min_size=1, unique=True))
def test_row_packer_gives_the_encoder_s_bytes(snaps, frame_id, load_frame_id, keys) -> None:
    """A RowPacker of any outputs, in any order, packed again and again: each time encode()'s bytes."""
    encoder = OutputEncoder(frame_id=frame_id, load_frame_id=load_frame_id)
    packer = encoder.row_packer(keys)
    for snap in snaps:
        got = packer.pack(snap.time_ns, _row(snap))
        assert got is packer.messages and all(isinstance(m, bytearray) for m in got)
        assert [bytes(m) for m in got] == [encoder.encode(snap, key) for key in keys]


_T = TYPESTORE.types
stamps = st.builds(_T['builtin_interfaces/msg/Time'], sec=st.integers(-2**31, 2**31 - 1),
                   nanosec=st.integers(0, 2**32 - 1))
headers = st.builds(_T['std_msgs/msg/Header'], stamp=stamps, frame_id=st.text(max_size=10))
arrays = st.lists(finite, max_size=5).map(lambda v: np.array(v, dtype=np.float64))
input_messages = st.one_of(
    st.tuples(st.just('wind_speed'), st.builds(_T['std_msgs/msg/Float64'], data=finite)),
    st.tuples(st.just('wind_velocity'), st.builds(
        _T['geometry_msgs/msg/Vector3Stamped'], header=headers,
        vector=st.builds(_T['geometry_msgs/msg/Vector3'], x=finite, y=finite, z=finite))),
    st.tuples(st.just('joint_commands'), st.builds(
        _T['sensor_msgs/msg/JointState'], header=headers, name=st.lists(st.text(max_size=9), max_size=5),
        position=arrays, velocity=arrays, effort=arrays)),
    st.tuples(st.just('commands'), st.builds(
        _T['std_msgs/msg/Float64MultiArray'], layout=st.just(_T['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)),
        data=arrays)),
)


@settings(max_examples=400, deadline=None)
@given(st.lists(input_messages, min_size=1, max_size=4))
def test_input_encoder_matches_rosbags(messages) -> None:
    """Any wind, wind vector, joint command (names, empty or full arrays, any frame) packs as rosbags serialises."""
    encoder = InputEncoder()
    for key, msg in messages + messages:  # the second time from the cached layouts
        assert encoder.encode(key, msg) == serialize(msg), key


@given(st.integers(0, 2**31 * 10**9 - 1))
def test_clock_packer_matches_rosbags(time_ns) -> None:
    """/clock's bytes, packed again into the same bytearray, are rosbags' serialisation of the Clock."""
    packer = ClockPacker()
    clock = _T['rosgraph_msgs/msg/Clock'](clock=stamp(time_ns, _T['builtin_interfaces/msg/Time']))
    assert packer.pack(time_ns) is packer.message
    assert bytes(packer.message) == serialize(clock)
