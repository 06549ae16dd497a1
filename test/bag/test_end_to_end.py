"""The node fed by ``play`` from the anemometer bag, recorded by ``record``, passes ``validate``.

And replays exactly: a live node under CPU load, real gusts, commands at irregular times from
another process, runtime parameter changes, at real time or as fast as possible, with fused
anemometers and stale wind: validate's re-simulation reproduces it to the bit.
"""

from __future__ import annotations

import subprocess
import sys
import time
from typing import TYPE_CHECKING

import pytest
import yaml
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from crane_wind_sim.bag.keys import PARAMS_KEY
from crane_wind_sim.bag.shipped import ANEMOMETER_BAG, CRANE_GUSTS_BAG
from crane_wind_sim.bag.validate import Tolerances, format_report, validate
from crane_wind_sim.resources import share_path
from crane_wind_sim.testing import Probe

from .ros_support import ROOT, Command, matched
from .support import altered_poses, copy_bag, shift, snapshot_count, twist

if TYPE_CHECKING:
    from pathlib import Path

TUNNEL = share_path('msg_config', 'paper_wind_tunnel.yaml')
CRANE = share_path('msg_config', 'paper_crane.yaml')
PLAYED_S = 5.0


def recorded_parameters(bag: Path) -> bool:
    """Tell whether a recording's snapshot holds the node's parameters yet."""
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        return PARAMS_KEY in (info.get('custom_data') or {})
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return False


@pytest.mark.slow
def test_node_fed_by_play_from_the_anemometer_bag_validates(tmp_path: Path) -> None:
    """5 s of the real anemometer record through the live node re-simulate within 1 % of scale.

    With the wind inputs timed by the node's load/wind the re-simulation is in fact exact: the
    node and the offline simulator step the same core with the same inputs.
    """
    bag = tmp_path / 'live'
    node = Command(['--ros-args', '--params-file', str(TUNNEL)], module='crane_wind_sim.ros.executable')
    recorder = Command(['record', '-o', str(bag), '--flush-interval', '0.5'])
    player = Command(['play', str(share_path('bags', ANEMOMETER_BAG)), '--start-offset', '100',
                      '--playback-duration', str(PLAYED_S), '--start-paused'])
    try:
        with Probe() as p:
            p.wait_for(lambda: p.probe.count_publishers('/load/pose') and p.probe.count_subscribers('/load/pose'),
                    what='the node and the recorder')
            p.wait_for(lambda: p.probe.count_publishers('/wind/velocity') and p.probe.count_subscribers('/wind/velocity') >= 2,
                    what='the player, matched by the node and the recorder')
            p.wait_for(lambda: recorded_parameters(bag), what="the node's parameters in the recording")
            p.wait_for(lambda: matched(player.stderr(), '/wind/velocity') >= 2,  # best effort: no message lost
                    what="the player's wind matched by the node and the recorder")
            p.trigger('/crane_wind_sim_player/resume')
            code, _, err = player.wait()
            assert code == 0, err
            flushed = snapshot_count(bag)
            p.wait_for(lambda: snapshot_count(bag) > flushed, what='a flush after the playback')
    finally:
        player.stop()
        rec_code, _, rec_err = recorder.stop()
        node_code, _, node_err = node.stop()
    assert rec_code == 0, rec_err
    assert node_code == 0, node_err

    report = validate(bag, time_base='receive')  # the approximate path; auto takes ~/applied/*
    text = format_report(report)
    assert report.time_base == 'receive' and not report.exact_inputs, text
    assert 'approximate replay' in text
    assert report.inputs >= 0.9 * PLAYED_S * 20, text
    assert report.passed, text
    differ, ticks = report.wind_ticks or (0, 0)
    assert ticks > 0.9 * PLAYED_S * 100
    assert differ <= 0.01 * ticks, text


REPAIR_S = 3.5
"""How long the recording goes on after the inputs, s: past Fast DDS's heartbeat period (3 s)."""
SETUPS = {
    'real time at 100 Hz': {
        'params': ['-p', 'wind.timeout:=0.3', '-p', 'wind.stale_policy:=zero'],
        'play': [],
        'commander': [],
        'record': [],
    },
    'as fast as possible at 250 Hz, fused anemometers': {
        'params': ['-p', 'rate_hz:=250.0', '-p', 'real_time_factor:=0.0', '-p', 'wind.timeout:=0.3',
                   '-p', 'wind.stale_policy:=zero', '-p', 'anemometers.topics:=[/mast/wind]',
                   '-p', 'anemometers.types:=[velocity]', '-p', 'anemometers.heights:=[12.0]'],
        'play': ['--remap', '/wind/velocity:=/mast/wind'],
        'commander': ['--wind-speed'],
        # Not every output: as fast as possible the node makes ~25 times more than in real time.
        'record': ['/load/pose', '/rope/tension', '/joint_states', '/crane/boom_tip', '/joint_commands',
                   '/wind/speed', '/mast/wind', '/crane_wind_sim/applied/joint_commands',
                   '/crane_wind_sim/applied/wind', '/crane_wind_sim/applied/parameters', '/parameter_events'],
    },
}


