"""Tests for crane_wind_sim.bag.validate and ``crane-wind-sim validate``."""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import (
    BagError,
    BagWriter,
    bag_info,
    qos_profile,
    read_custom_data,
    read_messages,
)
from crane_wind_sim.bag.keys import LOG_TIME_KEY, PARAMS_KEY, SOURCE_KEY
from crane_wind_sim.bag.qos import dump_qos
from crane_wind_sim.bag.shipped import GOLDEN_BAGS
from crane_wind_sim.bag.validate import compare_runs, format_report, validate
from crane_wind_sim.bag.validate.scales import Tolerances, variation
from crane_wind_sim.messages.interface import TYPESTORE
from crane_wind_sim.resources import share_path
from crane_wind_sim.scenarios.builtin import SCENARIOS
from crane_wind_sim.stamps import stamp

from .support import altered_poses, copy_bag, shift, twist

if TYPE_CHECKING:
    from pathlib import Path

T = TYPESTORE.types
TUNNEL_PARAMS = SCENARIOS['paper-wind-tunnel'].param_path()
DT = 10_000_000
STEP = 50_000_000  # the wind tunnel input bag: 20 Hz
EPOCH = 1_700_000_000 * 10**9


@pytest.fixture(scope='module')
def tunnel_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 3 s offline run of the wind tunnel (its input bag), all topics."""
    out = tmp_path_factory.mktemp('run') / 'tunnel'
    assert main(['simulate', '--scenario', 'paper-wind-tunnel', '--duration', '3.0', '--out', str(out), '--quiet']) == 0
    return out


@pytest.mark.parametrize('scenario', sorted(GOLDEN_BAGS))
def test_golden_bags_validate_the_current_code(scenario: str, capsys: pytest.CaptureFixture[str]) -> None:
    """The shipped golden bags re-simulate to within rounding (1e-8 of each quantity's scale)."""
    bag = share_path('bags', GOLDEN_BAGS[scenario])
    assert main(['validate', str(bag), '--tolerance', '1e-6', '--no-plots']) == 0
    out = capsys.readouterr().out
    assert 'time base: log' in out
    assert 'parameters: recorded in the bag' in out
    assert re.search(r'wind at the load differs from the recorded load/wind at 0 of \d+ ticks', out)
    assert out.strip().endswith('PASS: every maximum error within 1e-06 % of its scale')


def test_a_changed_parameter_fails(tunnel_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A heavier load than recorded fails: exit 1, the failing quantities marked."""
    assert main(['validate', str(tunnel_run), '-p', 'load.mass:=0.2', '--no-plots']) == 1
    out = capsys.readouterr().out
    assert re.search(r'^tension .*FAIL$', out, re.MULTILINE)
    (slew,) = [line for line in out.splitlines() if line.startswith('joint slew')]
    assert 'FAIL' not in slew
    assert out.strip().splitlines()[-1] == 'FAIL: a maximum error above 1 % of its scale'


def test_plots_and_report(tunnel_run: Path, tmp_path: Path) -> None:
    """Overlay PNGs are drawn; the report lists RMS and max per quantity and the Fig. 10 figures."""
    report = validate(tunnel_run, plots=tmp_path / 'plots')
    assert report.passed
    assert [q.name for q in report.quantities] == [
        'position', 'orientation', 'tension', 'joint slew', 'joint telescope', 'joint luff', 'joint winch',
    ]
    assert all(q.samples == 300 and q.rms == q.max == 0.0 for q in report.quantities)
    assert sorted(p.name for p in report.plots) == [
        'bryant_angles.png', 'fig10_x_variation.png', 'joints.png', 'position.png', 'tension.png',
    ]
    assert all(p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' for p in report.plots)


def test_fig10_variation_definition() -> None:
    """dX = 100 (X_sim - X_rec) / X_rec, leaving out |X_rec| < 1 % of its peak."""
    v = variation(np.array([1e9, 2e9, 3e9, 4e9]), np.array([0.0, 1.1, 1.8, 5.0]), np.array([0.0, 1.0, 2.0, 0.001]))
    np.testing.assert_allclose(v.percent, [10.0, -10.0])
    np.testing.assert_allclose(v.time_s, [2.0, 3.0])
    assert v.left_out == 2
    assert v.max_abs == pytest.approx(10.0)
    assert v.rms == pytest.approx(10.0)


def test_parameters_come_from_params_when_not_recorded(tunnel_run: Path, tmp_path: Path) -> None:
    """Without recorded parameters validate asks for --params, and works with them."""
    bare = copy_bag(tunnel_run, tmp_path / 'bare', times=lambda _t, t, _d: t, custom={})
    with pytest.raises(BagError, match=r'no parameters recorded in the bag .*give them with --params FILE'):
        validate(bare)
    assert validate(bare, params=[TUNNEL_PARAMS]).passed


def test_stamps_off_the_tick_grid_are_refused(tunnel_run: Path) -> None:
    """Parameters of another rate than the recording's are caught: stamps are not ticks."""
    with pytest.raises(BagError, match=r'/load/pose stamp 0\.01 s is not a tick of the simulation at 30 Hz'):
        validate(tunnel_run, overrides=['rate_hz:=30.0'])


def receive_times(run: Path, *, seed: int = 1) -> Any:
    """Return a times() for copy_bag that turns a sim-time run into what a live recorder logs.

    Outputs of the tick ending at stamp s are received at EPOCH + s + a delay of 0.2-2 ms; an
    input the run applied before the tick starting at s arrives at a random time between the
    outputs stamped s and s + dt (before the first output for s = 0), as the node would take it.
    """
    rng = np.random.default_rng(seed)
    delays: dict[int, int] = {}

    def received(stamp: int) -> int:
        if stamp not in delays:
            delays[stamp] = int(rng.integers(200_000, 2_000_000))
        return EPOCH + stamp + delays[stamp]

    def times(topic: str, log_ns: int, _data: bytes) -> int:
        if topic in ('/wind/speed', '/wind/velocity', '/joint_commands'):
            start = -(-log_ns // DT) * DT  # the tick it was applied at starts here
            low = received(start) if start > 0 else EPOCH
            return int(rng.integers(low + 1, received(start + DT)))
        return received(log_ns)

    return times


def test_live_bag_inputs_are_placed_by_receive_time(tunnel_run: Path, tmp_path: Path) -> None:
    """A bag logged at receive times re-simulates exactly when inputs map to the next output's tick."""
    live = copy_bag(tunnel_run, tmp_path / 'live', times=receive_times(tunnel_run),
                    custom={**read_custom_data(tunnel_run), SOURCE_KEY: 'record', LOG_TIME_KEY: 'receive'})
    report = validate(live, tolerance_pct=1e-9)
    assert report.time_base == 'receive'
    assert report.passed
    assert report.wind_ticks == (0, 300)
    assert all(q.max == 0.0 for q in report.quantities)
    # Taking the receive times for sim times puts every input after the end: the load stays still.
    assert not validate(live, time_base='log').passed


def tracker_poses(run: Path, *, rate_hz: float = 30.0, offset_m: float = 0.0, noise_m: float = 2e-7,
                  frame: str = 'world') -> list[tuple[int, Any]]:
    """Return measured poses: the run's load pose at rate_hz between ticks, with noise and offset."""
    poses = [(m.time_ns, m.msg) for m in read_messages(run, topics={'/load/pose': 'geometry_msgs/msg/PoseStamped'})]
    t = np.array([0] + [x[0] for x in poses], dtype=float)
    xyz = np.array([[0.0, 0.0, 1.0 - 0.28 - 0.035]] + [
        [p.pose.position.x, p.pose.position.y, p.pose.position.z] for _, p in poses])
    quat = np.array([[1.0, 0.0, 0.0, 0.0]] + [
        [p.pose.orientation.w, p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z] for _, p in poses])
    rng = np.random.default_rng(3)
    out = []
    for k in range(1, int(t[-1] * 1e-9 * rate_hz)):
        ts = k / rate_hz * 1e9 + 1234.0
        p = [np.interp(ts, t, xyz[:, i]) + offset_m + rng.normal(0.0, noise_m) for i in range(3)]
        q = [np.interp(ts, t, quat[:, i]) for i in range(4)]
        n = float(np.linalg.norm(q))
        ns = round(ts)
        header = T['std_msgs/msg/Header'](
            stamp=stamp(ns, T['builtin_interfaces/msg/Time']), frame_id=frame)
        pose = T['geometry_msgs/msg/Pose'](
            position=T['geometry_msgs/msg/Point'](x=p[0], y=p[1], z=p[2]),
            orientation=T['geometry_msgs/msg/Quaternion'](w=q[0] / n, x=q[1] / n, y=q[2] / n, z=q[3] / n))
        out.append((EPOCH + ns, T['geometry_msgs/msg/PoseStamped'](header=header, pose=pose)))
    return out


def experiment(run: Path, path: Path, **tracker: Any) -> Path:
    """A measured experiment: the run's wind inputs and tracker poses, logged from EPOCH, no outputs."""
    return copy_bag(
        run, path, times=lambda _t, t, _d: EPOCH + t, custom={PARAMS_KEY: read_custom_data(run)[PARAMS_KEY]},
        topics={'/wind/speed'}, extra=[('/tracker/pose', 'geometry_msgs/msg/PoseStamped', tracker_poses(run, **tracker))],
    )


def test_reference_poses_of_an_experiment(tunnel_run: Path, tmp_path: Path) -> None:
    """--reference compares measured poses (off the tick grid, from the bag's start) with the run."""
    bag = experiment(tunnel_run, tmp_path / 'experiment')
    report = validate(bag, reference='/tracker/pose')
    assert report.time_base == 'bag start'
    assert [q.name for q in report.quantities] == ['position', 'orientation']
    position = report.quantities[0]
    assert position.samples == 89
    assert 1e-7 < position.rms < 1e-5  # the tracker's noise
    assert report.passed
    shifted = experiment(tunnel_run, tmp_path / 'shifted', offset_m=0.0005)
    assert not validate(shifted, reference='/tracker/pose').passed


def test_bad_references(tunnel_run: Path, tmp_path: Path) -> None:
    """A missing reference topic, one of another type or in another frame: one-line errors."""
    with pytest.raises(BagError, match=r"no reference topic '/tracker' in the bag"):
        validate(tunnel_run, reference='/tracker')
    with pytest.raises(BagError, match=r"reference '/wind/speed' has type 'std_msgs/msg/Float64', expected one of"):
        validate(tunnel_run, reference='/wind/speed')
    camera = experiment(tunnel_run, tmp_path / 'camera', frame='camera')
    with pytest.raises(BagError, match=r"reference '/tracker/pose' at \d+ ns is in frame 'camera', not the simulation frame 'world'"):
        validate(camera, reference='/tracker/pose')


def test_nothing_to_compare(tunnel_run: Path, tmp_path: Path) -> None:
    """A bag of inputs only cannot be validated without a reference."""
    inputs = copy_bag(tunnel_run, tmp_path / 'inputs', times=lambda _t, t, _d: t, topics={'/wind/speed'})
    with pytest.raises(BagError, match=r'nothing to compare: no messages on /load/pose, /rope/tension, /joint_states'):
        validate(inputs)


def test_sensor_qos_survives_copy(tunnel_run: Path) -> None:
    """(Helper check) the run's wind topic is offered best effort, as simulate writes it."""
    (wind,) = [t for t in bag_info(tunnel_run).topics if t.topic == '/wind/speed']
    assert dump_qos(wind.qos) == qos_profile(reliability='best_effort', depth=5)


def test_live_wind_inputs_are_aligned_to_the_node_load_wind(tunnel_run: Path, tmp_path: Path) -> None:
    """Wind inputs the node took a tick later than their receive time says are moved by load/wind."""
    late_inputs = copy_bag(  # every other wind sample reaches the 'node' one tick late
        SCENARIOS['paper-wind-tunnel'].inputs_path(), tmp_path / 'late_inputs',
        times=lambda _t, t, _d: t + DT if t % (4 * STEP) == STEP else t,
    )
    run = tmp_path / 'late_run'
    assert main(['simulate', '--params', str(TUNNEL_PARAMS), '--inputs', str(late_inputs), '--duration', '3.0',
                 '--out', str(run), '--quiet']) == 0
    place = receive_times(run)

    def times(topic: str, log_ns: int, data: bytes) -> int:
        if topic == '/wind/speed' and log_ns % (4 * STEP) == STEP + DT:
            log_ns -= DT  # received in time for the earlier tick, but taken a tick later
        return place(topic, log_ns, data)

    live = copy_bag(run, tmp_path / 'live', times=times,
                    custom={**read_custom_data(run), SOURCE_KEY: 'record', LOG_TIME_KEY: 'receive'})
    report = validate(live, tolerance_pct=1e-9)
    assert report.aligned > 0
    assert report.wind_ticks == (0, 300)
    assert report.passed
    unaligned = validate(live, align_wind=False)
    assert unaligned.aligned == 0
    assert unaligned.wind_ticks is not None and unaligned.wind_ticks[0] > 0
    assert max(q.max for q in unaligned.quantities) > 0.0


def test_live_wind_inputs_the_recorder_logged_late_are_moved_back(tunnel_run: Path, tmp_path: Path) -> None:
    """A busy recorder logs wind inputs ticks after the node took them: load/wind moves them back."""
    place = receive_times(tunnel_run)
    lag = 3 * DT  # one wind sample in two logged three ticks after the tick that took it

    def times(topic: str, log_ns: int, data: bytes) -> int:
        received = place(topic, log_ns, data)
        return received + lag if topic == '/wind/speed' and log_ns % (2 * STEP) == STEP else received

    live = copy_bag(tunnel_run, tmp_path / 'live', times=times,
                    custom={**read_custom_data(tunnel_run), SOURCE_KEY: 'record', LOG_TIME_KEY: 'receive'})
    report = validate(live, tolerance_pct=1e-9)
    assert report.aligned >= 25  # 3 s of 20 Hz wind, every other sample late
    assert report.wind_ticks == (0, 300)
    assert report.passed, format_report(report)
    unaligned = validate(live, align_wind=False)
    assert unaligned.wind_ticks is not None and unaligned.wind_ticks[0] >= 25 * 3


# Scales that mean something, exact replays, comparing two runs ----------------------------

GOLDEN_CYCLE = share_path('bags', GOLDEN_BAGS['paper-crane-cycle'])


def quantity(report: Any, name: str) -> Any:
    """Return the report's quantity of a name."""
    (q,) = [q for q in report.quantities if q.name == name]
    return q


def test_position_is_judged_on_the_swing_and_rejects_a_5_cm_shift(tmp_path: Path) -> None:
    """The crane cycle slews the load by metres; its swing about the tip is the scale, so 5 cm fails at 1 %."""
    report = validate(GOLDEN_CYCLE)
    position = quantity(report, 'position')
    travel = np.ptp(np.array([[m.msg.pose.position.x, m.msg.pose.position.y] for m in read_messages(
        GOLDEN_CYCLE, topics={'/load/pose': 'geometry_msgs/msg/PoseStamped'})]), axis=0).max()
    assert 1.0 < position.scale < travel / 2.0  # the swing, not the travel with the slew
    assert 'swing' in position.scale_is
    bag = altered_poses(GOLDEN_CYCLE, tmp_path / 'shifted', shift(0.05))
    shifted = validate(bag)
    moved = quantity(shifted, 'position')
    assert moved.max == pytest.approx(0.05, rel=1e-6)
    assert not moved.passed and not shifted.passed
    assert all(q.passed for q in shifted.quantities if q.name != 'position')
    assert validate(bag, tolerances=Tolerances(position_m=0.06)).passed


def test_orientation_is_judged_in_degrees_and_rejects_a_2_degree_twist(tmp_path: Path) -> None:
    """A 2 deg turn of every recorded orientation fails at the default 1 % (any rotation is at most 180 deg)."""
    bag = altered_poses(GOLDEN_CYCLE, tmp_path / 'twisted', twist(2.0))
    twisted = validate(bag)
    turned = quantity(twisted, 'orientation')
    assert turned.unit == 'deg'
    assert turned.max == pytest.approx(2.0, rel=1e-6)
    assert not twisted.passed
    assert quantity(twisted, 'position').passed
    assert validate(bag, tolerances=Tolerances(angle_deg=2.5)).passed


def test_tension_is_judged_against_the_weight(tunnel_run: Path) -> None:
    """The tension's scale is m g of the recorded parameters."""
    report = validate(tunnel_run)
    tension = quantity(report, 'tension')
    assert tension.scale == pytest.approx(0.133 * 9.81, rel=1e-12)
    assert tension.limit == pytest.approx(0.01 * 0.133 * 9.81, rel=1e-12)


def test_offline_bags_replay_exactly_and_say_so(tunnel_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A bag of simulate is an exact replay, reproduced; --exact passes on it."""
    report = validate(tunnel_run)
    assert report.exact_inputs and report.reproduced
    assert main(['validate', str(tunnel_run), '--no-plots', '--exact']) == 0
    assert 'exact replay: the run reproduced' in capsys.readouterr().out


def test_bags_without_applied_topics_replay_approximately_and_say_so(
    tunnel_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    """A live bag without ~/applied/* takes receive times, says approximate, and --exact fails it."""
    live = copy_bag(tunnel_run, tmp_path / 'live', times=receive_times(tunnel_run),
                    custom={**read_custom_data(tunnel_run), SOURCE_KEY: 'record', LOG_TIME_KEY: 'receive'})
    report = validate(live)
    assert report.time_base == 'receive'
    assert not report.exact_inputs and not report.reproduced
    assert 'no ~/applied/* topics' in report.why_approximate
    assert main(['validate', str(live), '--no-plots', '--exact']) == 1
    captured = capsys.readouterr()
    assert 'approximate replay: inputs placed by their receive times (no ~/applied/* topics in the bag)' in captured.out
    assert 'did not replay exactly' in captured.err


def test_absolute_tolerances_must_be_finite_and_non_negative(tunnel_run: Path) -> None:
    """A NaN, infinite or negative tolerance is a BagError naming it."""
    for bad in (math.nan, math.inf, -1.0):
        with pytest.raises(BagError, match='tolerance position_m must be a finite non-negative number'):
            validate(tunnel_run, tolerances=Tolerances(position_m=bad))


@pytest.mark.slow
def test_against_compares_two_recorded_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """validate A --against B: a run against itself is exact; against a copy shifted 5 cm it fails on position."""
    same = compare_runs(GOLDEN_CYCLE, GOLDEN_CYCLE)
    assert same.passed and all(q.max == 0.0 for q in same.quantities)
    assert quantity(same, 'position').scale == quantity(validate(GOLDEN_CYCLE), 'position').scale
    shifted = altered_poses(GOLDEN_CYCLE, tmp_path / 'shifted', shift(0.05))
    assert main(['validate', str(shifted), '--against', str(GOLDEN_CYCLE), '--no-plots']) == 1
    out = capsys.readouterr().out
    assert f'against {GOLDEN_CYCLE}' in out
    assert re.search(r'^position .* FAIL$', out, re.MULTILINE)
    assert main(['validate', str(shifted), '--against', str(GOLDEN_CYCLE), '--no-plots',
                 '--tolerance-position', '0.051']) == 0


def test_malformed_applied_inputs_are_a_bag_error(tmp_path: Path) -> None:
    """An applied joint with both a velocity and a position, or a NaN applied wind, is named with its topic."""
    from crane_wind_sim.core import Applied
    from crane_wind_sim.messages.interface import applied_messages, parameter_event

    good = Applied((0.0,) * 4, (math.nan,) * 4, (0.0, 0.0, 0.0))
    for bad, match in (
        (good._replace(position=(0.5, math.nan, math.nan, math.nan)), 'applied slew: velocity 0.0 and position 0.5'),
        (good._replace(wind=(math.nan, 0.0, 0.0)), 'applied wind is not finite'),
    ):
        joints, wind = applied_messages(bad, 0)
        event = parameter_event(0, '/crane_wind_sim', {'rate_hz': ('double', 100.0)}, first=True)
        path = tmp_path / f'bad{len(list(tmp_path.iterdir()))}'
        with BagWriter(path) as writer:
            for topic, message in (('/crane_wind_sim/applied/joint_commands', joints),
                                   ('/crane_wind_sim/applied/wind', wind),
                                   ('/crane_wind_sim/applied/parameters', event)):
                writer.add_topic(topic, message.__msgtype__)
                writer.write(topic, 0, message)
        with pytest.raises(BagError, match=match):
            validate(path)


def _applied_bag(path: Path, parameter_events: list[tuple[int, Any]]) -> Path:
    """Write a bag of the applied topics at t = 0 and the given ~/applied/parameters events."""
    from crane_wind_sim.core import Applied
    from crane_wind_sim.messages.interface import applied_messages

    joints, wind = applied_messages(Applied((0.0,) * 4, (math.nan,) * 4, (0.0, 0.0, 0.0)), 0)
    with BagWriter(path) as writer:
        for topic, message in (('/crane_wind_sim/applied/joint_commands', joints), ('/crane_wind_sim/applied/wind', wind)):
            writer.add_topic(topic, message.__msgtype__)
            writer.write(topic, 0, message)
        writer.add_topic('/crane_wind_sim/applied/parameters', 'rcl_interfaces/msg/ParameterEvent')
        for i, (_, event) in enumerate(parameter_events):
            writer.write('/crane_wind_sim/applied/parameters', i, event)
        writer.add_topic('/load/pose', 'geometry_msgs/msg/PoseStamped')
        pose = T['geometry_msgs/msg/PoseStamped'](
            header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=1, nanosec=0), frame_id='world'),
            pose=T['geometry_msgs/msg/Pose'](position=T['geometry_msgs/msg/Point'](x=0.0, y=0.0, z=0.0),
                                              orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))
        writer.write('/load/pose', 10**9, pose)
    return path


def test_an_applied_stream_that_starts_again_is_refused(tmp_path: Path) -> None:
    """Two first-tick parameter events (a ~/reset during the recording) are one run too many."""
    from crane_wind_sim.messages.interface import parameter_event

    first = parameter_event(0, '/crane_wind_sim', {'rate_hz': ('double', 100.0)}, first=True)
    bag = _applied_bag(tmp_path / 'twice', [(0, first), (0, first)])
    with pytest.raises(BagError, match=r'twice: ~/applied/parameters starts again at 0 s \(a ~/reset'):
        validate(bag)


def test_a_bad_applied_parameter_change_names_the_bag_and_the_time(tmp_path: Path) -> None:
    """A recorded runtime change the parameters refuse is a BagError with the bag, the topic and the stamp."""
    from crane_wind_sim.messages.interface import parameter_event

    first = parameter_event(0, '/crane_wind_sim', {'rate_hz': ('double', 100.0)}, first=True)
    change = parameter_event(500_000_000, '/crane_wind_sim', {'joints.slew.min': ('double', 9.0)}, first=False)
    bag = _applied_bag(tmp_path / 'bad', [(0, first), (500_000_000, change)])
    with pytest.raises(BagError, match=r'bad: ~/applied/parameters at 0.5 s: .*crane.initial.slew'):
        validate(bag)
