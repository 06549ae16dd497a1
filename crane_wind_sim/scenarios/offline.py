"""The offline loop: the core run over known inputs, in blocks of ticks (what simulate and validate drive).

:func:`replay` runs the ticks in blocks of one kernel call (Simulation.advance); a feed
says what each block's ticks take. :class:`Messages` feeds input messages as the node takes them
(each before the first tick that starts at or after its time); :class:`Scheduled` feeds inputs
known per tick, with the parameters changing at given ticks (what a recorded run applied).
:func:`ticks` is the tick-by-tick reference: the same inputs through Simulation.advance.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

from ..core import InputError, Simulation, Snapshot
from ..core.inputs import HeldInputs
from ..core.simulation import Ticks
from ..messages.interface import INPUTS, apply_input

if TYPE_CHECKING:
    from ..core import SimParams

BLOCK_TICKS = 4096
"""Ticks per kernel call of replay()."""


class InputMessage(NamedTuple):
    """An input message and when it takes effect."""

    time_ns: int
    """Sim time it arrives, ns; it takes effect at the first tick that starts at or after it."""
    key: str
    """INPUTS key of its topic."""
    msg: Any
    """The message (rosbags object)."""


class Feed(Protocol):
    """What replay() feeds the core, block by block."""

    stopped: bool
    """Set when the feed can give no more ticks (finish() says why)."""

    def plan(self, sim: Simulation, tick: int, n: int) -> HeldInputs:
        """Return the inputs of at most n ticks from tick (index from the start), applying what they take."""

    def finish(self) -> None:
        """Raise what stopped the feed, if anything did."""


class Messages:
    """Input messages fed as the node takes them: each before the first tick starting at or after its time.

    Args:
        inputs: Input messages sorted by time.
        command_interface: Meaning of ~/commands entries.
        joint_interfaces: Joint name -> declared command interface, for packed joint_commands.
        frame_id: The world frame.
        on_warning: Called with (time_ns, text) for each clamped command.
        on_pull: Called with (tick index from the start, message) as each message is taken from
            inputs: the first at once, each next one as the one before it is applied.
        on_invalid: Called with (message, error) for an invalid message, which is then skipped
            (as the node skips it); None: the feed stops before the tick and finish() raises.
    """

    def __init__(
        self,
        inputs: Iterable[InputMessage],
        *,
        command_interface: str = 'velocity',
        joint_interfaces: Mapping[str, str] | None = None,
        frame_id: str = 'world',
        on_warning: Callable[[int, str], None] | None = None,
        on_pull: Callable[[int, InputMessage], None] | None = None,
        on_invalid: Callable[[InputMessage, InputError], None] | None = None,
    ) -> None:
        self._pending = iter(inputs)
        self._command_interface = command_interface
        self._joint_interfaces = joint_interfaces
        self._frame_id = frame_id
        self._on_warning = on_warning
        self._on_pull = on_pull
        self._on_invalid = on_invalid
        self.stopped = False
        self._failure: InputError | None = None
        self._next = self._pull(0)

    def _pull(self, tick: int) -> InputMessage | None:
        m = next(self._pending, None)
        if m is not None and self._on_pull is not None:
            self._on_pull(tick, m)
        return m

    def apply_due(self, sim: Simulation, tick: int) -> bool:
        """Apply the messages due at sim's time, before tick; False if one was invalid (the feed stops)."""
        nxt = self._next
        while nxt is not None and nxt.time_ns <= sim.time_ns:
            try:
                warnings = apply_input(sim, nxt.key, nxt.msg, command_interface=self._command_interface,
                                       joint_interfaces=self._joint_interfaces, frame_id=self._frame_id)
            except InputError as exc:
                if self._on_invalid is None:
                    self._failure = InputError(f'{INPUTS[nxt.key].name} at t = {nxt.time_ns * 1e-9:.9g} s: {exc}')
                    self.stopped = True
                    return False
                self._on_invalid(nxt, exc)
                warnings = []
            if self._on_warning is not None:
                for text in warnings:
                    self._on_warning(nxt.time_ns, text)
            nxt = self._next = self._pull(tick)
        return True

    def plan(self, sim: Simulation, tick: int, n: int) -> HeldInputs:
        """Return the inputs of n ticks from tick (fewer if a message is invalid), applying the messages."""
        return sim.plan(n, lambda k: self.apply_due(sim, tick + k))

    def finish(self) -> None:
        """Raise the InputError of the invalid message that stopped the feed, if one did."""
        if self._failure is not None:
            raise self._failure