def set_parameters(p: Probe, **values: float) -> None:
    """Set the node's parameters over its service; assert they were taken."""
    client = p.probe.create_client(SetParameters, '/crane_wind_sim/set_parameters')
    p.wait_for(client.service_is_ready, what='the parameter service')
    request = SetParameters.Request(parameters=[Parameter(k.replace('__', '.'), value=v).to_parameter_msg()
                                                for k, v in values.items()])
    future = client.call_async(request)
    p.wait_for(future.done, what='the parameter service to answer')
    assert all(r.successful for r in future.result().results), future.result()


@pytest.mark.slow
@pytest.mark.parametrize('setup', sorted(SETUPS))
def test_a_live_run_under_load_replays_exactly(tmp_path: Path, setup: str) -> None:
    """Under CPU load, with real gusts, irregular commands and runtime changes, validate reproduces the live run.

    The same bag with the pose moved by 5 cm or twisted by 2 deg fails; without the applied topics
    it validates approximately and says so.
    """
    s = SETUPS[setup]
    bag = tmp_path / 'live'
    busy = subprocess.Popen([sys.executable, '-c', 'while True: pass'], stdin=subprocess.DEVNULL)
    node = Command(['--ros-args', '--params-file', str(CRANE), *s['params']], module='crane_wind_sim.ros.executable')
    recorder = Command(['record', '-o', str(bag), '--flush-interval', '0.5', *s['record']])
    player = Command(['play', str(share_path('bags', CRANE_GUSTS_BAG)), '--start-offset', '510',
                      '--playback-duration', '4', '--start-paused', *s['play']])
    commander = None
    try:
        with Probe() as p:
            p.wait_for(lambda: p.probe.count_publishers('/load/pose') and p.probe.count_subscribers('/load/pose'), what='the node and the recorder')
            p.wait_for(lambda: recorded_parameters(bag), what="the node's parameters in the recording")
            commander = subprocess.Popen(
                [sys.executable, '-m', 'test.bag.irregular_commands', '--seed', '7', '--count', '60', *s['commander']],
                cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            )
            p.trigger('/crane_wind_sim_player/resume')
            time.sleep(1.5)
            set_parameters(p, air__density=1.4)
            time.sleep(1.0)
            set_parameters(p, load__drag_coefficient=1.3)
            time.sleep(0.5)
            set_parameters(p, commands__timeout=0.2)
            _, err = commander.communicate(timeout=60)
            assert commander.returncode == 0, err
            code, _, err = player.wait()
            assert code == 0, err
            # The stale policy takes the wind to calm. And an applied change the recorder lost in
            # transit (as fast as possible the outputs flood it) comes again at the writer's next
            # heartbeat, which Fast DDS sends every 3 s: the recording goes on past one.
            time.sleep(REPAIR_S)
            flushed = snapshot_count(bag)
            p.wait_for(lambda: snapshot_count(bag) > flushed, what='a flush after the inputs')
    finally:
        busy.kill()
        busy.wait()
        if commander is not None and commander.poll() is None:
            commander.kill()
        player.stop()
        rec_code, _, rec_err = recorder.stop()
        node_code, _, node_err = node.stop()
    assert rec_code == 0, rec_err
    assert node_code == 0, node_err

    report = validate(bag)
    text = format_report(report)
    assert report.time_base == 'applied', text
    assert report.parameter_changes == 3, text
    assert report.reproduced and report.passed, text
    assert 'exact replay: the run reproduced' in text
    position = next(q for q in report.quantities if q.name == 'position')
    assert position.samples > 100 and position.max <= 1e-9, text

    # A 5 cm shift or a 2 deg twist is no exact replay, and fails against limits of 3 cm and 1 deg;
    # against 1 % of the scales too where the run is short (in real time the swing is about 2.5 m).
    # As fast as possible the run lasts minutes of sim time, each validation of it about 13 s: the
    # shift alone shows that its check sees 5 cm (test_validate.py holds the rest on short runs).
    limits = Tolerances(position_m=0.03, angle_deg=1.0)
    altered = (('shifted', shift(0.05)), ('twisted', twist(2.0)))
    for name, alter in altered if setup == 'real time at 100 Hz' else altered[:1]:
        changed = altered_poses(bag, tmp_path / name, alter)
        strict = validate(changed, tolerances=limits)
        assert not strict.passed and not strict.reproduced, format_report(strict)
        if setup == 'real time at 100 Hz':
            assert not validate(changed).passed
    if setup == 'real time at 100 Hz':  # the fused run has no receive-time replay
        plain = copy_bag(bag, tmp_path / 'plain', times=lambda topic, t, _d: None if '/applied/' in topic else t)
        approximate = validate(plain)
        assert approximate.time_base == 'receive' and not approximate.exact_inputs
        assert 'approximate replay: inputs placed by their receive times' in format_report(approximate)
