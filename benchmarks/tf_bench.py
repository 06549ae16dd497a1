"""What a tick's /tf costs to pack: cdr.TfEncoder beside rosbags' serialisation (prints, asserts nothing).

    .venv/bin/python benchmarks/tf_bench.py

Times building and packing the two transforms of /tf (world -> boom_tip, world -> load) for one
snapshot, best of 5 repeats, without DDS (publishing costs the same for both; node_bench measures
the node's). The bytes are the same (test/test_cdr.py).
"""

from __future__ import annotations

import timeit

from crane_wind_sim import config
from crane_wind_sim.core import Simulation
from crane_wind_sim.messages import frames
from crane_wind_sim.messages.cdr import TfEncoder
from crane_wind_sim.messages.interface import serialize


def _best_us(fn: object, number: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6  # type: ignore[arg-type]


def main() -> None:
    """Print the table."""
    sim = Simulation(config.to_sim_params(config.defaults()))
    sim.set_wind((12.0, 0.0, 0.0))
    snap = sim.step()
    ids = frames.Frames()
    dynamic = TfEncoder(ids.dynamic())
    fast = _best_us(lambda: dynamic.encode(snap.time_ns, frames.dynamic_transforms(snap)), 20_000)
    slow = _best_us(
        lambda: serialize(frames.tf_message(snap.time_ns, ids.dynamic(), frames.dynamic_transforms(snap))), 2_000
    )
    print('/tf of one tick (2 transforms)      us per message')
    print(f'  cdr.TfEncoder                      {fast:8.2f}')
    print(f'  rosbags message + serialize_cdr    {slow:8.2f}   ({slow / fast:.0f}x)')


if __name__ == '__main__':
    main()
