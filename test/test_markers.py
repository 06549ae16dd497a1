"""Tests of the markers: their contents against the state they show, the layouts, and the bag."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose

from crane_wind_sim import config
from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import read_messages
from crane_wind_sim.core import ParameterError, Simulation, Snapshot
from crane_wind_sim.messages import markers
from crane_wind_sim.messages.interface import OUTPUTS, STABILITY_OUTPUTS, TYPESTORE, deserialize, resolve, serialize
from crane_wind_sim.messages.markers import LEVEL_COLOURS, MarkerParams, WindLevel, marker_array, wind_level
from crane_wind_sim.stamps import stamp_ns

ROOT = Path(__file__).resolve().parents[1]
CRANE = ROOT / 'msg_config' / 'paper_crane.yaml'
TUNNEL = ROOT / 'msg_config' / 'paper_wind_tunnel.yaml'
M = TYPESTORE.types['visualization_msgs/msg/Marker']
MARKERS_TOPIC = '/crane_wind_sim/markers'
NAMESPACES = {'crane', 'rope', 'load', 'wind', 'tension'}


@pytest.fixture(scope='module')
def values() -> dict[str, Any]:
    """Return the paper crane's parameters, the load tilted and swinging."""
    return config.resolve([CRANE], [
        'initial.bryant_angles:=[0.1, -0.2, 0.3]', 'initial.rope_angles:=[0.05, 0.1]',
    ])


@pytest.fixture(scope='module')
def snap(values: dict[str, Any]) -> Snapshot:
    """Return a state a few ticks into a swing under a 12.4 m/s wind, slewing and luffing."""
    sim = Simulation(config.to_sim_params(values))
    sim.set_wind((12.0, 3.0, 0.0))
    sim.command_velocity('slew', 0.2)
    sim.command_velocity('luff', 0.02)
    for _ in range(20):
        state = sim.step()
    return state


@pytest.fixture(scope='module')
def params(values: dict[str, Any]) -> MarkerParams:
    """Return the marker parameters of the paper crane."""
    return MarkerParams.from_values(values)


def by_key(array: Any) -> dict[tuple[str, int], Any]:
    """Return the markers of an array by (namespace, id)."""
    return {(m.ns, m.id): m for m in array.markers}


def xyz(p: Any) -> tuple[float, float, float]:
    """Return a geometry_msgs Point or Vector3 as a tuple."""
    return (p.x, p.y, p.z)


def rotation(w: float, x: float, y: float, z: float) -> np.ndarray:
    """Return the rotation matrix of a unit quaternion."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


# Contents -----------------------------------------------------------------------------------


def test_box_is_the_load(snap: Snapshot, params: MarkerParams) -> None:
    """The box has the load's size, centre of mass and orientation; the rope meets its top face."""
    box = by_key(marker_array(snap, params))['load', 0]
    assert box.type == M.CUBE
    assert xyz(box.scale) == (2.21, 0.85, 0.85)
    assert xyz(box.pose.position) == snap.position
    q = box.pose.orientation
    assert (q.w, q.x, q.y, q.z) == snap.orientation
    assert abs(snap.bryant_angles[0]) > 0.05  # the box is tilted
    top = np.array(xyz(box.pose.position)) + rotation(q.w, q.x, q.y, q.z) @ [0.0, 0.0, 0.85 / 2]
    assert_allclose(top, snap.hook, atol=1e-12)


def test_rope_runs_from_tip_to_hook(snap: Snapshot, params: MarkerParams) -> None:
    """The rope's ends are the boom tip and the hook, the paid-out length apart."""
    rope = by_key(marker_array(snap, params))['rope', 0]
    assert rope.type == M.LINE_STRIP
    a, b = (xyz(p) for p in rope.points)
    assert a == snap.boom_tip
    assert b == snap.hook
    assert math.dist(a, b) == pytest.approx(snap.joint_positions[3], abs=1e-9)
    assert rope.color.r < 0.9 or rope.color.g > 0.5  # not the slack red


