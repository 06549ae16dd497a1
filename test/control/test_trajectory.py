"""Trajectory following (control/trajectory.py): the interpolation, the checks, the outcomes on the core."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim.control import trajectory as tr
from crane_wind_sim.core import JOINT_NAMES, SimParams, Simulation
from crane_wind_sim.stamps import NS_PER_S as S

LIMITS = SimParams().crane.limits


def _state(sim: Simulation) -> tuple[tuple[float, ...], tuple[float, ...]]:
    snap = sim.snapshot()
    return snap.joint_positions, snap.joint_velocities


def _make(names, points, sim, *, start_ns=0):
    x, v = _state(sim)
    return tr.Trajectory.make(names, points, start_ns=start_ns, now_ns=sim.time_ns, limits=LIMITS,
                              positions=x, velocities=v)


@pytest.mark.parametrize('order', [1, 3, 5])
def test_segments_meet_their_knots(order: int) -> None:
    """Each segment starts and ends at its knots' positions (and velocities, for order 3 and 5)."""
    x0, v0, a0, x1, v1, a1, t = 0.3, -0.2, 0.1, 1.1, 0.4, -0.3, 2.5
    assert tr._hermite(x0, v0, a0, x1, v1, a1, t, 0.0, order)[0] == pytest.approx(x0, abs=1e-15)
    x_end, v_end = tr._hermite(x0, v0, a0, x1, v1, a1, t, t, order)
    assert x_end == pytest.approx(x1, abs=1e-12)
    if order > 1:
        assert tr._hermite(x0, v0, a0, x1, v1, a1, t, 0.0, order)[1] == pytest.approx(v0, abs=1e-15)
        assert v_end == pytest.approx(v1, abs=1e-12)
    # The velocity is the position's derivative (central difference, h = 1e-6 s).
    s, h = 0.9, 1e-6
    dx = (tr._hermite(x0, v0, a0, x1, v1, a1, t, s + h, order)[0]
          - tr._hermite(x0, v0, a0, x1, v1, a1, t, s - h, order)[0]) / (2 * h)
    assert tr._hermite(x0, v0, a0, x1, v1, a1, t, s, order)[1] == pytest.approx(dx, abs=1e-8)


@pytest.mark.parametrize(('names', 'points', 'code', 'match'), [
    (['boom'], [tr.Point(S, (0.1,))], tr.INVALID_JOINTS, 'unknown joint'),
    (['slew', 'slew'], [tr.Point(S, (0.1, 0.1))], tr.INVALID_JOINTS, 'named twice'),
    (['slew'], [], tr.INVALID_GOAL, 'no point'),
    (['slew', 'luff'], [tr.Point(S, (0.1,))], tr.INVALID_GOAL, '1 positions'),
    (['luff'], [tr.Point(2 * S, (0.1,)), tr.Point(S, (0.2,))], tr.INVALID_GOAL, 'does not increase'),
    (['luff'], [tr.Point(S, (math.nan,))], tr.INVALID_GOAL, 'not a finite'),
    (['luff'], [tr.Point(S, (1.5,))], tr.INVALID_GOAL, r'luff position 1.5 is beyond its limits \[0, 1.4\]'),
])
def test_bad_trajectories_are_refused_with_the_actions_codes(names, points, code: int, match: str) -> None:
    """Unknown joints, sizes, times, numbers and limits: refused with the code and a reason."""
    with pytest.raises(tr.Refused, match=match) as err:
        _make(names, points, Simulation(SimParams()))
    assert err.value.code == code


