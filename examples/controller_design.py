"""Controller design outside ROS: three slew controllers through CraneWind-v0, and their returns.

    .venv/bin/python examples/controller_design.py [--wind SPEC] [--seed N] [--episodes N]

The task is the environment's default (rewards.SlewToTarget): slew the paper's crane by 90 deg
and keep the load's swing small, under the wind of --wind (default: Kaimal turbulence about
8 m/s, drawn anew from the seed each episode). The controllers:

- random: uniform slew velocity commands within the speed limit;
- zvd: the operator's 90 deg move at 0.2 rad/s shaped by the ZVD shaper (crane_wind_sim.control),
  tuned to the slow swing mode of the box;
- lqr: an LQR designed with python-control on linearize()'s model, tracking the operator's move
  (needs python-control: pip install control).

Each prints its mean return and the residual swing after the move (rad). See
docs/controller-design.md.
"""

from __future__ import annotations

import argparse
import math

import gymnasium as gym
import numpy as np

import crane_wind_sim
from crane_wind_sim import linearize
from crane_wind_sim.control import InputShaper, swing_frequency, zvd_impulses
from crane_wind_sim.control.cycle import RAMP_S, Move, cycle_velocities
from crane_wind_sim.core import Simulation
from crane_wind_sim.design.linear import minimal_state
from crane_wind_sim.sweep.metrics import residual_swing

MOVE = Move('slew', 1.0, 1.0 + (math.pi / 2) / 0.2 + RAMP_S, 0.2)
"""The operator's 90 deg slew at 0.2 rad/s from t = 1 s."""


def zvd_policy(env: gym.Env) -> callable:
    """Return the ZVD-shaped operator command as a policy of the env's time."""
    p = env.unwrapped.params
    a, _, c = p.load.size
    shaper = InputShaper(zvd_impulses(swing_frequency(p.rope.length, c / 2, (a * a + c * c) / 12)))

    def policy(obs: np.ndarray, t: float) -> np.ndarray:
        return np.array([shaper.update(t, cycle_velocities(t, [MOVE])[0])])

    return policy


def lqr_policy(env: gym.Env) -> callable:
    """Return an LQR on the linear model tracking the operator's trapezoid, as a policy."""
    import control

    p = env.unwrapped.params
    model = linearize(p, joints=('slew',))
    names = ('theta_y', 'rot_y', 'theta_y_rate', 'omega_y', 'slew', 'slew_rate')  # the x-z swing at 90 deg
    idx = [model.states.index(n) for n in names]
    gain, _, _ = control.lqr(model.A[np.ix_(idx, idx)], model.B[idx, :1],
                             np.diag([200.0, 50.0, 20.0, 5.0, 10.0, 1.0]), np.array([[1.0]]))
    step = env.unwrapped.step_s
    ref = Simulation(p)  # the operator's move as the actuator makes it
    reference = []
    for k in range(round(env.unwrapped.episode_s / step) + 2):
        for _ in range(env.unwrapped.ticks_per_step):
            ref.command_velocity('slew', cycle_velocities(k * step, [MOVE])[0])
            ref.advance()
        reference.append((ref.joints[0][0], ref.joints[1][0]))
    reference.insert(0, (p.crane.initial_slew, 0.0))

    def policy(obs: np.ndarray, t: float) -> np.ndarray:
        sim = env.unwrapped.simulation
        k = round(t / step)
        x = minimal_state(p, model, sim.state, *sim.joints)[idx]
        x_ref = np.zeros(len(idx))
        x_ref[4] = reference[k][0] - p.crane.initial_slew
        x_ref[5] = reference[k][1]
        accel = (reference[k + 1][1] - reference[k][1]) / step - float(gain[0] @ (x - x_ref))
        return np.array([sim.joints[1][0] + accel * step])

    return policy


def run(env: gym.Env, make_policy: callable, episodes: int, seed: int) -> tuple[float, float]:
    """Return the mean return and mean residual swing (after the move) of a policy over episodes."""
    returns, swings = [], []
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        policy = make_policy(env)
        total, t, angles = 0.0, 0.0, []
        done = False
        while not done:
            action = np.clip(policy(obs, t), env.action_space.low, env.action_space.high)
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
            t = info['time_s']
            done = terminated or truncated
            if t > MOVE.end + 5.0:
                angles.append(obs[:2])
        returns.append(total)
        swings.append(residual_swing(*np.array(angles).T))
    return float(np.mean(returns)), float(np.mean(swings))


def main() -> None:
    """Print the returns of the random policy, the ZVD shaper and the LQR."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--wind', default='kaimal:mean=8,class=B')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--episodes', type=int, default=3)
    args = parser.parse_args()
    env = gym.make(crane_wind_sim.ENV_ID, wind=args.wind, ticks_per_step=5, episode_s=30.0)
    env.action_space.seed(args.seed)

    def random_policy(env: gym.Env) -> callable:
        return lambda obs, t: env.action_space.sample()

    policies = {'random': random_policy, 'zvd': zvd_policy}
    try:
        import control  # noqa: F401 - only to know whether the LQR can be designed
        policies['lqr'] = lqr_policy
    except ImportError:
        print('python-control is not installed: no LQR (pip install control)')
    print(f'CraneWind-v0, paper crane, 90 deg slew, wind {args.wind}, {args.episodes} episodes of 30 s')
    print(f'{"policy":>8} {"mean return":>12} {"residual swing rad":>19}')
    for name, make in policies.items():
        mean_return, swing = run(env, make, args.episodes, args.seed)
        print(f'{name:>8} {mean_return:12.3f} {swing:19.4f}')


if __name__ == '__main__':
    main()
