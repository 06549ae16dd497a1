"""The simulator standard (simulation_interfaces 2.0.0) over DDS: the node's executable and a harness
written against the standard, in a subprocess that has the built package (standard_client.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from crane_wind_sim import config
from crane_wind_sim.bag.validate import format_report, validate
from crane_wind_sim.core import Simulation
from crane_wind_sim.core.rotation import quat_to_matrix
from crane_wind_sim.ros.sim_interfaces import MISSING
from crane_wind_sim.ros.trajectories import MISSING as TRAJECTORY_MISSING
from crane_wind_sim.testing import crane_simulator
from crane_wind_sim.testing.simulator import DEFAULT_PARAMS

from .support import ROOT, Process, probing, ros_args

TICK_NS = 10_000_000
"""1/rate_hz of the kit's parameter file (100 Hz)."""
OK, NOT_FOUND, FAILED, UNSUPPORTED = 1, 2, 4, 0
STOPPED, PLAYING, PAUSED = 0, 1, 2
ALREADY = 101
SUCCEEDED, CANCELED = 4, 5
"""action_msgs/GoalStatus."""
PARAMS = {'wind.timeout': 0.0}


def _swinging(sim: object, speed: float = 8.0) -> None:
    """Blow until the wind moves the load (its twist is then worth comparing).

    The wind is a held input, so sending it again changes nothing once it is in; it is sent again
    while the load has not moved, since a best-effort reader (the node's wind/speed) may lose the
    first message after its writer matched it.
    """
    pose = sim.output('pose')  # type: ignore[attr-defined]
    sim.wait_for(lambda: len(pose) > 0, what='a pose')  # type: ignore[attr-defined]
    first = pose.latest.pose.position.x
    deadline = time.monotonic() + 30.0
    while abs(pose.latest.pose.position.x - first) <= 1e-4:
        assert time.monotonic() < deadline, 'the wind did not move the load within 30 s'
        sim.wind(speed)  # type: ignore[attr-defined]
        end = time.monotonic() + 0.5
        while time.monotonic() < end and abs(pose.latest.pose.position.x - first) <= 1e-4:
            sim.spin(0.02)  # type: ignore[attr-defined]


def _client(scenario: str, env: dict[str, str]) -> dict:
    result = subprocess.run([sys.executable, '-m', 'test.ros.standard_client', scenario], cwd=ROOT,
                            env={**os.environ, **env}, capture_output=True, text=True, timeout=180,
                            stdin=subprocess.DEVNULL, check=False)
    assert result.returncode == 0, (result.stdout[-2000:], result.stderr[-4000:])
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_harness_steps_pauses_resets_and_reads_the_load(monkeypatch: pytest.MonkeyPatch,
                                                          msgs_env: dict[str, str]) -> None:
    """Every call of the standard on the playing node, with what its definition says it answers."""
    for key, value in msgs_env.items():
        monkeypatch.setenv(key, value)  # for the node the kit starts
    with crane_simulator(params=PARAMS, lockstep=False, process=True) as sim:
        _swinging(sim)
        out = _client('calls', msgs_env)
    assert out['features'] == [10, 20, 24, 25, 26, 31, 32, 33]
    assert out['state_at_start'] == PLAYING
    assert out['step_while_playing'] == FAILED  # StepSimulation needs a paused simulation
    assert (out['pause'], out['pause_again'], out['state_paused']) == (OK, ALREADY, PAUSED)

    # 25 steps are 25 ticks, exactly; the load's state is load/odom of that tick.
    before, after = out['before'], out['after_25']
    assert out['step_25'] == OK
    assert after['stamp_ns'] - before['stamp_ns'] == 25 * TICK_NS
    odom = out['odom_after_25']
    assert (after['frame'], odom['frame']) == ('world', 'world')
    assert after['position'] == odom['position'] and after['orientation'] == odom['orientation']
    r = np.array(quat_to_matrix(tuple(odom['orientation'])))
    np.testing.assert_allclose(after['linear'], r @ odom['linear'], rtol=0, atol=1e-12)  # odom: the load's frame
    np.testing.assert_allclose(after['angular'], r @ odom['angular'], rtol=0, atol=1e-12)
    # The wind swings the load, so the twist compared above is not zero. The pause comes at any instant of
    # the swing, near a turning point too, where the speed passes through zero (0.5 mm/s was seen): 1 um/s
    # is far above the 1e-12 the frames are compared to.
    assert np.linalg.norm(after['linear']) > 1e-6

    steps = out['simulate_10']
    assert (steps['accepted'], steps['status'], steps['result']) == (True, SUCCEEDED, OK)
    assert steps['feedback'] == [[k, 10 - k] for k in range(1, 11)]
    assert out['after_35']['stamp_ns'] - before['stamp_ns'] == 35 * TICK_NS
    canceled = out['simulate_canceled']
    assert (canceled['status'], canceled['result']) == (CANCELED, FAILED), canceled
    assert 'canceled after' in canceled['message']
    done = (out['after_cancel']['stamp_ns'] - out['after_35']['stamp_ns']) // TICK_NS
    assert 3 <= done < 1000 and len(canceled['feedback']) <= done

    assert (out['entities'], out['entities_lo_d'], out['entities_crane']) == (['load'], ['load'], [])
    assert (out['entities_bad_regex'], out['entities_by_category']) == (FAILED, UNSUPPORTED)
    assert out['entities_states'] == [['load'], 1, OK]
    assert out['no_such_entity'] == NOT_FOUND

    # A reset: t = 0 and the initial pose, still paused; stop = reset and pause, left by a step.
    assert (out['reset_time_only'], out['reset'], out['state_after_reset']) == (UNSUPPORTED, OK, PAUSED)
    start = Simulation(config.to_sim_params(config.resolve([DEFAULT_PARAMS], [f'{k}:={v}' for k, v in PARAMS.items()])))
    snap = start.snapshot()
    assert out['after_reset']['stamp_ns'] == 0
    assert out['after_reset']['position'] == list(snap.position)
    assert out['after_reset']['orientation'] == list(snap.orientation)
    assert (out['stop'], out['state_stopped'], out['step_stopped'], out['state_after_step']) == (OK, STOPPED, OK, PAUSED)
    assert out['quit'] == UNSUPPORTED
    assert (out['play'], out['state_playing']) == (OK, PLAYING)


