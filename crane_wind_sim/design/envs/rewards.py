"""Rewards of the crane environments: functions of the observation and the action, swappable.

A reward is any callable reward(observation, action, dt) -> float: the observation after the step
(layout OBSERVATION_NAMES), the action taken (the commanded joint velocities), and the step's
length in seconds. It must work on one row or, for the vectorised environment, on arrays of rows
(numpy broadcasting over the leading axis does it for the rewards here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ...core.params import JOINT_NAMES
from ...errors import ParameterError

OBSERVATION_NAMES: tuple[str, ...] = (
    'theta_x', 'theta_y', 'theta_x_rate', 'theta_y_rate',
    *(f'{j}_position' for j in JOINT_NAMES), *(f'{j}_velocity' for j in JOINT_NAMES),
    'wind_x', 'wind_y', 'wind_z',
)
"""The observation's entries: rope angles (rad, as initial.rope_angles), their rates (rad/s), the
joint positions and velocities (rad, m, rad/s, m/s) and the air velocity at the load (world, m/s)."""

THETA = slice(0, 2)
THETA_RATE = slice(2, 4)
SLEW = OBSERVATION_NAMES.index('slew_position')


@dataclass(frozen=True)
class SlewToTarget:
    """The default task: bring the slew to target and keep the swing small.

    reward = -dt (slew_weight (slew - target)^2 + swing_weight (theta_x^2 + theta_y^2)
                  + rate_weight (theta_x'^2 + theta_y'^2) + action_weight |action|^2)

    in SI units (rad, rad/s; the action in its joints' units/s). Zero at rest on target with no
    swing; a return is the time integral of the weighted squares (a continuous-time LQR cost).

    Attributes:
        target: Target slew angle, rad.
        slew_weight: 1/rad^2 s.
        swing_weight: 1/rad^2 s.
        rate_weight: s/rad^2.
        action_weight: On the squared action.
    """

    target: float
    slew_weight: float = 1.0
    swing_weight: float = 100.0
    rate_weight: float = 10.0
    action_weight: float = 0.1

    def __post_init__(self) -> None:
        for name in ('target', 'slew_weight', 'swing_weight', 'rate_weight', 'action_weight'):
            value = getattr(self, name)
            if not math.isfinite(value) or (name != 'target' and value < 0.0):
                msg = f'SlewToTarget.{name} must be finite{"" if name == "target" else " and >= 0"}, got {value!r}'
                raise ParameterError(msg)

    def __call__(self, observation: npt.ArrayLike, action: npt.ArrayLike, dt: float) -> npt.NDArray[np.float64] | float:
        """Return the reward of a step (a float for one row, an array for rows)."""
        obs = np.asarray(observation, dtype=float)
        act = np.asarray(action, dtype=float)
        error = obs[..., SLEW] - self.target
        swing = np.sum(obs[..., THETA] ** 2, axis=-1)
        rate = np.sum(obs[..., THETA_RATE] ** 2, axis=-1)
        effort = np.sum(act**2, axis=-1)
        cost = self.slew_weight * error**2 + self.swing_weight * swing + self.rate_weight * rate
        out = -dt * (cost + self.action_weight * effort)
        return float(out) if np.ndim(out) == 0 else out
