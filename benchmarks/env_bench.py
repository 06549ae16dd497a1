"""Speed of CraneWind-v0: steps per second of one env, of the batched vector env, and of gymnasium's SyncVectorEnv.

    .venv/bin/python benchmarks/env_bench.py [--envs 1 8 64] [--seconds 10]

Each env step is 5 ticks of 10 ms (the paper's crane at 100 Hz) with random slew commands under
Kaimal turbulence. The batched env (CraneWindVectorEnv) advances all its sims in one compiled call
per tick; SyncVectorEnv steps one CraneWindEnv after another. Prints, asserts nothing.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import crane_wind_sim
from crane_wind_sim.design.envs import CraneWindVectorEnv

KWARGS = {'wind': 'kaimal:mean=10,class=B', 'episode_s': 30.0}


def _rate(env: gym.Env | gym.vector.VectorEnv, n: int, seconds: float) -> float:
    """Return sim steps per wall second (sub-env steps summed), after a warm-up."""
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(20):
        env.step(env.action_space.sample())
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        env.step(env.action_space.sample())
        steps += n
    return steps / (time.perf_counter() - start)


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--envs', type=int, nargs='+', default=[1, 8, 64])
    parser.add_argument('--seconds', type=float, default=5.0)
    args = parser.parse_args()
    single = _rate(gym.make(crane_wind_sim.ENV_ID, **KWARGS), 1, args.seconds)
    print(f'CraneWind-v0, paper crane, 5 ticks of 10 ms a step; {args.seconds:g} s of wall time each')
    print(f'single env: {single:9.0f} steps/s ({single * 0.05:7.0f}x real time)')
    print(f'{"envs":>5} {"batched steps/s":>16} {"sync steps/s":>13} {"batched/sync":>13}')
    for n in args.envs:
        batched = _rate(CraneWindVectorEnv(n, **KWARGS), n, args.seconds)
        sync = _rate(gym.make_vec(crane_wind_sim.ENV_ID, num_envs=n, vectorization_mode='sync', **KWARGS), n,
                     args.seconds)
        print(f'{n:5d} {batched:16.0f} {sync:13.0f} {batched / sync:13.2f}')


if __name__ == '__main__':
    np.set_printoptions(precision=3)
    main()