def test_jib_runs_from_pivot_to_tip(snap: Snapshot, params: MarkerParams) -> None:
    """The jib goes from O2 to the boom tip and the turret from the slew axis to O2 (physics.md)."""
    alpha, length, beta, _ = snap.joint_positions
    assert alpha != pytest.approx(math.pi / 2)  # the crane has slewed
    r0, z0 = 1.25, 1.55
    rho = r0 + length * math.cos(beta)
    o2 = (r0 * math.cos(alpha), r0 * math.sin(alpha), z0)
    tip = (rho * math.cos(alpha), rho * math.sin(alpha), z0 + length * math.sin(beta))
    m = by_key(marker_array(snap, params))
    jib, turret, base = m['crane', 2], m['crane', 1], m['crane', 0]
    assert jib.type == turret.type == M.LINE_STRIP
    assert_allclose([xyz(p) for p in jib.points], [o2, tip], atol=1e-12)
    assert_allclose([xyz(p) for p in turret.points], [(0.0, 0.0, z0), o2], atol=1e-12)
    assert base.type == M.CYLINDER
    assert xyz(base.pose.position) == (0.0, 0.0, z0 / 2)
    assert base.scale.z == z0


@pytest.mark.parametrize('wind', [(12.0, 3.0, 0.0), (0.0, -4.0, 0.5), (25.0, 0.0, 0.0)])
@pytest.mark.parametrize('scale', [0.2, 0.05])
def test_arrow_follows_the_wind(snap: Snapshot, values: dict[str, Any], wind: tuple[float, float, float],
                                scale: float) -> None:
    """The arrow lies along the wind, scale m per m/s long, its tip on the box's bounding sphere."""
    params = MarkerParams.from_values({**values, 'markers.wind_arrow_scale': scale})
    arrow = by_key(marker_array(snap._replace(wind=wind), params))['wind', 0]
    assert arrow.type == M.ARROW
    assert arrow.action == M.ADD
    start, end = (np.array(xyz(p)) for p in arrow.points)
    speed = math.hypot(*wind)
    assert_allclose(end - start, scale * np.array(wind), atol=1e-12)
    assert_allclose(np.linalg.norm(end - start), scale * speed, rtol=1e-12)
    reach = 0.5 * math.hypot(2.21, 0.85, 0.85)
    assert_allclose(np.array(snap.position) - end, reach * np.array(wind) / speed, atol=1e-12)
    assert 0.0 < arrow.scale.z <= 0.3 * scale * speed * (1 + 1e-12)  # the head is part of the length


def test_calm_air_deletes_the_arrow(snap: Snapshot, params: MarkerParams) -> None:
    """Without wind the arrow is deleted under its id, and the label still says the speed."""
    m = by_key(marker_array(snap._replace(wind=(0.0, 0.0, 0.0)), params))
    assert m['wind', 0].action == M.DELETE
    assert m['wind', 1].text == '0 m/s: normal work'


@pytest.mark.parametrize(('speed', 'level'), [
    (0.0, WindLevel.NORMAL), (9.99, WindLevel.NORMAL), (10.0, WindLevel.RESTRICTED),
    (17.0, WindLevel.RESTRICTED), (17.01, WindLevel.ANCHOR), (20.0, WindLevel.ANCHOR),
    (20.01, WindLevel.STOP), (40.0, WindLevel.STOP),
])
def test_colours_follow_the_papers_levels(snap: Snapshot, params: MarkerParams, speed: float,
                                          level: WindLevel) -> None:
    """The arrow and its label take the colour of the paper's level of the wind speed."""
    assert wind_level(speed) is level
    m = by_key(marker_array(snap._replace(wind=(0.0, speed, 0.0)), params))
    label = m['wind', 1]
    assert (label.color.r, label.color.g, label.color.b, label.color.a) == LEVEL_COLOURS[level]
    if speed > 0.0:
        c = m['wind', 0].color
        assert (c.r, c.g, c.b, c.a) == LEVEL_COLOURS[level]
    assert label.text.endswith(markers.LEVEL_TEXT[level])


def test_a_given_level_overrides_the_speed(snap: Snapshot, params: MarkerParams) -> None:
    """A level from the safety monitor (a diagnostic level 0-3, or a WindLevel) sets the colour."""
    assert len(set(LEVEL_COLOURS.values())) == len(WindLevel)
    for level, expected in [(0, WindLevel.NORMAL), (1, WindLevel.RESTRICTED), (2, WindLevel.STOP),
                            (3, WindLevel.STALE), (WindLevel.ANCHOR, WindLevel.ANCHOR)]:
        c = by_key(marker_array(snap, params, level=level))['wind', 0].color
        assert (c.r, c.g, c.b, c.a) == LEVEL_COLOURS[expected]
    with pytest.raises(ValueError, match=r'unknown wind level 7 \(known: 0 NORMAL'):
        marker_array(snap, params, level=7)


