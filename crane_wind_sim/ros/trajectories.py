"""Trajectories on the node: ``~/joint_trajectory`` and a FollowJointTrajectory action server.

MoveIt's simple controller manager and many planners send control_msgs/action/FollowJointTrajectory
goals or publish trajectory_msgs/JointTrajectory; here both go to the follower of
crane_wind_sim/control/trajectory.py, which commands the joints at every tick through the actuator
model, as joint_trajectory_controller does. What it commands is recorded under
``~/applied/joint_commands``, so a run under a trajectory validates exactly.

- ``~/joint_trajectory`` (trajectory_msgs/JointTrajectory, reliable): followed from the tick that
  takes it, without tolerances; a bad one is refused with one line naming why (counted on
  /diagnostics). It preempts an action goal.
- ``~/follow_joint_trajectory`` (control_msgs/action/FollowJointTrajectory): path tolerances, goal
  tolerances and goal_time_tolerance; the result's error codes as the controller's (a new goal or
  trajectory preempts the running goal: INVALID_GOAL, "preempted"); feedback (desired, actual,
  error) after each tick; cancel holds the joints. A goal the follower refuses (beyond the joint
  limits, unknown joints, ...) is accepted and ends at once with its code and the reason, so the
  client reads why (joint_trajectory_controller rejects such goals at the goal callback).
  multi_dof_trajectory and the component tolerances are not taken (the crane has no such joint):
  a goal that has them ends with INVALID_GOAL.

control_msgs is part of a ROS install with ros2_control but not of the PyPI wheels (dev/build_msgs
builds FollowJointTrajectory from Jazzy's definitions): without it there is no action server and
the node says so once; the topic needs only trajectory_msgs.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, Protocol

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future

from .. import stamps
from ..control import trajectory as tr
from ..core import JOINT_NAMES

MISSING = 'control_msgs is not installed: no follow_joint_trajectory action (see docs/interface.md)'
TOPIC = '~/joint_trajectory'
ACTION = '~/follow_joint_trajectory'


def _ns(duration: Any) -> int:
    return stamps.stamp_ns(duration)


def points_of(msg: Any) -> list[tr.Point]:
    """Return the follower's points of a JointTrajectory (rclpy or rosbags message)."""
    return [tr.Point(_ns(p.time_from_start), tuple(float(x) for x in p.positions),
                     tuple(float(x) for x in p.velocities), tuple(float(x) for x in p.accelerations))
            for p in msg.points]


def tolerances(items: Any) -> dict[int, tr.Tolerance]:
    """Return joint index -> Tolerance of control_msgs/JointTolerance[] (unknown names refused)."""
    out = {}
    for t in items:
        if t.name not in JOINT_NAMES:
            raise tr.Refused(tr.INVALID_JOINTS, f'a tolerance names unknown joint {t.name!r}')
        out[JOINT_NAMES.index(t.name)] = tr.Tolerance(position=float(t.position), velocity=float(t.velocity))
    return out


class Follows(Protocol):
    """What the action needs of the node (CraneSimNode)."""

    def follow(self, names: list[str], points: list[tr.Point], *, stamp_ns: int,
               path: dict[int, tr.Tolerance] | None = None, goal: dict[int, tr.Tolerance] | None = None,
               goal_time_ns: int = 0) -> int:
        """Start following; return its number (raises tr.Refused)."""

    def trajectory_status(self, number: int) -> tuple[tuple[int, str] | None, tr.Sample | None]:
        """Return (outcome, last sample) of trajectory number (outcome preempted if another runs)."""

    def cancel_trajectory(self, number: int) -> None:
        """Cancel trajectory number if it runs."""

    def create_guard_condition(self, *args: Any, **kwargs: Any) -> Any:
        """Create a guard condition (rclpy's Node.create_guard_condition)."""


class FollowServer:
    """The FollowJointTrajectory action server; ticked() after each tick of a running trajectory."""

    def __init__(self, node: Follows, action: Any, msg: Any) -> None:
        """Create the action server on node."""
        self._node = node
        self._types, self._msg = action, msg
        self._waiting: list[Future] = []
        self._wake = node.create_guard_condition(self._on_wake)
        self._server = ActionServer(node, action.FollowJointTrajectory, ACTION, self._execute,  # type: ignore[arg-type]
                                    goal_callback=lambda _g: GoalResponse.ACCEPT,
                                    cancel_callback=self._on_cancel)

    def _on_cancel(self, _goal: Any) -> CancelResponse:
        self._wake.trigger()  # the goal looks at its cancel request without waiting for a tick
        return CancelResponse.ACCEPT

    def ticked(self) -> None:
        """Wake the running goals (from the thread that ticked)."""
        self._wake.trigger()

    def _on_wake(self) -> None:
        waiting, self._waiting = self._waiting, []
        for future in waiting:
            if not future.done():
                future.set_result(None)

    def _tick(self) -> Future:
        future = Future()
        self._waiting.append(future)
        return future

    def _feedback(self, names: list[str], sample: tr.Sample) -> Any:
        from trajectory_msgs.msg import JointTrajectoryPoint

        feedback = self._types.FollowJointTrajectory.Feedback()
        feedback.header.stamp.sec, feedback.header.stamp.nanosec = stamps.split(sample.time_ns)
        feedback.joint_names = names
        (xd, vd), (x, v) = sample.desired, sample.actual
        feedback.desired = JointTrajectoryPoint(positions=list(xd), velocities=list(vd))
        feedback.actual = JointTrajectoryPoint(positions=list(x), velocities=list(v))
        feedback.error = JointTrajectoryPoint(positions=[a - b for a, b in zip(xd, x)],
                                              velocities=[a - b for a, b in zip(vd, v)])
        return feedback

    async def _execute(self, goal: Any) -> Any:
        kinds = self._types.FollowJointTrajectory
        result = kinds.Result()
        request = goal.request
        names = list(request.trajectory.joint_names)
        try:
            if len(request.multi_dof_trajectory.joint_names) or len(request.component_path_tolerance) or len(
                    request.component_goal_tolerance):
                raise tr.Refused(tr.INVALID_GOAL, 'multi-DOF trajectories and component tolerances are not taken')
            stamp = request.trajectory.header.stamp
            number = self._node.follow(
                names, points_of(request.trajectory), stamp_ns=stamps.stamp_ns(stamp),
                path=tolerances(request.path_tolerance), goal=tolerances(request.goal_tolerance),
                goal_time_ns=_ns(request.goal_time_tolerance))
        except tr.Refused as exc:
            goal.abort()
            result.error_code, result.error_string = exc.code, str(exc)
            return result
        seen = -1
        while True:
            if goal.is_cancel_requested:
                self._node.cancel_trajectory(number)
                goal.canceled()
                result.error_code, result.error_string = kinds.Result.SUCCESSFUL, 'canceled; the joints hold'
                return result
            outcome, sample = self._node.trajectory_status(number)
            if sample is not None and sample.time_ns != seen:
                seen = sample.time_ns
                goal.publish_feedback(self._feedback(names, sample))
            if outcome is not None:
                code, text = outcome
                result.error_code, result.error_string = code, text
                if code == tr.SUCCESSFUL:
                    goal.succeed()
                else:
                    goal.abort()
                return result
            await self._tick()


def offer(node: Follows, log: Callable[[str], None]) -> FollowServer | None:
    """Offer the action on node; None (said once with log) without control_msgs."""
    try:
        action = importlib.import_module('control_msgs.action')
        msg = importlib.import_module('control_msgs.msg')
    except ImportError:
        log(MISSING)
        return None
    return FollowServer(node, action, msg)
