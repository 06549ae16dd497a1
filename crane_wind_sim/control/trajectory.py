"""Following a joint trajectory through the crane's actuators, as ros2_control's joint_trajectory_controller does.

A trajectory names some of the joints and gives points: positions, optionally velocities and
accelerations, at times from its start. Between the points the setpoint is interpolated as the
controller does: linearly when the points give positions only, by cubic Hermite segments when they
give velocities, quintic ones when they give accelerations too. The first segment starts from the
joints' state when the trajectory is taken (unless its first point is at time 0). After the last
point the setpoint holds it.

At each tick the follower commands each of its joints through the actuator model (the node's
velocity commands, with their speed and acceleration limits): the setpoint's velocity fed forward
and its position error fed back, v = v_d + gain (x_d - x), as the controller does with a velocity
command interface (ff_velocity_scale 1, p = gain). After the last point it commands the last
positions as targets, which the actuators reach exactly.

Outcomes, with the codes of control_msgs/action/FollowJointTrajectory's result:

- refused at the start: INVALID_JOINTS (an unknown or repeated joint), INVALID_GOAL (no points,
  sizes that do not match, times that do not increase, a non-finite number, a position beyond the
  joint's limits), OLD_HEADER_TIMESTAMP (the trajectory ended before it was taken);
- PATH_TOLERANCE_VIOLATED: a joint left its path tolerance before the last point's time; the
  joints then hold where they are;
- SUCCESSFUL: after the last point's time, every joint within its goal tolerance and stopped
  (|v| <= stopped_velocity);
- GOAL_TOLERANCE_VIOLATED: not so by the last point's time plus goal_time_tolerance (0: no limit);
- INVALID_GOAL "preempted": another trajectory took over (the controller's code for it); a
  cancel ends it with CANCELED and the joints hold.

A tolerance of 0 is not checked, nor is -1 ("erased"), as the controller's defaults of 0 are not.
No ROS here: the node (ros/trajectories.py) turns messages into these calls.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from ..core import JOINT_NAMES
from ..core.params import JointLimits

SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5
CANCELED = 1
"""Not a result code of the action: the goal was canceled (its status says so)."""
PREEMPTED = 'preempted by a new trajectory'


class Refused(ValueError):
    """A trajectory that cannot be followed; code is the action's error code."""

    def __init__(self, code: int, text: str) -> None:
        """Keep the code with the text."""
        super().__init__(text)
        self.code = code


@dataclass(frozen=True)
class Point:
    """One point of a trajectory, for its joints in its order."""

    time_ns: int
    """From the trajectory's start, ns."""
    positions: tuple[float, ...]
    velocities: tuple[float, ...] = ()
    accelerations: tuple[float, ...] = ()


@dataclass(frozen=True)
class Tolerance:
    """How far a joint may be from its setpoint; <= 0: not checked."""

    position: float = 0.0
    velocity: float = 0.0


@dataclass(frozen=True)
class Sample:
    """The setpoint and the state of the trajectory's joints at one tick."""

    time_ns: int
    desired: tuple[tuple[float, ...], tuple[float, ...]]
    actual: tuple[tuple[float, ...], tuple[float, ...]]


def _hermite(x0: float, v0: float, a0: float, x1: float, v1: float, a1: float, t: float, s: float,
             order: int) -> tuple[float, float]:
    """Return position and velocity at s in [0, t] of the segment's polynomial (order 1, 3 or 5)."""
    if t <= 0.0:
        return x1, v1
    if order == 1:
        return x0 + (x1 - x0) * s / t, (x1 - x0) / t
    if order == 3:
        d = x1 - x0
        c2 = (3.0 * d - (2.0 * v0 + v1) * t) / t**2
        c3 = (-2.0 * d + (v0 + v1) * t) / t**3
        return x0 + v0 * s + c2 * s**2 + c3 * s**3, v0 + 2.0 * c2 * s + 3.0 * c3 * s**2
    d = x1 - x0 - v0 * t - 0.5 * a0 * t**2
    dv = v1 - v0 - a0 * t
    da = a1 - a0
    c3 = (10.0 * d - 4.0 * dv * t + 0.5 * da * t**2) / t**3
    c4 = (-15.0 * d + 7.0 * dv * t - da * t**2) / t**4
    c5 = (6.0 * d - 3.0 * dv * t + 0.5 * da * t**2) / t**5
    x = x0 + v0 * s + 0.5 * a0 * s**2 + c3 * s**3 + c4 * s**4 + c5 * s**5
    v = v0 + a0 * s + 3.0 * c3 * s**2 + 4.0 * c4 * s**3 + 5.0 * c5 * s**4
    return x, v