def test_tension_label(snap: Snapshot, params: MarkerParams) -> None:
    """The label shows the tension at the rope's middle; a slack rope turns red."""
    m = by_key(marker_array(snap, params))
    label = m['tension', 0]
    assert label.type == M.TEXT_VIEW_FACING
    assert label.text == f'T = {snap.tension / 1000:.4g} kN'
    assert_allclose(xyz(label.pose.position), (np.array(snap.boom_tip) + snap.hook) / 2, atol=1e-12)
    slack = by_key(marker_array(snap._replace(tension=-3.5, slack=True), params))
    assert slack['tension', 0].text == 'T = -3.5 N (slack)'
    assert (slack['rope', 0].color.r, slack['rope', 0].color.g) == (0.9, 0.0)
    assert markers.tension_text(1.30521) == 'T = 1.305 N'


def test_every_array_has_the_same_parts(snap: Snapshot, params: MarkerParams) -> None:
    """Ids, namespaces and frame are stable, stamped in sim time, and never expire."""
    arrays = [marker_array(snap, params), marker_array(snap._replace(wind=(0.0, 0.0, 0.0)), params)]
    tunnel = config.resolve([TUNNEL])
    sim = Simulation(config.to_sim_params(tunnel))
    arrays.append(marker_array(sim.step(), MarkerParams.from_values(tunnel)))
    keys = [[(m.ns, m.id) for m in a.markers] for a in arrays]
    assert keys[0] == keys[1] == keys[2]
    assert len(set(keys[0])) == len(keys[0]) == 8
    assert {ns for ns, _ in keys[0]} == NAMESPACES
    for m in arrays[0].markers:
        assert m.header.frame_id == 'world'
        assert stamp_ns(m.header.stamp) == snap.time_ns
        assert (m.lifetime.sec, m.lifetime.nanosec) == (0, 0)
        assert m.action == M.ADD
        assert not m.frame_locked
    # The wind tunnel's fixed point has no jib and no turret (zero length): deleted, not drawn.
    t = by_key(arrays[2])
    assert t['crane', 1].action == t['crane', 2].action == M.DELETE
    assert t['crane', 0].action == t['rope', 0].action == M.ADD


def test_markers_survive_cdr(snap: Snapshot, params: MarkerParams) -> None:
    """A marker array serializes to CDR and reads back the same."""
    array = marker_array(snap, params)
    back = deserialize(serialize(array), markers.TOPIC.msgtype)
    for a, b in zip(array.markers, back.markers, strict=True):
        assert (a.ns, a.id, a.type, a.action, a.text) == (b.ns, b.id, b.type, b.action, b.text)
        assert [xyz(p) for p in a.points] == [xyz(p) for p in b.points]
        assert xyz(a.pose.position) == xyz(b.pose.position)


def test_schedule_in_sim_time() -> None:
    """Markers go out on the first tick, then on the first tick of each period."""
    period = markers.period_ns(20.0)
    assert period == 50_000_000
    last = None
    sent = []
    for k in range(1, 301):  # 3 s of 100 Hz ticks
        t = k * 10_000_000
        if markers.due(t, last, period):
            sent.append(t)
            last = t
    assert len(sent) == 61
    assert sent[:3] == [10_000_000, 50_000_000, 100_000_000]
    assert sent[-1] == 3_000_000_000
    assert markers.period_ns(0.0) is None
    with pytest.raises(ParameterError, match=r'markers.rate_hz must be positive or 0 \(off\), got -1.0'):
        markers.period_ns(-1.0)


def test_params_from_parameter_values() -> None:
    """MarkerParams reads the parameter table, with the wind tunnel's own arrow scale."""
    p = MarkerParams.from_values(config.resolve([TUNNEL]))
    assert p == MarkerParams((0.1, 0.03, 0.07), 0.0, 1.0, 0.02, 'world')
    assert MarkerParams.from_values({}) == MarkerParams()
    with pytest.raises(ParameterError, match=r"'markers.wind_arrow_scale' = -1.0 is outside"):
        MarkerParams.from_values({'markers.wind_arrow_scale': -1.0})


# Layouts ------------------------------------------------------------------------------------

