"""A planner's side of FollowJointTrajectory and ~/joint_trajectory, in a subprocess that has control_msgs.

    python -m test.ros.trajectory_client

Prints one JSON object with what the calls answered; test_trajectories.py asserts on it.
"""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Duration
from control_msgs.action import FollowJointTrajectory
from control_msgs.msg import JointTolerance
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from .subprocess_client import run, until
from .trajectory_plan import GOAL_TOLERANCE, THREE, WINCH_TARGET

TIMEOUT_S = 60.0


def _duration(s: float) -> Duration:
    return Duration(sec=int(s), nanosec=round((s - int(s)) * 1e9))


class Client:
    """The action client, the topic's publisher and the joint states, with deadlines."""

    def __init__(self) -> None:
        """Make them; wait until the node offers the action and takes the topic."""
        self.node = Node('trajectory_client')
        self.action = ActionClient(self.node, FollowJointTrajectory, '/crane_wind_sim/follow_joint_trajectory')
        self.until(self.action.server_is_ready, 'the follow_joint_trajectory action')
        self.states: list[JointState] = []
        self.node.create_subscription(JointState, '/joint_states', self.states.append, QoSProfile(depth=10))
        self.trajectory = self.node.create_publisher(JointTrajectory, '/crane_wind_sim/joint_trajectory', 10)
        self.until(lambda: self.trajectory.get_subscription_count() > 0 and self.states, 'the node')

    def until(self, condition: Any, what: str) -> None:
        """Spin until condition() holds; exit 3 naming what was missing after TIMEOUT_S."""
        until(self.node, condition, what, TIMEOUT_S)

    def send(self, names: list[str], points: list[tuple[float, list[float], list[float]]], *,
             goal_tolerance: dict[str, float] | None = None, goal_time_s: float = 0.0) -> dict[str, Any]:
        """Send a goal and wait for its result; return status, code, text and how many feedbacks came."""
        goal = FollowJointTrajectory.Goal()
        goal.trajectory.joint_names = names
        goal.trajectory.points = [JointTrajectoryPoint(positions=x, velocities=v, time_from_start=_duration(t))
                                  for t, x, v in points]
        goal.goal_tolerance = [JointTolerance(name=n, position=p) for n, p in (goal_tolerance or {}).items()]
        goal.goal_time_tolerance = _duration(goal_time_s)
        feedback: list[Any] = []
        sent = self.action.send_goal_async(goal, feedback_callback=feedback.append)
        self.until(sent.done, 'the goal to be answered')
        handle = sent.result()
        got = handle.get_result_async()
        self.until(got.done, 'the result')
        answer = got.result()
        return {'accepted': bool(handle.accepted), 'status': int(answer.status),
                'error_code': int(answer.result.error_code), 'error_string': answer.result.error_string,
                'feedback': len(feedback)}

    def joints(self) -> dict[str, float]:
        """Return the latest joint positions by name."""
        last = self.states[-1]
        return dict(zip(last.name, (float(x) for x in last.position)))


def plan(c: Client) -> dict[str, Any]:
    """The planner's calls, in turn."""
    out: dict[str, Any] = {}
    out['beyond_limits'] = c.send(['luff'], [(2.0, [1.6], [0.0])])
    out['three_points'] = c.send(['slew', 'luff'], THREE, goal_tolerance=GOAL_TOLERANCE, goal_time_s=3.0)
    out['after_three'] = c.joints()
    msg = JointTrajectory(joint_names=['winch'])
    msg.points = [JointTrajectoryPoint(positions=[WINCH_TARGET], time_from_start=_duration(3.0))]
    c.trajectory.publish(msg)
    c.until(lambda: abs(c.joints()['winch'] - WINCH_TARGET) < 1e-6, 'the winch at its target')
    out['after_topic'] = c.joints()
    return out


def main() -> int:
    """Run the planner's calls; print what came."""
    return run(Client, plan)


if __name__ == '__main__':
    raise SystemExit(main())
