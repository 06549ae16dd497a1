"""The hook block's outputs and frames: only with hook.mass > 0, in the bag from both loops, their bytes, /tf."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from crane_wind_sim import config
from crane_wind_sim.bag import read_messages
from crane_wind_sim.bag.reader import bag_info
from crane_wind_sim.bag.simulate import SimulateOptions, simulate
from crane_wind_sim.core import ParameterError, Simulation
from crane_wind_sim.core.snapshot import Snapshot, records
from crane_wind_sim.messages import cdr, frames
from crane_wind_sim.messages.interface import (
    HOOK_OUTPUTS,
    OUTPUTS,
    STABILITY_OUTPUTS,
    TYPESTORE,
    outputs,
    resolve,
    serialize,
)

ON = ('hook.mass:=80.0', 'sling.length:=1.5')
G = 9.81


def _hooked(overrides: tuple[str, ...] = ON) -> Simulation:
    return Simulation(config.to_sim_params(config.resolve(overrides=overrides)))


def test_outputs_only_with_a_hook_block() -> None:
    """Without a hook block the outputs are OUTPUTS alone; with one, the two more after them (and the outriggers')."""
    assert outputs(config.resolve()) is OUTPUTS
    assert list(outputs(config.resolve(overrides=ON))) == [*OUTPUTS, *HOOK_OUTPUTS]
    both = config.resolve(overrides=(*ON, 'stability.enabled:=true'))
    assert list(outputs(both)) == [*OUTPUTS, *STABILITY_OUTPUTS, *HOOK_OUTPUTS]


def test_packed_bytes_are_the_messages_serialised() -> None:
    """hook/pose and sling/tension read back as the record's hook position and sling force, and serialise the same.

    At rest the sling's force on the load is m_load g straight up, the pose's orientation the identity.
    """
    sim = _hooked()
    ticks = sim.advance(4)
    rec = ticks.records()
    encoder = cdr.OutputEncoder(frame_id='map')
    mass = sim.params.load.mass
    for key, o in HOOK_OUTPUTS.items():
        packed = encoder.pack_rows(key, ticks.times_ns(), ticks.rows)
        for k in range(4):
            data = packed[k].tobytes()
            msg = TYPESTORE.deserialize_cdr(data, o.msgtype)
            assert serialize(msg) == data
            assert msg.header.frame_id == 'map'
            if key == 'hook_pose':
                p, q = msg.pose.position, msg.pose.orientation
                assert [p.x, p.y, p.z] == rec['hook_position'][k].tolist()
                assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
            else:
                f, t = msg.wrench.force, msg.wrench.torque
                assert [f.x, f.y, f.z] == rec['sling_force'][k].tolist()
                assert (t.x, t.y, t.z) == (0.0, 0.0, 0.0)
                assert np.linalg.norm([f.x, f.y, f.z]) == pytest.approx(rec['sling_tension'][k], rel=1e-12)
                assert_allclose([f.x, f.y, f.z], (0.0, 0.0, mass * G), rtol=1e-9, atol=1e-6)


def test_sling_force_points_from_the_load_to_the_hook() -> None:
    """In wind, the sling's force on the load is the sling tension along the load's hook point -> the hook block."""
    sim = _hooked()
    sim.set_wind((12.0, 3.0, 0.0))
    ticks = sim.advance(200)
    rec = ticks.records()[-1]
    hook_point = np.asarray(rec['position']) + Rotation.from_quat(
        np.roll(rec['orientation'], -1)).apply(sim.params.load.hook_offset)
    toward = np.asarray(rec['hook_position']) - hook_point
    assert np.linalg.norm(toward[:2]) > 1e-3  # the sling leans
    assert_allclose(rec['sling_force'], rec['sling_tension'] * toward / np.linalg.norm(toward), rtol=1e-9)


def test_no_hook_block_no_sling_force() -> None:
    """Without a hook block the record's sling force is zero, as its tension."""
    rec = Simulation(config.to_sim_params(config.defaults())).advance(3).records()
    assert not rec['sling_force'].any() and not rec['sling_tension'].any()


def test_bag_holds_them_from_both_loops_byte_for_byte(tmp_path: Path) -> None:
    """simulate records the two topics with a hook block; the batched bag is the tick-by-tick one."""
    got = []
    for batch in (False, True):
        out = tmp_path / ('batch' if batch else 'tick') / 'bag'
        simulate(SimulateOptions(scenario='paper-crane-cycle', duration_s=3.0, overrides=ON, out=out, batch=batch))
        got.append(next(out.glob('*.mcap')).read_bytes())
    assert got[0] == got[1]
    out = tmp_path / 'batch' / 'bag'
    counts = {t.topic: t.count for t in bag_info(out).topics}
    assert counts[resolve(HOOK_OUTPUTS['hook_pose'].name)] == counts[resolve(HOOK_OUTPUTS['sling_tension'].name)] == 300
    forces = [m.msg.wrench.force.z for m in read_messages(out, topics={'/sling/tension': 'geometry_msgs/msg/WrenchStamped'})]
    assert np.all(np.isfinite(forces)) and min(forces) > 0.0
    assert 'hook.mass: 80.0' in bag_info(out).custom_data['crane_wind_sim.parameters']


def test_bag_without_it_has_no_such_topic(tmp_path: Path) -> None:
    """By default neither topic nor the hook block's frame id is in the bag."""
    out = tmp_path / 'bag'
    simulate(SimulateOptions(scenario='paper-crane-cycle', duration_s=0.5, out=out))
    info = bag_info(out)
    assert not {resolve(o.name) for o in HOOK_OUTPUTS.values()} & {t.topic for t in info.topics}
    assert 'hook_block_frame_id' not in info.custom_data['crane_wind_sim.parameters']


# TF ---------------------------------------------------------------------------------------


def _slewing() -> tuple[Simulation, list[tuple[Snapshot, np.ndarray]]]:
    sim = _hooked()
    sim.set_wind((9.0, -4.0, 0.5))
    sim.command_velocity('slew', 0.3)
    sim.command_velocity('luff', -0.05)
    out = []
    for _ in range(300):
        snap = sim.step()
        out.append((snap, sim.snapshot_row().copy()))
    return sim, out


def _compose(*transforms: tuple[float, ...]) -> tuple[np.ndarray, Rotation]:
    at, rot = np.zeros(3), Rotation.identity()
    for t in transforms:
        at = at + rot.apply(t[:3])
        rot = rot * Rotation.from_quat(t[3:])
    return at, rot


def test_chain_boom_tip_hook_block_load() -> None:
    """world -> boom tip -> hook block puts the hook block at the record's, with the world's axes; -> load the load's pose."""
    _, run = _slewing()
    assert run[-1][0].joint_positions[0] > 0.2  # the crane slewed
    for snap, row in run[::15]:
        rec = records(row)
        tip, hook, load = frames.dynamic_transforms(snap, rec['hook_position'])
        at, rot = _compose(tip, hook)
        assert_allclose(at, rec['hook_position'], atol=1e-12)
        assert_allclose(rot.as_matrix(), np.eye(3), atol=1e-15)
        at, rot = _compose(tip, hook, load)
        assert_allclose(at, snap.position, atol=1e-12)
        w, x, y, z = snap.orientation
        assert_allclose(rot.as_matrix(), Rotation.from_quat((x, y, z, w)).as_matrix(), atol=1e-12)


def test_frames_with_a_hook_block() -> None:
    """With hook.mass > 0 the load's parent is the hook block, the hook block's the boom tip."""
    ids = frames.Frames.from_values(config.resolve(overrides=ON))
    assert ids.dynamic(hook=True) == (('world', 'boom_tip'), ('boom_tip', 'hook_block'), ('hook_block', 'load'))
    assert ids.dynamic(boom_tip=False, hook=True) == (('boom_tip', 'hook_block'), ('hook_block', 'load'))
    assert ids.static() == (('load', 'hook'),)
    assert frames.hooked(config.resolve(overrides=ON)) and not frames.hooked(config.defaults())
    assert frames.Frames.from_values(config.defaults()).dynamic() == (('world', 'boom_tip'), ('world', 'load'))


def test_hook_block_frame_id_checked_only_with_a_hook_block() -> None:
    """A hook block frame id of another frame's name is refused with a hook block and ignored without."""
    with pytest.raises(ParameterError, match='must differ'):
        frames.Frames.from_values({**config.resolve(overrides=ON), 'hook_block_frame_id': 'load'})
    frames.Frames.from_values({'hook_block_frame_id': 'load'})


@pytest.mark.parametrize('tip', [True, False])
def test_row_packer_gives_the_hooked_tf_message(tip: bool) -> None:
    """/tf with a hook block packed from a row is rosbags' TFMessage of frames.dynamic_transforms, byte for byte."""
    ids = frames.Frames('map', 'tip', 'body', 'hook', 'block')
    pairs = ids.dynamic(boom_tip=tip, hook=True)
    tf = cdr.TfEncoder(pairs)
    columns = cdr.TF_HOOK_ROW_COLUMNS if tip else cdr.TF_HOOK_ROW_COLUMNS[2:]
    packer = cdr.OutputEncoder().row_packer(['pose', 'hook_pose'], tf.row_layout(columns))
    _, run = _slewing()
    for snap, row in run[::30]:
        got = bytes(packer.pack(snap.time_ns, row)[-1])
        tfs = frames.dynamic_transforms(snap, records(row)['hook_position'])
        tfs = tfs if tip else tfs[1:]
        assert got == tf.encode(snap.time_ns, tfs) == serialize(frames.tf_message(snap.time_ns, pairs, tfs))


def test_simulate_with_a_hook_block_validates_exactly(tmp_path: Path) -> None:
    """A crane cycle in wind with a hook block: validate re-simulates the bag with its parameters to the bit."""
    from crane_wind_sim.bag.validate import validate

    out = tmp_path / 'run'
    simulate(SimulateOptions(scenario='paper-crane-cycle', duration_s=5.0, wind='constant:speed=10',
                             overrides=(*ON, 'hook.size:=0.3'), out=out))
    report = validate(out)
    assert report.reproduced, [q for q in report.quantities if q.max > 0.0]
    assert all(q.max == 0.0 for q in report.quantities)


# Markers ----------------------------------------------------------------------------------


def test_markers_draw_the_hook_block_and_the_sling() -> None:
    """With a hook block the rope ends at it, a sphere marks it and the sling runs on to the load's hook point."""
    from crane_wind_sim.messages import markers

    params = markers.MarkerParams.from_values(config.resolve(overrides=ON))
    assert markers.MarkerParams.from_values(config.defaults()).hook_offset is None
    sim, run = _slewing()
    for snap, row in run[::60]:
        rec = records(row)
        array = markers.marker_array(snap, params)
        parts = {(m.ns, m.id): m for m in array.markers}
        assert [(m.ns, m.id) for m in array.markers][-2:] == [('hook', 0), ('sling', 0)]
        sphere = parts['hook', 0].pose.position
        assert_allclose([sphere.x, sphere.y, sphere.z], rec['hook_position'], atol=1e-9)
        rope_end = parts['rope', 0].points[1]
        assert_allclose([rope_end.x, rope_end.y, rope_end.z], rec['hook_position'], atol=1e-9)
        top, bottom = parts['sling', 0].points
        assert_allclose([top.x, top.y, top.z], rec['hook_position'], atol=1e-9)
        w, x, y, z = snap.orientation
        point = np.asarray(snap.position) + Rotation.from_quat((x, y, z, w)).apply(sim.params.load.hook_offset)
        assert_allclose([bottom.x, bottom.y, bottom.z], point, atol=1e-12)
        assert np.linalg.norm(point - rec['hook_position']) == pytest.approx(1.5, rel=1e-9)
    plain = markers.marker_array(run[0][0], markers.MarkerParams.from_values(config.defaults()))
    assert len(plain.markers) == 8


def test_marker_bags_from_both_loops_are_the_same(tmp_path: Path) -> None:
    """simulate --markers with a hook block: the batched bag is the tick-by-tick one, with the hook's markers."""
    got = []
    for batch in (False, True):
        out = tmp_path / ('batch' if batch else 'tick') / 'bag'
        simulate(SimulateOptions(scenario='paper-crane-cycle', duration_s=1.0, overrides=ON, out=out, batch=batch,
                                 markers=True))
        got.append(next(out.glob('*.mcap')).read_bytes())
    assert got[0] == got[1]
    arrays = [m.msg for m in read_messages(tmp_path / 'batch' / 'bag',
                                           topics={'/crane_wind_sim/markers': 'visualization_msgs/msg/MarkerArray'})]
    assert arrays and all(a.markers[-1].ns == 'sling' for a in arrays)