FIELD = re.compile(r'\.(@?\w+(?:\([^)]*\))?)|\[([^\]]*)\]|\{(\w+)==[^}]*\}')


def check_path(path: str, topics: dict[str, Any]) -> str:
    """Check a Foxglove message path against the published types; return its topic.

    Args:
        path: '/topic.field[index]{key=="value"}.field.@function'.
        topics: Topic -> msgtype (a type name) or a set of the fields of a user script's output.
    """
    topic = re.match(r'/[\w/]*', path).group()  # type: ignore[union-attr]
    assert topic in topics, f'{path}: topic {topic} is not published'
    rest = path[len(topic):]
    tokens = [m for m in FIELD.finditer(rest)]
    assert ''.join(m.group() for m in tokens) == rest, f'{path}: cannot parse'
    kind: Any = topics[topic]
    if isinstance(kind, set):
        (first, *more) = tokens
        assert first.group(1) in kind and not more, f'{path}: not a field of the script output'
        return topic
    node: Any = (2, kind)  # Nodetype.NAME
    for m in tokens:
        name, index, filt = m.groups()
        if name is not None and name.startswith('@'):  # a function (@norm, @add(20)...): a value
            node = (1, 'float64')
            continue
        if index is not None:
            assert node[0] in (3, 4), f'{path}: [{index}] on a field that is not an array'
            node = node[1][0]
            continue
        fields = dict(TYPESTORE.fielddefs[node[1]][1])
        if filt is not None:
            assert filt in fields, f'{path}: no field {filt} to filter on in {node[1]}'
            continue
        assert name in fields, f'{path}: no field {name} in {node[1]}'
        node = fields[name]
    assert node[0] in (1, 3, 4), f'{path}: ends on a message, not a value'
    return topic


def published() -> dict[str, Any]:
    """Return what the node publishes: topic -> message type."""
    topics: dict[str, Any] = {resolve(t.name): t.msgtype for t in (*OUTPUTS.values(), *STABILITY_OUTPUTS.values())}
    topics[resolve(markers.TOPIC.name)] = markers.TOPIC.msgtype
    topics['/diagnostics'] = 'diagnostic_msgs/msg/DiagnosticArray'
    return topics


def test_foxglove_layout_names_published_topics() -> None:
    """The Foxglove layout parses and uses only the node's topics, fields and its own scripts."""
    doc = json.loads((ROOT / 'foxglove' / 'crane_wind_sim.json').read_text(encoding='utf-8'))
    topics = published()
    assert resolve(markers.TOPIC.name) == MARKERS_TOPIC
    # User scripts read published topics and write /studio_script/ topics of the fields they return.
    for script in doc['userNodes'].values():
        code = script['sourceCode']
        inputs = json.loads(re.search(r'export const inputs = (\[.*\]);', code).group(1))  # type: ignore[union-attr]
        output = json.loads(re.search(r'export const output = (".*");', code).group(1))  # type: ignore[union-attr]
        fields = re.search(r'type Output = \{(.*)\};', code).group(1)  # type: ignore[union-attr]
        assert inputs and all(t in topics for t in inputs), inputs
        assert output.startswith('/studio_script/') and output not in topics
        topics[output] = set(re.findall(r'(\w+): number', fields))
    panels = doc['configById']
    three_d = [c for k, c in panels.items() if k.startswith('3D!')]
    assert len(three_d) == 1
    assert three_d[0]['followTf'] == 'world'
    assert set(three_d[0]['topics']) == {MARKERS_TOPIC}
    assert set(three_d[0]['topics'][MARKERS_TOPIC]['namespaces']) == NAMESPACES
    plotted = set()
    for key, panel in panels.items():
        assert key.split('!')[0] in ('3D', 'Plot'), key
        for series in panel.get('paths', []):
            plotted.add(check_path(series['value'], topics))
    assert {'/joint_states', '/load/bryant_angles', '/diagnostics', '/studio_script/swing_angles',
            '/studio_script/wind_safety', '/studio_script/load_moment', '/crane/outrigger_reactions',
            '/crane/tipping_margin'} <= plotted

    def leaves(tree: Any) -> list[str]:
        return [tree] if isinstance(tree, str) else leaves(tree['first']) + leaves(tree['second'])

    assert sorted(leaves(doc['layout'])) == sorted(panels)