@dataclass(frozen=True)
class Trajectory:
    """A checked trajectory: its joints (indices into JOINT_NAMES), start and knots."""

    joints: tuple[int, ...]
    start_ns: int
    times_ns: tuple[int, ...]
    """Absolute sim times of the knots (the first: the state the trajectory starts from)."""
    positions: tuple[tuple[float, ...], ...]
    velocities: tuple[tuple[float, ...], ...]
    accelerations: tuple[tuple[float, ...], ...]
    order: int

    @property
    def end_ns(self) -> int:
        """Return the last point's sim time, ns."""
        return self.times_ns[-1]

    @classmethod
    def make(cls, names: Sequence[str], points: Sequence[Point], *, start_ns: int, now_ns: int,
             limits: Sequence[JointLimits], positions: Sequence[float], velocities: Sequence[float]) -> Trajectory:
        """Check a trajectory and return it, starting from the joints' positions and velocities now.

        Args:
            names: Its joints.
            points: Its points, in time order.
            start_ns: When it starts (sim time; a header stamp of 0 is now_ns).
            now_ns: The sim time it is taken at.
            limits: Every joint's limits, in JOINT_NAMES order.
            positions, velocities: Every joint's state now, in JOINT_NAMES order.

        Raises:
            Refused: It cannot be followed; the code and text say why.
        """
        if len(set(names)) != len(names):
            raise Refused(INVALID_JOINTS, f'a joint is named twice: {list(names)}')
        unknown = [n for n in names if n not in JOINT_NAMES]
        if unknown:
            raise Refused(INVALID_JOINTS, f'unknown joint(s) {unknown} (known: {", ".join(JOINT_NAMES)})')
        if not names or not points:
            raise Refused(INVALID_GOAL, 'the trajectory names no joint or has no point')
        joints = tuple(JOINT_NAMES.index(n) for n in names)
        n = len(joints)
        with_v = bool(points[0].velocities)
        with_a = bool(points[0].accelerations)
        last = -1
        for k, p in enumerate(points):
            if len(p.positions) != n or len(p.velocities) != (n if with_v else 0) or (
                    len(p.accelerations) != (n if with_a else 0)):
                raise Refused(INVALID_GOAL, f'point {k}: {len(p.positions)} positions, {len(p.velocities)} velocities, '
                              f'{len(p.accelerations)} accelerations for {n} joints (all points alike)')
            if p.time_ns <= last or p.time_ns < 0:
                raise Refused(INVALID_GOAL, f'point {k}: time_from_start {p.time_ns * 1e-9:g} s does not increase')
            last = p.time_ns
            for value in (*p.positions, *p.velocities, *p.accelerations):
                if not math.isfinite(value):
                    raise Refused(INVALID_GOAL, f'point {k}: {value!r} is not a finite number')
            for j, x in zip(joints, p.positions):
                lim = limits[j]
                if not lim.min <= x <= lim.max:
                    raise Refused(INVALID_GOAL, f'point {k}: {JOINT_NAMES[j]} position {x:g} is beyond its limits '
                                  f'[{lim.min:g}, {lim.max:g}] (joints.{JOINT_NAMES[j]}.min/max)')
        start = start_ns if start_ns > 0 else now_ns
        if start + points[-1].time_ns < now_ns:
            ended = (start + points[-1].time_ns) * 1e-9
            text = f'the trajectory ended at t = {ended:.3f} s, before t = {now_ns * 1e-9:.3f} s'
            raise Refused(OLD_HEADER_TIMESTAMP, text)
        zeros = (0.0,) * n
        times = [start + p.time_ns for p in points]
        pos = [p.positions for p in points]
        vel = [p.velocities or zeros for p in points]
        acc = [p.accelerations or zeros for p in points]
        first = max(start, now_ns)
        if first < times[0]:  # from the state now (or at a later start) to the first point
            times.insert(0, first)
            pos.insert(0, tuple(positions[j] for j in joints))
            vel.insert(0, tuple(velocities[j] for j in joints))
            acc.insert(0, zeros)
        order = 5 if with_a else 3 if with_v else 1
        return cls(joints, start, tuple(times), tuple(pos), tuple(vel), tuple(acc), order)

    def sample(self, t_ns: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Return the setpoint's positions and velocities at sim time t_ns."""
        times = self.times_ns
        if t_ns >= times[-1]:
            return self.positions[-1], self.velocities[-1] if self.order > 1 else (0.0,) * len(self.joints)
        if t_ns <= times[0]:
            return self.positions[0], self.velocities[0] if self.order > 1 else (0.0,) * len(self.joints)
        k = max(i for i in range(len(times) - 1) if times[i] <= t_ns)
        t = (times[k + 1] - times[k]) * 1e-9
        s = (t_ns - times[k]) * 1e-9
        out = [_hermite(self.positions[k][i], self.velocities[k][i], self.accelerations[k][i],
                        self.positions[k + 1][i], self.velocities[k + 1][i], self.accelerations[k + 1][i],
                        t, s, self.order) for i in range(len(self.joints))]
        return tuple(x for x, _ in out), tuple(v for _, v in out)


@dataclass
class Follower:
    """The active trajectory, its tolerances and what came of it; command() at each tick."""

    gain: float
    """Position feedback, 1/s."""
    stopped_velocity: float
    """|v| under which a joint counts as stopped at the goal."""
    trajectory: Trajectory | None = None
    path: dict[int, Tolerance] = field(default_factory=dict)
    goal: dict[int, Tolerance] = field(default_factory=dict)
    goal_time_ns: int = 0
    outcome: tuple[int, str] | None = None
    """(code, text) once the active trajectory ended; None while it runs (or before any)."""
    last: Sample | None = None
    hold: tuple[float, ...] | None = None
    """Positions to hold after a trajectory that did not succeed (per its joint), or None."""
    held_joints: tuple[int, ...] = ()

    def start(self, trajectory: Trajectory, *, path: Mapping[int, Tolerance] | None = None,
              goal: Mapping[int, Tolerance] | None = None, goal_time_ns: int = 0) -> tuple[int, str] | None:
        """Take a trajectory; return the outcome of the one it preempts (None if none ran)."""
        preempted = (INVALID_GOAL, PREEMPTED) if self.running else None
        self.trajectory, self.path, self.goal = trajectory, dict(path or {}), dict(goal or {})
        self.goal_time_ns, self.outcome, self.last, self.hold = goal_time_ns, None, None, None
        return preempted

    @property
    def running(self) -> bool:
        """Tell whether a trajectory is being followed."""
        return self.trajectory is not None and self.outcome is None

    def cancel(self, positions: Sequence[float]) -> None:
        """End the active trajectory (canceled); its joints hold where they are."""
        if self.running:
            self._end(CANCELED, 'canceled', positions)

    def _end(self, code: int, text: str, positions: Sequence[float]) -> None:
        assert self.trajectory is not None
        self.outcome = (code, text)
        self.held_joints = self.trajectory.joints
        self.hold = tuple(positions[j] for j in self.held_joints) if code != SUCCESSFUL else None

    def command(self, t_ns: int, positions: Sequence[float],
                velocities: Sequence[float]) -> list[tuple[int, str, float]]:
        """Return the commands of this tick: (joint, 'velocity' or 'position', value); update the outcome."""
        traj = self.trajectory
        if traj is None:
            return []
        if not self.running:
            if self.hold is not None:
                return [(j, 'position', x) for j, x in zip(self.held_joints, self.hold)]
            return [(j, 'position', x) for j, x in zip(traj.joints, traj.positions[-1])]
        x_d, v_d = traj.sample(t_ns)
        x = tuple(positions[j] for j in traj.joints)
        v = tuple(velocities[j] for j in traj.joints)
        self.last = Sample(t_ns, (x_d, v_d), (x, v))
        if t_ns < traj.end_ns:
            for i, j in enumerate(traj.joints):
                tol = self.path.get(j, Tolerance())
                for what, err, limit in (('position', x[i] - x_d[i], tol.position),
                                         ('velocity', v[i] - v_d[i], tol.velocity)):
                    if limit > 0.0 and abs(err) > limit:
                        self._end(PATH_TOLERANCE_VIOLATED, f'{JOINT_NAMES[j]} {what} error {err:.6g} beyond the '
                                  f'path tolerance {limit:g} at t = {t_ns * 1e-9:.3f} s', positions)
                        return self.command(t_ns, positions, velocities)
            return [(j, 'velocity', v_d[i] + self.gain * (x_d[i] - x[i])) for i, j in enumerate(traj.joints)]
        reached = True
        for i, j in enumerate(traj.joints):
            tol = self.goal.get(j, Tolerance())
            if tol.position > 0.0 and abs(x[i] - x_d[i]) > tol.position:
                reached = False
            if abs(v[i]) > (tol.velocity if tol.velocity > 0.0 else self.stopped_velocity):
                reached = False
        if reached:
            self._end(SUCCESSFUL, 'the goal was reached', positions)
        elif self.goal_time_ns > 0 and t_ns > traj.end_ns + self.goal_time_ns:
            late = (t_ns - traj.end_ns) * 1e-9
            self._end(GOAL_TOLERANCE_VIOLATED, f'not within the goal tolerances {late:.3f} s after the last point '
                      f'(goal_time_tolerance {self.goal_time_ns * 1e-9:g} s)', positions)
            return self.command(t_ns, positions, velocities)  # hold where they are
        return [(j, 'position', x) for j, x in zip(traj.joints, traj.positions[-1])]
