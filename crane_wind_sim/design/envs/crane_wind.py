"""CraneWind-v0: the simulator as a Gymnasium environment, for controller design outside ROS.

One env step holds the action (velocity commands of the chosen joints) and the wind for
ticks_per_step ticks of the core at the parameters' rate_hz, exactly as the node and the offline
simulator step it (core.Simulation), and returns the swing, the joints and the wind at the load
(rewards.OBSERVATION_NAMES). The wind is a `--wind` source spec (wind_spec.SPEC_HELP) fed as the
offline simulator feeds it: a message every 1/rate from t = 0, in force from the first tick at or
after it. The crane may stand on a moving base (core/base.py): the sea state and tilt of the
parameters (base.*) and a base acceleration, constant or a function of the sim time, set at every
tick as the wind is. With a hook block (hook.mass > 0, core/hook.py) the swing observed is the rope's,
from the boom tip to the hook block (the angles initial.rope_angles sets); info's load_position is
the load's centre of mass below it. See docs/controller-design.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ... import config, stamps
from ...core import JOINT_NAMES, InputError, ParameterError, SimParams, Simulation
from ...core.base import B_ON, BASE_SIZE, sea_state
from ...core.batch import OBSERVATION_SIZE, observe_into
from ...core.inputs import check_base_acceleration, joint_index
from ...core.kernel import A_BASE, WIND, piece_args
from ...core.load import CENTRE_OF_MASS
from ...core.wind import Kaimal
from ...scenarios.wind_spec import WindSpec, held_wind, parse_wind_spec
from .rewards import SlewToTarget

Reward = Callable[[np.ndarray, np.ndarray, float], Any]
BaseAcceleration = Callable[[float], Sequence[float]] | Sequence[float]
"""The base acceleration of an env: a constant (ax, ay, az) or a function of the sim time, s; world, m/s^2."""


def base_acceleration_source(
    base_acceleration: BaseAcceleration | None,
) -> tuple[float, float, float] | Callable[[float], Sequence[float]] | None:
    """Return a constant base acceleration as three floats (None for none or zeros), a function as it is.

    Raises:
        ParameterError: A constant that is not three finite numbers, or is absurd.
    """
    if base_acceleration is None or callable(base_acceleration):
        return base_acceleration
    try:
        a = tuple(float(v) for v in base_acceleration)
        if len(a) != 3:
            msg = f'base_acceleration must be 3 numbers (world, m/s^2) or a function of time, got {base_acceleration!r}'
            raise ParameterError(msg)
        check_base_acceleration((a[0], a[1], a[2]), what='base_acceleration')
    except (TypeError, ValueError, InputError) as exc:
        msg = f'base_acceleration: {exc}'
        raise ParameterError(msg) from None
    return None if not any(a) else (a[0], a[1], a[2])


def resolve_params(
    params: SimParams | None, param_files: Sequence[str | Path], overrides: Sequence[str]
) -> SimParams:
    """Return params as given, or the node's parameter files and -p overrides mapped as the node maps them.

    Raises:
        ParameterError: Both params and files or overrides, or a bad file or value.
    """
    if isinstance(param_files, (str, Path)):
        param_files = [param_files]
    if isinstance(overrides, str):
        overrides = [overrides]
    if params is not None:
        if param_files or overrides:
            msg = 'give params or param_files/overrides, not both'
            raise ParameterError(msg)
        return params
    return config.to_sim_params(config.resolve(list(param_files), list(overrides)))


def wind_spec(wind: str | WindSpec | None) -> WindSpec | None:
    """Return the parsed wind source (None: calm).

    Raises:
        ParameterError, InputError: A bad spec or recorded file.
    """
    if wind is None or isinstance(wind, WindSpec):
        return wind
    return parse_wind_spec(wind)


def reseeded(spec: WindSpec | None, rng: np.random.Generator) -> WindSpec | None:
    """Return spec with its turbulence (a Kaimal source) drawn anew from rng; other sources as they are."""
    if spec is None or not isinstance(spec.source, Kaimal):
        return spec
    seed = int(rng.integers(0, 2**31 - 1))
    return spec._replace(source=dataclasses.replace(spec.source, seed=seed))


class CraneWindEnv(gym.Env[np.ndarray, np.ndarray]):
    """The crane and its swinging load under wind (see the module doc and docs/controller-design.md).

    Action: Box of the chosen joints' velocity commands, within their speed limits (rad/s, m/s).
    Observation: Box of 15, rewards.OBSERVATION_NAMES. Reward: reward(observation, action, dt),
    by default rewards.SlewToTarget. Terminated: never (the task goes on); truncated at episode_s.
    """

    metadata = {'render_modes': []}  # noqa: RUF012 - gymnasium's class attribute

    def __init__(
        self,
        *,
        params: SimParams | None = None,
        param_files: Sequence[str | Path] = (),
        overrides: Sequence[str] = (),
        joints: Sequence[str] = ('slew',),
        wind: str | WindSpec | None = None,
        random_turbulence: bool = True,
        reward: Reward | None = None,
        target_slew: float | None = None,
        ticks_per_step: int = 5,
        episode_s: float = 30.0,
        render_mode: str | None = None,
        base_acceleration: BaseAcceleration | None = None,
    ) -> None:
        """Build the environment.

        Args:
            params: The core's parameters; or else
            param_files: the node's parameter files, in order, and
            overrides: 'name:=value' overrides, as `simulate --params ... -p ...`.
            joints: The joints the action commands (JOINT_NAMES); the others hold.
            wind: A `--wind` spec ('kaimal:mean=12,seed=3'), a parsed WindSpec, or None (calm).
            random_turbulence: Draw a Kaimal source's seed from the env's generator at each reset
                (reset(seed=...) makes it reproducible); False keeps the spec's seed.
            reward: reward(observation, action, dt) -> float; default SlewToTarget(target_slew).
            target_slew: The default reward's target, rad (default: initial slew + pi/2).
            ticks_per_step: Core ticks of 1/rate_hz per env step (>= 1).
            episode_s: Sim seconds to truncation (> 0).
            render_mode: None (nothing is rendered).
            base_acceleration: The crane base's acceleration (world, m/s^2, core/base.py): a
                constant (ax, ay, az), held from the first tick, or base_acceleration(t) -> (ax, ay, az)
                of the sim time t at each tick's start (s), held over the tick; None: a base that
                only the parameters' sea state and tilt (base.*) move. The observation's swing is
                then the rope's from the moved boom tip (world frame).

        Raises:
            ParameterError: A bad parameter, joint, spec or setting.
        """
        self.params = resolve_params(params, param_files, overrides)
        try:
            self.joints = tuple(JOINT_NAMES[joint_index(j)] for j in joints)
        except InputError as exc:
            raise ParameterError(str(exc)) from None
        if not self.joints or len(set(self.joints)) != len(self.joints):
            msg = f'joints must name distinct joints of {", ".join(JOINT_NAMES)}, got {list(joints)!r}'
            raise ParameterError(msg)
        if int(ticks_per_step) != ticks_per_step or ticks_per_step < 1:
            msg = f'ticks_per_step must be a positive integer, got {ticks_per_step!r}'
            raise ParameterError(msg)
        if not (math.isfinite(episode_s) and episode_s > 0.0):
            msg = f'episode_s must be positive, got {episode_s!r}'
            raise ParameterError(msg)
        if render_mode is not None:
            msg = f'render_mode must be None (nothing is rendered), got {render_mode!r}'
            raise ParameterError(msg)
        self.render_mode = render_mode
        self.ticks_per_step = int(ticks_per_step)
        self.episode_s = float(episode_s)
        self.wind = wind_spec(wind)
        self.random_turbulence = bool(random_turbulence)
        self.base_acceleration = base_acceleration_source(base_acceleration)
        p = self.params
        self._moving_base = self.base_acceleration is not None or sea_state(p)[B_ON] != 0.0
        """Whether the observation carries the boom tip on the moving base (else the fixed base's arithmetic)."""
        self._hooked = p.hook.enabled
        """Whether a hook block hangs between rope and load (hook.mass > 0): the rope ends at it."""
        self._indices = [JOINT_NAMES.index(j) for j in self.joints]
        vmax = np.array([p.crane.limits[j].max_velocity for j in self._indices])
        self.action_space = gym.spaces.Box(-vmax, vmax, dtype=np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(OBSERVATION_SIZE,), dtype=np.float64)
        self.target_slew = p.crane.initial_slew + 0.5 * math.pi if target_slew is None else float(target_slew)
        self.reward = reward if reward is not None else SlewToTarget(self.target_slew)
        self.dt_ns = p.integrator.dt_ns
        self.step_s = self.ticks_per_step * self.dt_ns * 1e-9
        self._steps = math.ceil(stamps.from_seconds(self.episode_s) / (self.dt_ns * self.ticks_per_step) - 1e-9)
        self.simulation = Simulation(p)
        self._args = piece_args(p, self.simulation.model.consts)
        self._winds = np.zeros((0, 3))
        self._step = 0

    @property
    def steps_per_episode(self) -> int:
        """Return the steps to truncation."""
        return self._steps

    def wind_schedule(self, spec: WindSpec | None) -> np.ndarray:
        """Return the wind in force at every tick of an episode (ticks, 3), world, at the anemometer."""
        ticks = np.arange(self._steps * self.ticks_per_step + 1, dtype=np.int64) * self.dt_ns
        if spec is None:
            return np.zeros((ticks.size, 3))
        return held_wind(spec, ticks, duration=self.episode_s, wind_direction=self.params.inputs.wind_direction)

    def _observe(self) -> np.ndarray:
        if self._moving_base:
            self._args[A_BASE:A_BASE + BASE_SIZE] = self.simulation.base_block()
        y = self.simulation.state
        if self._hooked:  # observe_into takes the state of 19: the rope ends at the hook block
            y = np.concatenate((y, self.simulation.hook_state))
        q, qd = self.simulation.joints
        out = np.empty(OBSERVATION_SIZE)
        observe_into(y, np.array(q), np.array(qd), self._args, out)
        return out

    def _info(self) -> dict[str, Any]:
        """Return the step's info: the sim time (s, and exactly in ns) and the load's centre of mass (world, m)."""
        time_ns = self.simulation.time_ns
        return {'time_s': time_ns * 1e-9, 'time_ns': time_ns, 'load_position': self.simulation.state[CENTRE_OF_MASS]}

    def _set_wind(self, tick: int) -> None:
        w = self._winds[min(tick, self._winds.shape[0] - 1)]
        self.simulation.set_wind((w[0], w[1], w[2]))
        self._args[WIND] = w

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at the parameters' initial state, at rest; a new turbulence if random_turbulence."""
        super().reset(seed=seed)
        spec = reseeded(self.wind, self.np_random) if self.random_turbulence else self.wind
        self.episode_wind = spec
        self._winds = self.wind_schedule(spec)
        self.simulation.reset()
        if isinstance(self.base_acceleration, tuple):
            self.simulation.set_base_acceleration(self.base_acceleration)  # held: no timeout
        self._step = 0
        self._set_wind(0)
        return self._observe(), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Command the joints' velocities, advance ticks_per_step ticks; return obs, reward, flags and info."""
        act = np.asarray(action, dtype=np.float64).reshape(len(self._indices))
        sim = self.simulation
        base = self._step * self.ticks_per_step
        accel = self.base_acceleration if callable(self.base_acceleration) else None
        for k in range(self.ticks_per_step):
            self._set_wind(base + k)
            if accel is not None:
                a = accel(sim.time_ns * 1e-9)
                sim.set_base_acceleration((float(a[0]), float(a[1]), float(a[2])))
            for j, v in zip(self._indices, act.tolist()):
                sim.command_velocity(j, v)
            sim.advance()
        self._step += 1
        self._args[WIND] = self._winds[min(base + self.ticks_per_step, self._winds.shape[0] - 1)]
        # The wind observed is the one in force over the next tick (set again at its start).
        obs = self._observe()
        reward = float(self.reward(obs, act, self.step_s))
        truncated = self._step >= self._steps
        return obs, reward, False, truncated, self._info()