def test_an_old_trajectory_is_refused() -> None:
    """A stamp so old that the trajectory ended before it is taken: OLD_HEADER_TIMESTAMP."""
    sim = Simulation(SimParams())
    for _ in range(200):
        sim.advance()
    with pytest.raises(tr.Refused) as err:
        _make(['luff'], [tr.Point(S // 2, (0.4,))], sim, start_ns=1)
    assert err.value.code == tr.OLD_HEADER_TIMESTAMP


def _follow(sim: Simulation, follower: tr.Follower, max_s: float) -> None:
    while follower.running and sim.time_ns < max_s * S:
        x, v = _state(sim)
        for j, mode, value in follower.command(sim.time_ns, x, v):
            if mode == 'velocity':
                sim.command_velocity(JOINT_NAMES[j], value)
            else:
                sim.command_position(JOINT_NAMES[j], value)
        sim.advance()


def test_three_points_are_followed_to_the_goal() -> None:
    """Slew and luff through three points (positions and velocities) on the core: SUCCESSFUL within
    the goal tolerance, never beyond the path tolerance, and the joints end at the last point."""
    sim = Simulation(SimParams())
    x0 = _state(sim)[0]
    slew0, luff0 = x0[0], x0[2]
    points = [tr.Point(4 * S, (slew0 + 0.2, luff0 + 0.05), (0.05, 0.01)),
              tr.Point(8 * S, (slew0 + 0.5, luff0 + 0.1), (0.05, 0.0)),
              tr.Point(12 * S, (slew0 + 0.6, luff0 + 0.1), (0.0, 0.0))]
    follower = tr.Follower(gain=1.0, stopped_velocity=0.01)
    path = {0: tr.Tolerance(position=0.05), 2: tr.Tolerance(position=0.02)}
    goal = {0: tr.Tolerance(position=0.002), 2: tr.Tolerance(position=0.001)}
    follower.start(_make(['slew', 'luff'], points, sim), path=path, goal=goal, goal_time_ns=3 * S)
    _follow(sim, follower, 20.0)
    assert follower.outcome is not None and follower.outcome[0] == tr.SUCCESSFUL, follower.outcome
    assert 12.0 <= sim.time_ns / S <= 15.0
    x = _state(sim)[0]
    assert abs(x[0] - (slew0 + 0.6)) <= 0.002 and abs(x[2] - (luff0 + 0.1)) <= 0.001


def test_a_tight_path_tolerance_aborts_and_holds() -> None:
    """A path tolerance the actuators cannot keep: PATH_TOLERANCE_VIOLATED, then the joint holds."""
    sim = Simulation(SimParams())
    luff0 = _state(sim)[0][2]
    follower = tr.Follower(gain=1.0, stopped_velocity=0.01)
    follower.start(_make(['luff'], [tr.Point(S, (luff0 + 0.04,))], sim), path={2: tr.Tolerance(position=1e-4)})
    _follow(sim, follower, 5.0)
    assert follower.outcome is not None and follower.outcome[0] == tr.PATH_TOLERANCE_VIOLATED
    assert 'luff position error' in follower.outcome[1]
    held = follower.command(sim.time_ns, *_state(sim))
    assert [(j, mode) for j, mode, _ in held] == [(2, 'position')]


def test_an_unreachable_goal_times_out() -> None:
    """A goal tolerance tighter than the ramp allows by the deadline: GOAL_TOLERANCE_VIOLATED."""
    sim = Simulation(SimParams())
    luff0 = _state(sim)[0][2]
    follower = tr.Follower(gain=1.0, stopped_velocity=0.01)
    # 0.5 rad in 1 s at 0.05 rad/s: the joint needs 10 s; goal time 1 s.
    follower.start(_make(['luff'], [tr.Point(S, (luff0 + 0.5,))], sim), goal={2: tr.Tolerance(position=1e-3)},
                   goal_time_ns=S)
    _follow(sim, follower, 10.0)
    assert follower.outcome is not None and follower.outcome[0] == tr.GOAL_TOLERANCE_VIOLATED
    assert 2.0 <= sim.time_ns / S <= 2.1


def test_a_new_trajectory_preempts_the_running_one() -> None:
    """The running one ends as the controller ends it: INVALID_GOAL, preempted."""
    sim = Simulation(SimParams())
    follower = tr.Follower(gain=1.0, stopped_velocity=0.01)
    luff0 = _state(sim)[0][2]
    assert follower.start(_make(['luff'], [tr.Point(5 * S, (luff0 + 0.1,))], sim)) is None
    assert follower.start(_make(['luff'], [tr.Point(5 * S, (luff0 + 0.2,))], sim)) == (tr.INVALID_GOAL, tr.PREEMPTED)
    np.testing.assert_allclose(follower.trajectory.positions[-1], (luff0 + 0.2,))
