"""CraneWind-v0 vectorised: many crane simulations stepped by one compiled call per tick (core.batch).

Sub-environment i behaves exactly as CraneWindEnv reset with seed + i (gymnasium's convention for
a seeded vector reset): the same wind, the same ticks, the same numbers. Autoreset is gymnasium's
next-step mode: the step after an episode ends resets that sub-environment (its action unused,
reward 0).

The batch has no moving base (core.batch): a base_acceleration, and parameters with a sea state or a
tilt (base.*), are refused with a ParameterError; CraneWindEnv (or vectorization_mode='sync') takes them.
Nor does it carry a hook block: hook.mass > 0 is refused the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ...core import ParameterError, SimParams
from ...core.batch import Batch
from ...core.kernel import WIND
from ...core.load import CENTRE_OF_MASS
from ...scenarios.wind_spec import WindSpec
from .crane_wind import BaseAcceleration, CraneWindEnv, Reward, reseeded


class CraneWindVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """num_envs CraneWindEnv in one batch of the core (the same arguments as CraneWindEnv)."""

    metadata = {'render_modes': [], 'autoreset_mode': AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int,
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
        """Build num_envs sub-environments (see CraneWindEnv for the arguments).

        Raises:
            ParameterError: As CraneWindEnv; or a moving base (base_acceleration, a sea state or a
                tilt) or a hook block (hook.mass > 0), which the batch does not support.
        """
        if base_acceleration is not None:
            msg = ('the vector env does not support a moving base (base_acceleration): its batch has no base; '
                   "use CraneWindEnv or gymnasium.make_vec(..., vectorization_mode='sync')")
            raise ParameterError(msg)
        self.env = CraneWindEnv(
            params=params, param_files=param_files, overrides=overrides, joints=joints, wind=wind,
            random_turbulence=random_turbulence, reward=reward, target_slew=target_slew,
            ticks_per_step=ticks_per_step, episode_s=episode_s, render_mode=render_mode,
        )
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.batch = Batch(self.env.params, self.num_envs, joints=self.env.joints)
        self.single_action_space = self.env.action_space
        self.single_observation_space = self.env.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs = [seeding.np_random()[0] for _ in range(self.num_envs)]
        self._winds = np.zeros((self.num_envs, 1, 3))
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def _infos(self) -> dict[str, Any]:
        """Return the infos: per sub-environment the sim time (s; ns, int64) and the load's centre of mass (n, 3)."""
        time_ns = self.batch.time_ns.copy()
        return {'time_s': time_ns * 1e-9, 'time_ns': time_ns, 'load_position': self.batch.y[:, CENTRE_OF_MASS].copy()}

    def _reset_envs(self, mask: np.ndarray) -> None:
        env = self.env
        for i in np.flatnonzero(mask):
            spec = reseeded(env.wind, self._rngs[i]) if env.random_turbulence else env.wind
            schedule = env.wind_schedule(spec)
            if self._winds.shape[1] != schedule.shape[0]:
                self._winds = np.zeros((self.num_envs, schedule.shape[0], 3))
            self._winds[i] = schedule
        self.batch.reset(mask)
        self._steps[mask] = 0
        self.batch.args[mask, WIND] = self._winds[mask, 0]

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-environment; an int seed gives sub-environment i the seed seed + i."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed)
            if len(seeds) != self.num_envs:
                msg = f'{len(seeds)} seeds for {self.num_envs} environments'
                raise ValueError(msg)
            for i, s in enumerate(seeds):
                if s is not None:
                    self._rngs[i] = seeding.np_random(s)[0]
        self._reset_envs(np.ones(self.num_envs, dtype=bool))
        self._autoreset[:] = False
        return self.batch.observe(), self._infos()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-environment (those whose episode ended last step are reset instead)."""
        env = self.env
        acts = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, len(env.joints))
        restart = self._autoreset.copy()
        running = ~restart
        last = self._winds.shape[1] - 1
        rows = np.arange(self.num_envs)
        ticks = np.minimum(self._steps[:, None] * env.ticks_per_step + np.arange(env.ticks_per_step), last)
        self.batch.advance_ticks(acts, self._winds[rows[:, None], ticks], only=running)
        self._steps[running] += 1
        tick = np.minimum(self._steps * env.ticks_per_step, last)
        self.batch.args[:, WIND] = self._winds[rows, tick]
        if restart.any():
            self._reset_envs(restart)
        obs = self.batch.observe()
        rewards = np.asarray(env.reward(obs, acts, env.step_s), dtype=np.float64).reshape(self.num_envs)
        rewards[restart] = 0.0
        truncated = running & (self._steps >= env.steps_per_episode)
        terminated = np.zeros(self.num_envs, dtype=bool)
        self._autoreset = truncated | terminated
        return obs, rewards, terminated, truncated, self._infos()

