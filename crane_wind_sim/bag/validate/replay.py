"""The re-simulation of a planned bag on offline.replay: its inputs, or what its run applied, at their ticks."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ... import config
from ...core import Applied, ParameterError, SimParams, Simulation
from ...core.inputs import HeldInputs
from ...core.simulation import Ticks
from ...core.snapshot import records
from ...errors import BagError
from ...messages.interface import command_interfaces
from ...scenarios.offline import InputMessage, Messages, Scheduled, replay, tick_count
from .time_base import TimeBase

if TYPE_CHECKING:
    from collections.abc import Iterator
    from pathlib import Path

    from .time_base import Plan


class Run(NamedTuple):
    """The re-simulation, one row per tick."""

    time_ns: np.ndarray
    position: np.ndarray
    orientation: np.ndarray
    """(n, 4) w, x, y, z."""
    force: np.ndarray
    joints: np.ndarray
    bryant: np.ndarray
    wind: np.ndarray
    tip: np.ndarray


_FIELDS = ('position', 'orientation', 'rope_force', 'joint_positions', 'bryant_angles', 'wind', 'boom_tip')
"""The record fields of a Run, in its order."""


def _collect(blocks: Iterator[Ticks]) -> Run:
    """Return the run of replay()'s blocks (filled records)."""
    parts = [(batch.times_ns(), batch.rows) for batch in blocks]
    rec = records(np.concatenate([p[1] for p in parts]))
    return Run(np.concatenate([p[0] for p in parts]), *(np.ascontiguousarray(rec[f]) for f in _FIELDS))


def resimulate(bag: Path, plan: Plan, *, duration_ns: int) -> tuple[Run, int, int]:
    """Run the plan until duration_ns; return the run, invalid inputs and parameter changes.

    The inputs go in as the node takes them, an invalid one skipped as the node skips it; with
    the applied time base, what the node applied goes in at the ticks it applied it.
    """
    values = plan.values
    sim = Simulation(config.to_sim_params(values))
    if plan.base is TimeBase.APPLIED:
        dt_ns = sim.params.integrator.dt_ns
        ticks = -(-duration_ns // dt_ns)
        held, changes = _schedule(bag, values, plan.applied, ticks, dt_ns, sim.applied())
        return _collect(replay(sim, Scheduled(held, changes), ticks=ticks, snapshots=True)), 0, len(changes)
    invalid: list[InputMessage] = []
    feed = Messages([InputMessage(*m) for m in plan.inputs], command_interface=values['command_interface'],
                    joint_interfaces=command_interfaces(values), frame_id=values['frame_id'],
                    on_invalid=lambda m, exc: invalid.append(m))
    return _collect(replay(sim, feed, ticks=tick_count(sim, duration_ns), snapshots=True)), len(invalid), 0


def _schedule(bag: Path, values: dict[str, Any], applied: dict[str, list[tuple[int, Any]]], ticks: int,
              dt_ns: int, start: Applied) -> tuple[HeldInputs, dict[int, SimParams]]:
    """Place the applied stream on the ticks, as the node took it: what each tick takes, the parameters' changes.

    At each tick, first the parameter changes that take effect at its start (the core's
    parameters are replaced where they differ), then the applied commands, wind and base acceleration.
    """
    values = dict(values)
    params = config.to_sim_params(values)
    current = start
    streams = {k: iter(v) for k, v in applied.items()}
    pending = {k: next(it, None) for k, it in streams.items()}
    out: list[Applied] = []
    changes: dict[int, SimParams] = {}
    first = True
    for k in range(ticks):
        t = k * dt_ns
        while (item := pending['parameters']) is not None and item[0] <= t:
            if not first:
                try:
                    values.update(_checked_changes(item[1][1]))
                    new = config.to_sim_params(values)
                except ParameterError as exc:
                    msg = f'{bag}: ~/applied/parameters at {item[0] * 1e-9:.9g} s: {exc}'
                    raise BagError(msg) from None
                if new != params:
                    changes[k] = params = new
            first = False
            pending['parameters'] = next(streams['parameters'], None)
        while (item := pending['joint_commands']) is not None and item[0] <= t:
            current = current._replace(velocity=item[1][0], position=item[1][1])
            pending['joint_commands'] = next(streams['joint_commands'], None)
        while (item := pending['wind']) is not None and item[0] <= t:
            current = current._replace(wind=item[1])
            pending['wind'] = next(streams['wind'], None)
        while (item := pending.get('base')) is not None and item[0] <= t:
            current = current._replace(base=item[1])
            pending['base'] = next(streams['base'], None)
        out.append(current)
    commands = [a.arrays() for a in out]
    modes = np.array([c[0] for c in commands], dtype=np.int64).reshape(ticks, -1)
    held = np.array([c[1] for c in commands], dtype=np.float64).reshape(ticks, -1)
    winds = np.array([a.wind for a in out], dtype=np.float64).reshape(ticks, 3)
    bases = np.array([a.base for a in out], dtype=np.float64).reshape(ticks, 3) if applied.get('base') else None
    return HeldInputs(modes, held, winds, bases), changes


def _checked_changes(changes: dict[str, Any]) -> dict[str, Any]:
    """Return the runtime changes of simulator parameters, each checked against its spec.

    Raises:
        ParameterError: A value does not suit its parameter.
    """
    return {n: config.check_value(n, v) for n, v in changes.items() if n in config.SPECS}
