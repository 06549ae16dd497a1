"""Small sweep specs for the tests: short runs on the paper's crane, cheap enough for a 2-core machine."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from crane_wind_sim.control.cycle import cycle_velocities
from crane_wind_sim.core import JOINT_NAMES
from crane_wind_sim.core.snapshot import records
from crane_wind_sim.sweep import SweepSpec, parse_spec

SMALL: dict[str, Any] = {
    'name': 'small',
    'seed': 11,
    'runs': 2,
    'duration': 6.0,
    'base': {'scenario': 'paper-crane-cycle', 'set': {'rate_hz': 50.0}},
    'cycle': [{'joint': 'slew', 'start': 0.0, 'end': 3.0, 'speed': 0.2}],
    'parameters': {
        'wind.mean': {'uniform': [6.0, 12.0]},
        'wind.turbulence': 'B',
        'rope.length': {'grid': [3.0, 5.0]},
    },
}
"""4 runs of 6 s at 50 Hz: a grid of 2 rope lengths, a drawn mean wind with seeded turbulence."""


def small(**changes: Any) -> dict[str, Any]:
    """Return a copy of SMALL with top-level keys changed (None removes one)."""
    doc = copy.deepcopy(SMALL)
    for key, value in changes.items():
        if value is None:
            doc.pop(key, None)
        else:
            doc[key] = value
    return doc


def spec_of(doc: dict[str, Any], tmp_path: Path | None = None) -> SweepSpec:
    """Return the parsed spec of a document (relative paths from tmp_path)."""
    return parse_spec(doc, source='test.yaml', base_dir=tmp_path or Path('.'))


def write_spec(path: Path, doc: dict[str, Any]) -> Path:
    """Write a spec document as YAML; return its path."""
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding='utf-8')
    return path


def look_tick_by_tick(sim: Any, params: Any, wind: np.ndarray, moves: tuple, n: int, dt: float, stride: int,
                      tip_wind: bool, at_rest: list[float], speeds: np.ndarray) -> tuple:
    """The samples of a sweep run taken the plain way: per tick set_wind, command_velocity (on a change
    and every half command timeout), advance(), and snapshot() every stride ticks (sweep.simulate._look's
    signature, to stand in for it)."""
    timeout = params.inputs.command_timeout
    refresh = max(1, math.floor(0.5 * timeout / dt)) if timeout > 0.0 else n + 1
    samples: tuple[list, ...] = ([], [], [], [], [], [], [])

    def look() -> None:
        snap = sim.snapshot()
        h, tip = snap.hook, snap.boom_tip
        for out, value in zip(samples, (snap.time_ns * 1e-9, snap.tension, snap.position,
                                        (h[0] - tip[0], h[1] - tip[1], h[2] - tip[2]),
                                        all(abs(v) <= r for v, r in zip(snap.joint_velocities, at_rest)), snap.slack,
                                        float(records(sim.snapshot_row())['tipping_margin']))):
            out.append(value)

    command = [0.0] * len(JOINT_NAMES)
    last_command = -refresh
    for k in range(n):
        sim.set_wind(wind[k].tolist())
        if tip_wind:
            tw = sim.boom_tip_wind()
            speeds[k] = math.hypot(tw[0], tw[1])
        if moves:
            v = cycle_velocities(k * dt, moves)
            if v != command or k - last_command >= refresh:
                for j, vj in enumerate(v):
                    sim.command_velocity(j, vj)
                command, last_command = v, k
        if k == 0:
            look()
        sim.advance()
        if (k + 1) % stride == 0 or k + 1 == n:
            look()
    return samples
