"""Tests of the TF frames: transforms against the snapshot they come from, frame id checks."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from crane_wind_sim import config
from crane_wind_sim.core import ParameterError, Simulation
from crane_wind_sim.messages import frames


def _run() -> tuple[Simulation, list]:
    values = config.defaults()
    sim = Simulation(config.to_sim_params(values))
    sim.set_wind((9.0, -4.0, 0.5))
    sim.command_velocity('slew', 0.3)
    sim.command_velocity('luff', -0.05)
    return sim, [sim.step() for _ in range(400)]


def test_load_then_hook_lands_on_the_simulated_hook() -> None:
    """world -> load composed with load -> hook puts the hook where the simulation has it (1e-12 m)."""
    sim, snaps = _run()
    (hook,) = frames.static_transforms(sim.params.load.hook_offset)
    assert hook[3:] == (0.0, 0.0, 0.0, 1.0)
    assert snaps[-1].bryant_angles != snaps[0].bryant_angles  # the load did turn
    for snap in snaps[::20]:
        _, load = frames.dynamic_transforms(snap)
        rotation = Rotation.from_quat(load[3:])  # scipy's (x, y, z, w), as geometry_msgs
        at = np.asarray(load[:3]) + rotation.apply(hook[:3])
        assert_allclose(at, snap.hook, atol=1e-12)
        assert load[:3] == snap.position


def test_boom_tip_frame_is_at_the_tip_with_x_along_the_jib() -> None:
    """The boom tip frame sits on the tip, z up, x pointing horizontally away from the slew axis."""
    _, snaps = _run()
    assert snaps[-1].joint_positions[0] > 0.3  # the crane slewed
    for snap in snaps[::20]:
        tip, _ = frames.dynamic_transforms(snap)
        assert tip[:3] == snap.boom_tip
        axes = Rotation.from_quat(tip[3:]).as_matrix()
        outward = np.array([snap.boom_tip[0], snap.boom_tip[1], 0.0])
        assert_allclose(axes[:, 0], outward / np.linalg.norm(outward), atol=1e-12)
        assert_allclose(axes[:, 2], (0.0, 0.0, 1.0), atol=1e-15)


@pytest.mark.parametrize('angle', [0.0, 0.5, -2.0, math.pi, 7.0])
def test_yaw_is_a_unit_quaternion_about_z(angle: float) -> None:
    """yaw(a) is the unit quaternion of the rotation by a about z (against scipy's matrix)."""
    q = frames.yaw(angle)
    assert math.isclose(math.fsum(c * c for c in q), 1.0, rel_tol=1e-15)
    assert_allclose(Rotation.from_quat(q).as_matrix(), Rotation.from_euler('z', angle).as_matrix(), atol=1e-15)


def test_frames_from_parameters() -> None:
    """Frame ids come from frame_id, boom_tip_frame_id, load_frame_id and hook_frame_id."""
    ids = frames.Frames.from_values({'frame_id': 'map', 'boom_tip_frame_id': 'tip', 'hook_frame_id': 'h'})
    assert ids == frames.Frames('map', 'tip', 'load', 'h')
    assert ids.dynamic() == (('map', 'tip'), ('map', 'load'))
    assert ids.static() == (('load', 'h'),)


@pytest.mark.parametrize(('values', 'match'), [
    ({'hook_frame_id': ''}, "'hook_frame_id' must be a TF frame id"),
    ({'boom_tip_frame_id': '/tip'}, "'boom_tip_frame_id' must be a TF frame id"),
    ({'hook_frame_id': 'load'}, 'must differ'),
])
def test_frames_refuse_bad_frame_ids(values: dict, match: str) -> None:
    """An empty frame id, a leading '/' or two frames of one name are refused, naming the parameter."""
    with pytest.raises(ParameterError, match=match):
        frames.Frames.from_values(values)


def test_rviz_config_has_a_tf_display() -> None:
    """The RViz layout shows TF (every frame, with names), beside the markers."""
    root = Path(__file__).resolve().parents[1]
    doc = yaml.safe_load((root / 'rviz' / 'crane_wind_sim.rviz').read_text(encoding='utf-8'))
    (display,) = [d for d in doc['Visualization Manager']['Displays'] if d['Class'] == 'rviz_default_plugins/TF']
    assert display['Enabled'] is True
    assert display['Frames']['All Enabled'] is True
    assert display['Show Names'] is True


def test_foxglove_layout_labels_the_tf_frames() -> None:
    """The Foxglove layout's 3D panel follows world and names the TF frames it draws."""
    root = Path(__file__).resolve().parents[1]
    layout = json.loads((root / 'foxglove' / 'crane_wind_sim.json').read_text(encoding='utf-8'))
    panel = layout['configById']['3D!crane']
    assert panel['followTf'] == 'world'
    assert panel['scene']['transforms']['showLabel'] is True
