"""FollowJointTrajectory and ~/joint_trajectory over DDS: a planner in a subprocess that has control_msgs
(trajectory_client.py) drives the node's executable; the run, recorded, replays exactly. Without
control_msgs: test_sim_interfaces.py's test of the node without the built packages."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from crane_wind_sim.bag.validate import format_report, validate
from crane_wind_sim.testing import crane_simulator

from . import trajectory_plan as planner
from .support import ROOT

SUCCEEDED, ABORTED = 4, 6
"""action_msgs/GoalStatus."""
SUCCESSFUL, INVALID_GOAL = 0, -1


@pytest.mark.slow
def test_a_planner_drives_the_node_through_the_action_and_the_topic(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, msgs_env: dict[str, str],
) -> None:
    """A goal beyond the limits ends INVALID_GOAL with the reason; three points end SUCCESSFUL within
    their goal tolerance, with feedback; a JointTrajectory on the topic brings the winch to its
    point; the recording of it all validates exactly (what was commanded is under ~/applied)."""
    for key, value in msgs_env.items():
        monkeypatch.setenv(key, value)
    with crane_simulator(lockstep=False, process=True) as sim:
        recording = sim.record(tmp_path / 'run')
        result = subprocess.run([sys.executable, '-m', 'test.ros.trajectory_client'], cwd=ROOT,
                                env={**os.environ, **msgs_env}, capture_output=True, text=True, timeout=180,
                                stdin=subprocess.DEVNULL, check=False)
        assert result.returncode == 0, (result.stdout[-2000:], result.stderr[-4000:])
        bag = recording.stop()
    out = json.loads(result.stdout.strip().splitlines()[-1])

    beyond = out['beyond_limits']
    assert (beyond['accepted'], beyond['status'], beyond['error_code']) == (True, ABORTED, INVALID_GOAL)
    assert 'luff position 1.6 is beyond its limits [0, 1.4]' in beyond['error_string']
    three = out['three_points']
    assert (three['status'], three['error_code']) == (SUCCEEDED, SUCCESSFUL), three
    assert three['feedback'] >= 100  # a feedback a tick for 6 s at 100 Hz (some may come after the result)
    _, last, _ = planner.THREE[-1]
    for name, target in zip(('slew', 'luff'), last):
        assert abs(out['after_three'][name] - target) <= planner.GOAL_TOLERANCE[name]
    assert abs(out['after_topic']['winch'] - planner.WINCH_TARGET) < 1e-6

    report = validate(bag)
    text = format_report(report)
    assert report.time_base == 'applied' and report.reproduced and report.passed, text
    position = next(q for q in report.quantities if q.name == 'position')
    assert position.samples > 900 and position.max <= 1e-9, text
