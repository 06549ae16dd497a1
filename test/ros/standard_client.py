"""A test harness written against the simulator standard, run in a subprocess that has simulation_interfaces.

    python -m test.ros.standard_client calls|run

Prints one JSON object: what each call answered. ``calls`` goes through every service and the action
on a playing node (not lockstep); ``run`` pauses, steps and plays a run for a recording. The test
(test_sim_interfaces.py) asserts on the output; this process only calls and reports.
"""

from __future__ import annotations

import sys
from typing import Any

from nav_msgs.msg import Odometry
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.qos import QoSProfile
from simulation_interfaces.action import SimulateSteps
from simulation_interfaces.msg import EntityCategory, SimulationState
from simulation_interfaces.srv import (
    GetEntities,
    GetEntitiesStates,
    GetEntityState,
    GetSimulationState,
    GetSimulatorFeatures,
    ResetSimulation,
    SetSimulationState,
    StepSimulation,
)

from crane_wind_sim.stamps import stamp_ns

from .subprocess_client import run as run_client
from .subprocess_client import until

TIMEOUT_S = 30.0


class Client:
    """Service and action calls that wait on their answers, with deadlines."""

    def __init__(self) -> None:
        """Make the probe node and the clients; wait until the node offers them."""
        self.node = Node('standard_client')
        self._clients: dict[str, Any] = {}
        self.odom: dict[int, Any] = {}
        self.node.create_subscription(Odometry, '/load/odom', self._on_odom, 1000)
        self.steps = ActionClient(self.node, SimulateSteps, '/simulate_steps')
        self.until(self.steps.server_is_ready, 'the simulate_steps action')
        # The feedback is taken from its topic: rclpy's ActionClient drops what comes after the
        # result, and the feedback topic and the result service keep no order between them.
        self.feedback: list[Any] = []
        sub = self.node.create_subscription(SimulateSteps.Impl.FeedbackMessage, '/simulate_steps/_action/feedback',
                                            self.feedback.append, QoSProfile(depth=1000))
        self.until(lambda: sub.get_publisher_count() > 0, 'the feedback topic of simulate_steps')

    def _on_odom(self, msg: Odometry) -> None:
        self.odom[stamp_ns(msg.header.stamp)] = msg

    def until(self, condition: Any, what: str) -> None:
        """Spin until condition() holds; exit 3 naming what was missing after TIMEOUT_S."""
        until(self.node, condition, what, TIMEOUT_S)

    def call(self, kind: Any, name: str, **fields: Any) -> Any:
        """Call the service /name with a request of these fields; return the response."""
        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(kind, f'/{name}')
            self.until(client.service_is_ready, f'the service /{name}')
        request = kind.Request()
        for key, value in fields.items():
            setattr(request, key, value)
        future = client.call_async(request)
        self.until(future.done, f'the answer of /{name}')
        return future.result()

    def state(self) -> int:
        """Return the simulation state code."""
        return int(self.call(GetSimulationState, 'get_simulation_state').state.state)

    def set_state(self, state: int) -> int:
        """Set the state; return the result code."""
        return int(self.call(SetSimulationState, 'set_simulation_state', state=SimulationState(state=state)).result.result)

    def load(self) -> dict[str, Any]:
        """Return the load's EntityState, as numbers."""
        s = self.call(GetEntityState, 'get_entity_state', entity='load')
        st = s.state
        return {'result': int(s.result.result), 'frame': st.header.frame_id,
                'stamp_ns': stamp_ns(st.header.stamp),
                'position': [st.pose.position.x, st.pose.position.y, st.pose.position.z],
                'orientation': [st.pose.orientation.w, st.pose.orientation.x, st.pose.orientation.y,
                                st.pose.orientation.z],
                'linear': [st.twist.linear.x, st.twist.linear.y, st.twist.linear.z],
                'angular': [st.twist.angular.x, st.twist.angular.y, st.twist.angular.z]}

    def odom_at(self, stamp_ns: int) -> dict[str, Any]:
        """Return load/odom of that stamp, as numbers (waits for it)."""
        self.until(lambda: stamp_ns in self.odom, f'load/odom at {stamp_ns} ns')
        m = self.odom[stamp_ns]
        p, q, tw = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        return {'frame': m.header.frame_id, 'child': m.child_frame_id, 'position': [p.x, p.y, p.z],
                'orientation': [q.w, q.x, q.y, q.z], 'linear': [tw.linear.x, tw.linear.y, tw.linear.z],
                'angular': [tw.angular.x, tw.angular.y, tw.angular.z]}

    def simulate(self, steps: int, *, cancel_after: int | None = None, all_feedback: bool = True) -> dict[str, Any]:
        """Send a SimulateSteps goal; cancel it after cancel_after feedbacks; return what came.

        all_feedback: wait after the result for a feedback per step (it comes on a topic of its own).
        """
        sent = self.steps.send_goal_async(SimulateSteps.Goal(steps=steps))
        self.until(sent.done, 'the goal to be accepted')
        handle = sent.result()
        uuid = bytes(handle.goal_id.uuid)

        def ours() -> list[tuple[int, int]]:
            return [(int(m.feedback.completed_steps), int(m.feedback.remaining_steps)) for m in self.feedback
                    if bytes(m.goal_id.uuid) == uuid]

        feedback = ours()
        if cancel_after is not None:
            self.until(lambda: len(ours()) >= cancel_after, f'{cancel_after} feedbacks')
            cancel = handle.cancel_goal_async()
            self.until(cancel.done, 'the cancel answer')
        got = handle.get_result_async()
        self.until(got.done, 'the result of simulate_steps')
        answer = got.result()
        if cancel_after is None and all_feedback:
            self.until(lambda: len(ours()) >= steps, f'{steps} feedbacks')
        feedback = ours()
        return {'accepted': bool(handle.accepted), 'status': int(answer.status),
                'result': int(answer.result.result.result), 'message': answer.result.result.error_message,
                'feedback': feedback}