@pytest.mark.slow
def test_a_run_through_steps_pauses_and_plays_replays_exactly(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                              msgs_env: dict[str, str]) -> None:
    """Recorded while the harness pauses, steps (the service and the action) and plays: validate
    re-simulates the recording to the bit."""
    for key, value in msgs_env.items():
        monkeypatch.setenv(key, value)
    with crane_simulator(params=PARAMS, lockstep=False, process=True) as sim:
        recording = sim.record(tmp_path / 'run')
        _swinging(sim)
        out = _client('run', msgs_env)
        sim.wait_for(lambda: (sim.output('pose').latest_stamp_ns or 0) >= out['end']['stamp_ns'],
                     what='the last step at the kit')
        bag = recording.stop()
    assert {k: v for k, v in out.items() if k != 'end'} == {
        'pause': OK, 'step_40': OK, 'simulate_15': OK, 'play': OK, 'pause_again': OK, 'step_20': OK}
    report = validate(bag)
    text = format_report(report)
    assert report.time_base == 'applied' and report.reproduced and report.passed, text
    position = next(q for q in report.quantities if q.name == 'position')
    assert position.samples > 75 and position.max <= 1e-9, text


def test_without_the_built_packages_the_node_says_so_once_each(ros_domain_id: int) -> None:
    """No simulation_interfaces and no control_msgs (a pip install): a line each at start, none of
    their services or actions; the node runs, and ~/joint_trajectory (trajectory_msgs) is there."""
    node = Process(ros_args({}))
    try:
        with probing(ros_domain_id) as h:
            pose = h.listen('/load/pose', 'geometry_msgs/msg/PoseStamped', timeout=60.0)
            h.wait_for(lambda: len(pose) >= 10, timeout=60.0, what='the node to tick')
            h.wait_for(lambda: h.probe.count_subscribers('/crane_wind_sim/joint_trajectory') > 0,
                    what='the ~/joint_trajectory subscription')
            services = [n for n, _ in h.probe.get_service_names_and_types()]
            assert not [n for n in services if n.endswith('simulation_state') or 'follow_joint_trajectory' in n]
    finally:
        code, _, err = node.stop()
    assert code == 0, err
    assert err.count(MISSING) == 1, err
    assert err.count(TRAJECTORY_MISSING) == 1, err
