"""The offline simulator's loop: inputs applied at their timestamps, one core step per tick.

The node applies what it received before each tick in the same way, so the offline simulator and
the node in lockstep give the same outputs for the same inputs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any, NamedTuple

from .core import InputError, Simulation, Snapshot
from .core.simulation import Ticks
from .interface import INPUTS, apply_input

BLOCK_TICKS = 4096
"""Ticks per compiled call of batches()."""


class InputMessage(NamedTuple):
    """An input message and when it takes effect."""

    time_ns: int
    """Sim time it arrives, ns; it takes effect at the first tick that starts at or after it."""
    key: str
    """INPUTS key of its topic."""
    msg: Any
    """The message (rosbags object)."""


def ticks(
    sim: Simulation,
    inputs: Iterable[InputMessage],
    *,
    duration_ns: int,
    command_interface: str = 'velocity',
    joint_interfaces: Mapping[str, str] | None = None,
    frame_id: str = 'world',
    on_warning: Callable[[int, str], None] | None = None,
) -> Iterator[int]:
    """Step sim from its current time until duration_ns, feeding inputs in time order.

    A generator: it advances one tick (without a snapshot) per iteration and yields the new sim
    time, so the caller decides what to read (sim.snapshot(), sim.state) and when.

    Args:
        sim: The simulation, at its start.
        inputs: Input messages sorted by time.
        duration_ns: Sim time to stop at, ns.
        command_interface: Meaning of ~/commands entries.
        joint_interfaces: Joint name -> declared command interface, for packed joint_commands.
        frame_id: The world frame.
        on_warning: Called with (time_ns, text) for each clamped command.

    Raises:
        InputError: An input message is invalid; the text says which, on which topic, when.
        IntegrationError: The integrator failed.
    """
    pending = iter(inputs)
    nxt = next(pending, None)
    while sim.time_ns < duration_ns:
        while nxt is not None and nxt.time_ns <= sim.time_ns:
            try:
                warnings = apply_input(
                    sim, nxt.key, nxt.msg, command_interface=command_interface, joint_interfaces=joint_interfaces,
                    frame_id=frame_id,
                )
            except InputError as exc:
                msg = f'{INPUTS[nxt.key].name} at t = {nxt.time_ns * 1e-9:.9g} s: {exc}'
                raise InputError(msg) from None
            if on_warning is not None:
                for text in warnings:
                    on_warning(nxt.time_ns, text)
            nxt = next(pending, None)
        sim.advance()
        yield sim.time_ns


def run(
    sim: Simulation,
    inputs: Iterable[InputMessage],
    *,
    duration_ns: int,
    on_tick: Callable[[Snapshot], None],
    command_interface: str = 'velocity',
    joint_interfaces: Mapping[str, str] | None = None,
    frame_id: str = 'world',
    on_warning: Callable[[int, str], None] | None = None,
) -> None:
    """Step sim until duration_ns as ticks() does, calling on_tick with every tick's snapshot.

    Raises:
        InputError: An input message is invalid.
        IntegrationError: The integrator failed.
    """
    for _ in ticks(sim, inputs, duration_ns=duration_ns, command_interface=command_interface,
                   joint_interfaces=joint_interfaces,
                   frame_id=frame_id, on_warning=on_warning):
        on_tick(sim.snapshot())


def batches(
    sim: Simulation,
    inputs: Iterable[InputMessage],
    *,
    duration_ns: int,
    command_interface: str = 'velocity',
    joint_interfaces: Mapping[str, str] | None = None,
    frame_id: str = 'world',
    on_warning: Callable[[int, str], None] | None = None,
    on_pull: Callable[[int, InputMessage], None] | None = None,
    block_ticks: int = BLOCK_TICKS,
) -> Iterator[Ticks]:
    """Step sim as ticks() does, block_ticks ticks per kernel call; yield each block's Ticks.

    The same ticks, inputs and numbers as ticks() (Simulation.advance(n, before_tick)), the
    records unfilled: Simulation.fill(block, which) gives what snapshot() would show after a tick.

    Args:
        sim, inputs, duration_ns, command_interface, joint_interfaces, frame_id, on_warning: As for ticks().
        on_pull: Called with (tick index from the start, message) as each input message is
            taken from inputs: the first before tick 0, each next one as the one before it is
            applied (where ticks() takes them).
        block_ticks: Ticks per compiled call.

    Raises:
        InputError: An input message is invalid (after the block of the ticks before it).
        IntegrationError: The integrator failed.
    """
    pending = iter(inputs)
    base = 0
    failure: InputError | None = None
    nxt: InputMessage | None = None

    def pull(k: int) -> InputMessage | None:
        m = next(pending, None)
        if m is not None and on_pull is not None:
            on_pull(base + k, m)
        return m

    def before_tick(k: int) -> bool:
        nonlocal nxt, failure
        t = sim.time_ns
        while nxt is not None and nxt.time_ns <= t:
            try:
                warnings = apply_input(sim, nxt.key, nxt.msg, command_interface=command_interface,
                                       joint_interfaces=joint_interfaces, frame_id=frame_id)
            except InputError as exc:
                failure = InputError(f'{INPUTS[nxt.key].name} at t = {nxt.time_ns * 1e-9:.9g} s: {exc}')
                return False
            if on_warning is not None:
                for text in warnings:
                    on_warning(nxt.time_ns, text)
            nxt = pull(k)
        return True

    dt_ns = sim.params.integrator.dt_ns
    total = max(0, -(-(duration_ns - sim.time_ns) // dt_ns))
    nxt = pull(0)
    while base < total and failure is None:
        batch = sim.advance(min(block_ticks, total - base), before_tick, snapshots=False)
        if batch.rows.shape[0]:
            yield batch
        base += batch.rows.shape[0]
    if failure is not None:
        raise failure