def calls(c: Client) -> dict[str, Any]:
    """Every call of the standard on a playing node, in turn."""
    out: dict[str, Any] = {}
    out['features'] = list(c.call(GetSimulatorFeatures, 'get_simulator_features').features.features)
    out['state_at_start'] = c.state()
    out['step_while_playing'] = int(c.call(StepSimulation, 'step_simulation', steps=1).result.result)
    out['pause'] = c.set_state(SimulationState.STATE_PAUSED)
    out['pause_again'] = c.set_state(SimulationState.STATE_PAUSED)
    out['state_paused'] = c.state()
    out['before'] = c.load()
    out['step_25'] = int(c.call(StepSimulation, 'step_simulation', steps=25).result.result)
    out['after_25'] = c.load()
    out['odom_after_25'] = c.odom_at(out['after_25']['stamp_ns'])
    out['simulate_10'] = c.simulate(10)
    out['after_35'] = c.load()
    out['simulate_canceled'] = c.simulate(1_000_000, cancel_after=3)
    out['after_cancel'] = c.load()
    out['entities'] = list(c.call(GetEntities, 'get_entities').entities)
    out['entities_lo_d'] = list(c.call(GetEntities, 'get_entities', filters=_filter('lo.d')).entities)
    out['entities_crane'] = list(c.call(GetEntities, 'get_entities', filters=_filter('^crane')).entities)
    out['entities_bad_regex'] = int(c.call(GetEntities, 'get_entities', filters=_filter('(')).result.result)
    categories = _filter('')
    categories.categories = [EntityCategory(category=EntityCategory.CATEGORY_ROBOT)]
    out['entities_by_category'] = int(c.call(GetEntities, 'get_entities', filters=categories).result.result)
    states = c.call(GetEntitiesStates, 'get_entities_states')
    out['entities_states'] = [list(states.entities), len(states.states), int(states.result.result)]
    out['no_such_entity'] = int(c.call(GetEntityState, 'get_entity_state', entity='hook').result.result)
    out['reset_time_only'] = int(c.call(ResetSimulation, 'reset_simulation', scope=1).result.result)
    out['reset'] = int(c.call(ResetSimulation, 'reset_simulation').result.result)
    out['state_after_reset'] = c.state()
    out['after_reset'] = c.load()
    out['stop'] = c.set_state(SimulationState.STATE_STOPPED)
    out['state_stopped'] = c.state()
    out['step_stopped'] = int(c.call(StepSimulation, 'step_simulation', steps=1).result.result)
    out['state_after_step'] = c.state()
    out['quit'] = c.set_state(SimulationState.STATE_QUITTING)
    out['play'] = c.set_state(SimulationState.STATE_PLAYING)
    out['state_playing'] = c.state()
    t = c.load()['stamp_ns']
    c.until(lambda: c.load()['stamp_ns'] > t, 'the time to go on while playing')
    return out


def run(c: Client) -> dict[str, Any]:
    """A run through pauses, steps and plays, for a recording that must replay exactly."""
    out: dict[str, Any] = {'pause': c.set_state(SimulationState.STATE_PAUSED)}
    out['step_40'] = int(c.call(StepSimulation, 'step_simulation', steps=40).result.result)
    out['simulate_15'] = c.simulate(15, all_feedback=False)['result']
    out['play'] = c.set_state(SimulationState.STATE_PLAYING)
    t = c.load()['stamp_ns']
    c.until(lambda: c.load()['stamp_ns'] > t + 300_000_000, '0.3 s of play')
    out['pause_again'] = c.set_state(SimulationState.STATE_PAUSED)
    out['step_20'] = int(c.call(StepSimulation, 'step_simulation', steps=20).result.result)
    out['end'] = c.load()
    return out


def _filter(text: str) -> Any:
    from simulation_interfaces.msg import EntityFilters

    return EntityFilters(filter=text)


def main() -> int:
    """Run the scenario named on the command line; print its answers as JSON."""
    return run_client(Client, {'calls': calls, 'run': run}[sys.argv[1]])


if __name__ == '__main__':
    raise SystemExit(main())
