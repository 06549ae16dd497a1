"""The built-in scenarios: the paper's wind tunnel and its crane's working cycle.

Each scenario is a parameter file in msg_config/, an input bag in bags/ and a duration. The input
messages are made here, from their definitions; `python -m crane_wind_sim.scenarios.builtin` rewrites the
input bags (see bags/README.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import stamps
from ..control.cycle import PAPER_CYCLE, Move, cycle_velocities
from ..core.params import JOINT_NAMES
from ..messages.interface import INPUTS, TYPESTORE, resolve
from ..resources import share_path
from .offline import InputMessage
from .wind_data import read_toa5

_T = TYPESTORE.types


class Scenario(NamedTuple):
    """A built-in scenario."""

    name: str
    param_file: str
    """File name in msg_config/."""
    inputs_bag: str
    """Bag directory name in bags/."""
    duration: float
    """Sim seconds."""
    description: str

    def param_path(self) -> Path:
        """Return the path of its parameter file."""
        return share_path('msg_config', self.param_file)

    def inputs_path(self) -> Path:
        """Return the path of its input bag."""
        return share_path('bags', self.inputs_bag)


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            'paper-wind-tunnel', 'paper_wind_tunnel.yaml', 'paper_wind_tunnel_inputs', 20.0,
            'Table 1: 0.133 kg box on 0.28 m from a fixed point, wind +X from 0 to 5.3 m/s in 12 s.',
        ),
        Scenario(
            'paper-crane-cycle', 'paper_crane.yaml', 'paper_crane_cycle_inputs', 40.0,
            'Table 2: 1200 kg load, slew, telescope, luff and winch in turn under gusts up to 18 m/s.',
        ),
    )
}

DEFAULT_SCENARIO = 'paper-crane-cycle'

COMMAND_RATE_HZ = 20.0
"""Rate at which the scenarios' command publisher repeats its commands (the dead man needs them)."""

CRANE_WIND_START_S = 510.0
"""Where in the shipped anemometer record the crane cycle's 40 s of wind begin (12:53:30)."""
CRANE_WIND_PEAK = 18.0
"""The crane cycle's wind is the record scaled so that its peak between 10 and 30 s is this, m/s."""


def topic_name(key: str) -> str:
    """Return the topic of an input (an interface.INPUTS key) in the root namespace."""
    return resolve(INPUTS[key].name)


def wind_tunnel_inputs(duration: float = 20.0, rate_hz: float = 20.0) -> list[InputMessage]:
    """Return the wind tunnel's wind: +X, rising linearly from 0 to 5.3 m/s in 12 s, then held."""
    out = []
    for k in range(round(duration * rate_hz) + 1):
        t = k / rate_hz
        speed = 5.3 * min(t / 12.0, 1.0)
        out.append(InputMessage(stamps.from_seconds(t), 'wind_speed', _T['std_msgs/msg/Float64'](data=speed)))
    return out


def crane_cycle_commands(
    duration: float = 40.0, moves: Sequence[Move] = PAPER_CYCLE, rate_hz: float = COMMAND_RATE_HZ
) -> list[InputMessage]:
    """Return joint_commands (velocities of all four joints) at rate_hz for a working cycle."""
    names = list(JOINT_NAMES)
    out = []
    for k in range(round(duration * rate_hz) + 1):
        t = k / rate_hz
        vel = cycle_velocities(t, moves)
        header = _T['std_msgs/msg/Header'](
            stamp=_T['builtin_interfaces/msg/Time'](sec=int(t), nanosec=round((t % 1) * stamps.NS_PER_S)),
            frame_id='',
        )
        msg = _T['sensor_msgs/msg/JointState'](
            header=header, name=names, position=np.zeros(0), velocity=np.array(vel),
            effort=np.zeros(0),
        )
        out.append(InputMessage(stamps.from_seconds(t), 'joint_commands', msg))
    return out


def crane_cycle_wind(toa5: str | Path, duration: float = 40.0) -> tuple[list[InputMessage], float]:
    """Return the crane cycle's gusts and the scale applied to the real record.

    The horizontal speed of the record from CRANE_WIND_START_S on, scaled so that its peak between
    10 and 30 s is CRANE_WIND_PEAK, blowing towards +X (wind.direction = 0) as in the paper.
    """
    rec = read_toa5(toa5)
    t = rec.time - CRANE_WIND_START_S
    speed = rec.horizontal_speed
    window = (t >= 0.0) & (t <= duration + 1e-9)
    gust = window & (t >= 10.0) & (t <= 30.0)
    scale = CRANE_WIND_PEAK / float(speed[gust].max())
    out = [
        InputMessage(stamps.from_seconds(ti), 'wind_speed', _T['std_msgs/msg/Float64'](data=float(scale * s)))
        for ti, s in zip(t[window], speed[window])
    ]
    return out, scale