def test_foxglove_load_moment_script_reads_what_the_node_reports() -> None:
    """The layout's load-moment script looks up the status name and value keys that /diagnostics sends."""
    from crane_wind_sim.ros.diagnostics import load_moment_status

    doc = json.loads((ROOT / 'foxglove' / 'crane_wind_sim.json').read_text(encoding='utf-8'))
    code = doc['userNodes']['load-moment']['sourceCode']
    lift = config.to_lift_params({})
    snap = Simulation(config.to_sim_params({})).snapshot()
    status = load_moment_status(config.NODE_NAME, snap, lift, None)
    assert re.search(r'const STATUS = "(.*)";', code).group(1) == status.name  # type: ignore[union-attr]
    keys = set(re.findall(r'values\.(?:get|has)\("([^"]+)"\)', code))
    assert keys == {'utilisation (%)', 'working radius (m)', 'dynamic load (kg)', 'rated load (kg)'}
    assert keys <= dict(status.values).keys()
    levels = [p['value'] for p in doc['configById']['Plot!safety']['paths']]
    assert f'/diagnostics.status[:]{{name=="{status.name}"}}.level' in levels


def test_check_path_refuses_what_is_not_published() -> None:
    """The layout check catches a wrong topic, a wrong field and a message that is not a value."""
    topics = published()
    for bad, match in [('/rope/tensions.wrench', 'not published'), ('/load/pose.pose.posit.x', 'no field posit'),
                       ('/load/pose.pose', 'ends on a message'), ('/load/pose.pose[0]', 'not an array')]:
        with pytest.raises(AssertionError, match=match):
            check_path(bad, topics)
    assert check_path('/load/wind.vector.@norm', topics) == '/load/wind'


def test_rviz_config_shows_the_markers_in_world() -> None:
    """The RViz config parses and shows the markers topic, every namespace, in frame world."""
    doc = yaml.safe_load((ROOT / 'rviz' / 'crane_wind_sim.rviz').read_text(encoding='utf-8'))
    manager = doc['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == 'world'
    (display,) = [d for d in manager['Displays'] if d['Class'] == 'rviz_default_plugins/MarkerArray']
    assert display['Topic']['Value'] == MARKERS_TOPIC
    assert display['Enabled'] is True
    assert display['Namespaces'] == dict.fromkeys(NAMESPACES, True)


# The bag ------------------------------------------------------------------------------------


def test_simulate_writes_markers_that_round_trip(tmp_path: Path) -> None:
    """simulate --markers writes the markers at markers.rate_hz of sim time, showing the outputs."""
    out = tmp_path / 'run'
    assert main(['simulate', '--scenario', 'paper-crane-cycle', '--duration', '0.5', '-p', 'markers.rate_hz:=10.0',
                 '--markers', '--out', str(out), '--quiet']) == 0
    msgs = list(read_messages(out))
    marks = [m for m in msgs if m.topic == MARKERS_TOPIC]
    assert [m.time_ns for m in marks] == [10_000_000, *range(100_000_000, 500_000_001, 100_000_000)]
    poses = {m.time_ns: m.msg.pose for m in msgs if m.topic == '/load/pose'}
    tips = {m.time_ns: m.msg.point for m in msgs if m.topic == '/crane/boom_tip'}
    for m in marks:
        assert m.msg.__msgtype__ == markers.TOPIC.msgtype
        parts = by_key(m.msg)
        assert len(parts) == 8
        assert stamp_ns(parts['load', 0].header.stamp) == m.time_ns
        assert xyz(parts['load', 0].pose.position) == xyz(poses[m.time_ns].position)
        assert xyz(parts['rope', 0].points[0]) == xyz(tips[m.time_ns])
        assert parts['wind', 1].text.endswith('m/s: normal work')


def test_simulate_without_markers(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Without --markers the bag has no markers; --markers with markers.rate_hz 0 is an error."""
    out = tmp_path / 'plain'
    args = ['simulate', '--scenario', 'paper-wind-tunnel', '--duration', '0.1', '--quiet']
    assert main([*args, '--out', str(out)]) == 0
    assert all(m.topic != MARKERS_TOPIC for m in read_messages(out))
    assert main([*args, '--out', str(tmp_path / 'off'), '--markers', '-p', 'markers.rate_hz:=0.0']) == 2
    assert 'error: --markers needs markers.rate_hz > 0' in capsys.readouterr().err
    assert not (tmp_path / 'off').exists()
