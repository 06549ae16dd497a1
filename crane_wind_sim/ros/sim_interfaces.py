"""The ROS simulator standard (simulation_interfaces 2.0.0, as in Jazzy) on the node.

Gazebo, Isaac Sim and O3DE offer these services; a test harness written against them steps,
pauses, resets and reads the load here as there. In the node's namespace:

    get_simulator_features   GetSimulatorFeatures   what is offered (FEATURES)
    get_simulation_state     GetSimulationState     stopped, playing or paused
    set_simulation_state     SetSimulationState     play, pause, or stop (= reset and pause)
    step_simulation          StepSimulation         n ticks of a paused simulation, answered when published
    simulate_steps           SimulateSteps (action) the same with feedback after each tick; cancellable
    reset_simulation         ResetSimulation        back to t = 0, as ~/reset
    get_entities             GetEntities            ['load'] (a name filter: a regular expression)
    get_entity_state         GetEntityState         the load's pose and twist at the last tick
    get_entities_states      GetEntitiesStates      the same for the entities a filter takes

They share the node's semantics of ~/step, ~/pause and ~/reset (node.py): a step is a tick of
1/rate_hz, which applies what came before it and is recorded under ~/applied, so a recorded run
replays exactly across steps and pauses. In lockstep the node advances only when stepped: it is
paused, and cannot be played. Stopped is paused after a reset, until the next step or play.

The load's EntityState is load/odom of the same tick: the same pose and stamp, in frame_id; the
twist in frame_id, as the standard has it (load/odom gives it in the load's frame). The
acceleration is not given (zeros). simulation_interfaces is part of a ROS install with the
standard but not of the PyPI wheels (dev/build_msgs builds it): without it the node offers none
of this and says so once at start.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from typing import Any, Protocol

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future

from .. import stamps
from ..core import Snapshot
from ..core.rotation import quat_to_matrix

MISSING = 'simulation_interfaces is not installed: no simulator-standard services (see docs/interface.md)'
ENTITIES = ('load',)
"""The entities: the load (the crane is the robot of robot_description, moved by its joints)."""


class Stepped(Protocol):
    """What the services need of the node (CraneSimNode): its stepping, pausing and resetting."""

    @property
    def frame_id(self) -> str:
        """Return the world frame."""

    def play_state(self) -> str:
        """Return 'stopped', 'paused' or 'playing'."""

    def set_play_state(self, state: str) -> str | None:
        """Play, pause or stop; return why not."""

    def step_paused(self, n: int) -> str | None:
        """Run n ticks of a paused simulation; return why not."""

    def reset_run(self) -> None:
        """Back to t = 0."""

    def entity_snapshot(self) -> Snapshot | None:
        """Return the last good snapshot."""

    def create_service(self, *args: Any, **kwargs: Any) -> Any:
        """Create a service (rclpy's Node.create_service)."""

    def create_guard_condition(self, *args: Any, **kwargs: Any) -> Any:
        """Create a guard condition (rclpy's Node.create_guard_condition)."""


def _package() -> tuple[Any, Any, Any] | None:
    """Return simulation_interfaces' msg, srv and action modules, None if it does not import."""
    try:
        return tuple(importlib.import_module(f'simulation_interfaces.{kind}')  # type: ignore[return-value]
                     for kind in ('msg', 'srv', 'action'))
    except ImportError:
        return None


class SimulationInterfaces:
    """The services and the action, over a CraneSimNode's stepping, pausing and resetting."""

    def __init__(self, node: Stepped, msg: Any, srv: Any, action: Any) -> None:
        """Create the services and the action server on node."""
        self._node = node
        self._msg, self._srv, self._action_types = msg, srv, action
        features = msg.SimulatorFeatures
        self.features = [features.ENTITY_STATE_GETTING, features.SIMULATION_RESET, features.SIMULATION_STATE_GETTING,
                         features.SIMULATION_STATE_SETTING, features.SIMULATION_STATE_PAUSE,
                         features.STEP_SIMULATION_SINGLE, features.STEP_SIMULATION_MULTIPLE,
                         features.STEP_SIMULATION_ACTION]
        for name, kind, handler in (
            ('get_simulator_features', srv.GetSimulatorFeatures, self._features),
            ('get_simulation_state', srv.GetSimulationState, self._get_state),
            ('set_simulation_state', srv.SetSimulationState, self._set_state),
            ('step_simulation', srv.StepSimulation, self._step),
            ('reset_simulation', srv.ResetSimulation, self._reset),
            ('get_entities', srv.GetEntities, self._entities),
            ('get_entity_state', srv.GetEntityState, self._entity_state),
            ('get_entities_states', srv.GetEntitiesStates, self._entities_states),
        ):
            node.create_service(kind, name, handler)
        self._running = False
        self._action = ActionServer(node, action.SimulateSteps, 'simulate_steps', self._simulate,  # type: ignore[arg-type]
                                    goal_callback=self._goal, cancel_callback=lambda _g: CancelResponse.ACCEPT)
        self._resume: Future | None = None
        self._wake = node.create_guard_condition(self._on_wake)

    def _result(self, code: int, text: str = '') -> Any:
        return self._msg.Result(result=code, error_message=text)

    # State -----------------------------------------------------------------------------------

    def _features(self, _request: Any, response: Any) -> Any:
        response.features = self._msg.SimulatorFeatures(features=self.features)
        return response

    def _state_code(self) -> int:
        states = self._msg.SimulationState
        return {'stopped': states.STATE_STOPPED, 'paused': states.STATE_PAUSED,
                'playing': states.STATE_PLAYING}[self._node.play_state()]

    def _get_state(self, _request: Any, response: Any) -> Any:
        response.state = self._msg.SimulationState(state=self._state_code())
        response.result = self._result(self._msg.Result.RESULT_OK)
        return response

    def _set_state(self, request: Any, response: Any) -> Any:
        states, codes = self._msg.SimulationState, self._srv.SetSimulationState.Response
        target = {states.STATE_STOPPED: 'stopped', states.STATE_PAUSED: 'paused',
                  states.STATE_PLAYING: 'playing'}.get(request.state.state)
        if request.state.state == states.STATE_QUITTING:
            response.result = self._result(self._msg.Result.RESULT_FEATURE_UNSUPPORTED,
                                           'crane_sim quits on SIGINT or SIGTERM, not on a request')
        elif target is None:
            response.result = self._result(codes.INCORRECT_TRANSITION,
                                           f'state {request.state.state}: the node has one world, always loaded')
        elif target == self._node.play_state():
            response.result = self._result(codes.ALREADY_IN_TARGET_STATE, f'already {target}')
        else:
            error = self._node.set_play_state(target)
            response.result = (self._result(codes.STATE_TRANSITION_ERROR, error) if error
                               else self._result(self._msg.Result.RESULT_OK))
        return response

    # Stepping --------------------------------------------------------------------------------

    def _step(self, request: Any, response: Any) -> Any:
        if self._running:
            error: str | None = 'a simulate_steps goal is stepping'
        else:
            error = self._node.step_paused(int(request.steps))
        response.result = (self._result(self._msg.Result.RESULT_OPERATION_FAILED, error) if error
                           else self._result(self._msg.Result.RESULT_OK))
        return response

    def _goal(self, _goal: Any) -> GoalResponse:
        return GoalResponse.REJECT if self._running else GoalResponse.ACCEPT

    def _on_wake(self) -> None:
        if self._resume is not None and not self._resume.done():
            self._resume.set_result(None)

    def _yield(self) -> Future:
        """Return a future done at the executor's next turn (cancel requests are served meanwhile)."""
        self._resume = Future()
        self._wake.trigger()
        return self._resume

    async def _simulate(self, goal: Any) -> Any:
        kinds = self._action_types
        result = kinds.SimulateSteps.Result()
        failed = self._msg.Result.RESULT_OPERATION_FAILED
        steps = int(goal.request.steps)
        self._running = True
        try:
            for done in range(steps):
                if goal.is_cancel_requested:
                    goal.canceled()
                    result.result = self._result(failed, f'canceled after {done} of {steps} steps')
                    return result
                error = self._node.step_paused(1)
                if error:
                    goal.abort()
                    result.result = self._result(failed, error)
                    return result
                goal.publish_feedback(kinds.SimulateSteps.Feedback(completed_steps=done + 1,
                                                                   remaining_steps=steps - done - 1))
                await self._yield()
        finally:
            self._running = False
        goal.succeed()
        result.result = self._result(self._msg.Result.RESULT_OK)
        return result

    def _reset(self, request: Any, response: Any) -> Any:
        scopes = self._srv.ResetSimulation.Request
        scope = request.scope
        both = scopes.SCOPE_TIME | scopes.SCOPE_STATE
        if scope == scopes.SCOPE_DEFAULT or scope & both == both:
            self._node.reset_run()
            response.result = self._result(self._msg.Result.RESULT_OK)
        elif scope == scopes.SCOPE_SPAWNED:
            response.result = self._result(self._msg.Result.RESULT_OK)  # nothing is ever spawned
        else:
            text = f'scope {scope}: time and state are reset together (SCOPE_TIME | SCOPE_STATE)'
            response.result = self._result(self._msg.Result.RESULT_FEATURE_UNSUPPORTED, text)
        return response

    # Entities --------------------------------------------------------------------------------

    def _select(self, filters: Any) -> tuple[list[str], Any | None]:
        """Return the entities the filters take, or (.., a Result) if they cannot be applied."""
        bounds = filters.bounds
        if len(filters.categories) or len(filters.tags.tags) or bounds.type != bounds.TYPE_EMPTY or len(bounds.points):
            return [], self._result(self._msg.Result.RESULT_FEATURE_UNSUPPORTED,
                                    'only the name filter is offered (no categories, tags or bounds)')
        try:
            pattern = re.compile(filters.filter)
        except re.error as exc:
            return [], self._result(self._msg.Result.RESULT_OPERATION_FAILED, f'filter {filters.filter!r}: {exc}')
        return [name for name in ENTITIES if pattern.search(name)], None

    def _entities(self, request: Any, response: Any) -> Any:
        names, failure = self._select(request.filters)
        response.entities = names
        response.result = failure or self._result(self._msg.Result.RESULT_OK)
        return response

    def _state_of(self, snap: Snapshot) -> Any:
        """Return the load's EntityState of a snapshot: load/odom's pose; the twist in frame_id."""
        from geometry_msgs.msg import Accel, Point, Pose, Quaternion, Twist, Vector3
        from std_msgs.msg import Header

        r = quat_to_matrix(snap.orientation)
        w = snap.angular_velocity
        spin = [r[i][0] * w[0] + r[i][1] * w[1] + r[i][2] * w[2] for i in range(3)]
        qw, qx, qy, qz = snap.orientation
        sec, nsec = stamps.split(snap.time_ns)
        header = Header(frame_id=self._node.frame_id)
        header.stamp.sec, header.stamp.nanosec = sec, nsec
        return self._msg.EntityState(
            header=header,
            pose=Pose(position=Point(x=snap.position[0], y=snap.position[1], z=snap.position[2]),
                      orientation=Quaternion(w=qw, x=qx, y=qy, z=qz)),
            twist=Twist(linear=Vector3(x=snap.velocity[0], y=snap.velocity[1], z=snap.velocity[2]),
                        angular=Vector3(x=spin[0], y=spin[1], z=spin[2])),
            acceleration=Accel(),
        )

    def _entity_state(self, request: Any, response: Any) -> Any:
        snap = self._node.entity_snapshot()
        if request.entity not in ENTITIES:
            response.result = self._result(self._msg.Result.RESULT_NOT_FOUND,
                                           f'no entity {request.entity!r} (entities: {", ".join(ENTITIES)})')
        elif snap is None:
            response.result = self._result(self._msg.Result.RESULT_OPERATION_FAILED, 'no good state yet')
        else:
            response.state = self._state_of(snap)
            response.result = self._result(self._msg.Result.RESULT_OK)
        return response

    def _entities_states(self, request: Any, response: Any) -> Any:
        names, failure = self._select(request.filters)
        snap = self._node.entity_snapshot()
        if failure is None and snap is None and names:
            failure = self._result(self._msg.Result.RESULT_OPERATION_FAILED, 'no good state yet')
        if failure is None:
            response.entities = names
            response.states = [self._state_of(snap) for _ in names]  # type: ignore[arg-type]
        response.result = failure or self._result(self._msg.Result.RESULT_OK)
        return response


def offer(node: Stepped, log: Callable[[str], None]) -> SimulationInterfaces | None:
    """Offer the standard's services on node; None (said once with log) without simulation_interfaces."""
    modules = _package()
    if modules is None:
        log(MISSING)
        return None
    return SimulationInterfaces(node, *modules)