class Scheduled:
    """Inputs known per tick, and the parameters in force from given ticks on.

    Args:
        held: The inputs of every tick, from tick 0.
        params: Tick -> the parameters from that tick on (set before it), where they change.
    """

    def __init__(self, held: HeldInputs, params: Mapping[int, SimParams] | None = None) -> None:
        self._held = held
        self._params = dict(params or {})
        self.stopped = False

    def plan(self, sim: Simulation, tick: int, n: int) -> HeldInputs:
        """Return the inputs of n ticks from tick, up to the next parameter change (setting the one at tick)."""
        if tick in self._params:
            sim.set_params(self._params[tick])
        end = min([tick + n, *(k for k in self._params if k > tick)])
        h = self._held
        return HeldInputs(h.modes[tick:end], h.values[tick:end], h.winds[tick:end],
                          None if h.bases is None else h.bases[tick:end])

    def finish(self) -> None:
        """Nothing stops a schedule."""


def tick_count(sim: Simulation, duration_ns: int) -> int:
    """Return how many ticks take sim from its time to duration_ns (the last may end after it)."""
    return max(0, -(-(duration_ns - sim.time_ns) // sim.params.integrator.dt_ns))


def replay(sim: Simulation, feed: Feed, *, ticks: int, block_ticks: int = BLOCK_TICKS,
           snapshots: bool = False) -> Iterator[Ticks]:
    """Run ticks ticks of sim, block_ticks per kernel call, with what feed gives; yield each block's Ticks.

    The numbers of Simulation.advance tick by tick (docs/exactness.md). With snapshots each record
    is filled; else Simulation.fill(block, which) fills those asked for (before the next block: a
    feed may change the parameters).

    Raises:
        InputError: An invalid input message (Messages; after the block of the ticks before it).
        IntegrationError: The integrator failed.
    """
    done = 0
    while done < ticks and not feed.stopped:
        held = feed.plan(sim, done, min(block_ticks, ticks - done))
        n = held.winds.shape[0]
        if not n:
            break
        yield sim.advance(held=held, snapshots=snapshots)
        done += n
    feed.finish()


def batches(sim: Simulation, inputs: Iterable[InputMessage], *, duration_ns: int,
            block_ticks: int = BLOCK_TICKS, **feed: Any) -> Iterator[Ticks]:
    """replay() of input messages (Messages(inputs, **feed)) until duration_ns.

    The same ticks, inputs and numbers as ticks() (test/test_offline.py).
    """
    return replay(sim, Messages(inputs, **feed), ticks=tick_count(sim, duration_ns), block_ticks=block_ticks)


def ticks(sim: Simulation, inputs: Iterable[InputMessage], *, duration_ns: int, **feed: Any) -> Iterator[int]:
    """Step sim tick by tick until duration_ns with the inputs of Messages(inputs, **feed): the reference of replay().

    A generator: it advances one tick (without a snapshot) per iteration and yields the new sim
    time, so the caller decides what to read (sim.snapshot(), sim.state) and when.

    Raises:
        InputError: An input message is invalid; the text says which, on which topic, when.
        IntegrationError: The integrator failed.
    """
    messages = Messages(inputs, **feed)
    k = 0
    while sim.time_ns < duration_ns:
        if not messages.apply_due(sim, k):
            messages.finish()
        sim.advance()
        k += 1
        yield sim.time_ns


def run(sim: Simulation, inputs: Iterable[InputMessage], *, duration_ns: int, on_tick: Callable[[Snapshot], None],
        **feed: Any) -> None:
    """Step sim until duration_ns as ticks() does, calling on_tick with every tick's snapshot.

    Raises:
        InputError: An input message is invalid.
        IntegrationError: The integrator failed.
    """
    for _ in ticks(sim, inputs, duration_ns=duration_ns, **feed):
        on_tick(sim.snapshot())
