"""The offline simulation into a bag: what ``crane-wind-sim simulate`` runs, as a function of typed options.

:func:`simulate` reads the input bags (and a ``--wind`` source), runs the core from time 0 to the
duration, and writes the inputs and the outputs into one bag, with the parameters in its
``custom_data``. Inputs take effect at the first tick that starts at or after their time (as
offline.ticks has it); the outputs of a tick are stamped with the time at its end.

Two loops give the same bag. The batched one (the default) drives offline.replay: it runs a block
of ticks in one batched call, computes the outputs of the whole block (Simulation.snapshots),
packs each output's CDR for the block with numpy (cdr.OutputEncoder.pack_rows) and writes it in
one go (BagWriter.write_rows). The
tick-by-tick one (``batch=False``) builds rosbags messages from each tick's snapshot and writes
them one by one: the reference the batched loop is held to, byte for byte
(test/bag/test_simulate.py).
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .. import config
from ..core import Simulation, Snapshot
from ..core.checks import number
from ..errors import SimulateError
from ..messages import markers
from ..messages.cdr import InputEncoder, OutputEncoder
from ..messages.interface import INPUTS, OUTPUTS, command_interfaces, input_key, input_topics, outputs, resolve
from ..messages.typestore import jazzy_typestore
from ..package import __version__
from ..scenarios.builtin import DEFAULT_SCENARIO, SCENARIOS
from ..scenarios.offline import InputMessage, batches, run
from .keys import PARAMS_KEY
from .qos import qos_profile
from .reader import read_messages
from .writer import BagWriter, Compression, Storage

MAX_DURATION_S = 1.0e7


@dataclass(frozen=True)
class SimulateOptions:
    """What to simulate offline and where to write it (the options of ``crane-wind-sim simulate``)."""

    scenario: str | None = None
    """Built-in scenario (its parameter file, input bag and duration); with neither params nor
    inputs, the default scenario."""
    params: tuple[Path, ...] = ()
    """ROS 2 parameter files, applied in order after the scenario's."""
    overrides: tuple[str, ...] = ()
    """``NAME:=VALUE`` overrides, applied last."""
    inputs: tuple[Path, ...] = ()
    """Input bags, after the scenario's."""
    duration_s: float | None = None
    """Sim seconds (default: the scenario's)."""
    out: Path | None = None
    """Output bag (default: out/<scenario> or out/simulation)."""
    storage: Storage = 'mcap'
    overwrite: bool = False
    """Replace an existing output bag."""
    markers: bool = False
    """Also write ~/markers at markers.rate_hz of sim time."""
    wind: str | None = None
    """A wind_spec source on the anemometer topics, replacing the input bags' wind."""
    output_rate_hz: float | None = None
    """Record the outputs at this rate of sim time (the first tick, then the first of each
    period, as the markers); None: every tick."""
    compression: Compression | None = None
    """MCAP chunk compression, 'zstd' or 'lz4'; None: none."""
    batch: bool = True
    """Run the batched loop (offline.replay); False: tick by tick (the reference)."""


class SimulateResult(NamedTuple):
    """What a run wrote."""

    out: Path
    duration_s: float
    """Sim seconds."""
    wall_s: float
    """Wall seconds, from the first tick to the closed bag."""


def read_inputs(paths: Sequence[Path]) -> list[InputMessage]:
    """Return the input messages of bags, merged in time order.

    Raises:
        BagError: A bag cannot be read or holds an input topic of the wrong type.
    """
    topics = input_topics()
    keys = {topic: input_key(topic) for topic in topics}
    return [InputMessage(m.time_ns, keys[m.topic], m.msg) for m in read_messages(paths, topics=topics)]  # type: ignore[arg-type]


def with_wind(inputs: list[InputMessage], spec: str | None, duration: float, frame_id: str) -> list[InputMessage]:
    """Return inputs with the wind of a wind_spec source in place of theirs (inputs unchanged without it)."""
    if spec is None:
        return inputs
    from ..scenarios.wind_spec import input_messages, parse_wind_spec

    wind = input_messages(parse_wind_spec(spec), duration=duration, frame_id=frame_id)
    kept = [m for m in inputs if m.key not in ('wind_speed', 'wind_velocity')]
    return sorted(kept + wind, key=lambda m: m.time_ns)


def _period_ns(rate_hz: float | None, tick_hz: float) -> int | None:
    if rate_hz is None:
        return None
    if not (math.isfinite(rate_hz) and 0.0 < rate_hz <= tick_hz):
        msg = f'--output-rate must be in (0, rate_hz = {tick_hz:g}] Hz, got {rate_hz!r}'
        raise SimulateError(msg)
    return max(1, round(1e9 / rate_hz))


class _Progress:
    def __init__(self, total_ns: int, log: Callable[[str], None] | None) -> None:
        self.total = total_ns
        self.log = log
        self.start = time.monotonic()
        self.last: float | None = None

    def __call__(self, time_ns: int) -> None:
        now = time.monotonic()
        if self.last is None:  # the clock starts at the first tick, after set-up
            self.last = now
        if self.log is not None and now - self.last >= 1.0:
            self.last = now
            pct = 100.0 * time_ns / self.total
            self.log(f'simulated {time_ns * 1e-9:.1f} / {self.total * 1e-9:.1f} s ({pct:.0f} %)')


def simulate(
    options: SimulateOptions,
    *,
    log: Callable[[str], None] | None = None,
    warn: Callable[[str], None] | None = None,
) -> SimulateResult:
    """Run the offline simulation the options describe; write its bag.

    Args:
        options: What to run and where to write it.
        log: Called with a progress line about once a second (None: quiet).
        warn: Called with each warning (a clamped command), ``t = ... s: text``.

    Returns:
        Where the bag went, the sim seconds and the wall time.

    Raises:
        SimulateError: The options do not describe a run.
        ParameterError: A parameter is invalid.
        InputError: An input message is invalid.
        BagError: An input bag cannot be read, or the output bag cannot be written.
        IntegrationError: The integrator failed.
    """
    o = options
    scenario = None
    if o.scenario is not None or (not o.params and not o.inputs):
        name = o.scenario or DEFAULT_SCENARIO
        if name not in SCENARIOS:
            msg = f'unknown scenario {name!r} (known: {", ".join(sorted(SCENARIOS))})'
            raise SimulateError(msg)
        scenario = SCENARIOS[name]
    files = ([scenario.param_path()] if scenario else []) + list(o.params)
    input_bags = ([scenario.inputs_path()] if scenario else []) + list(o.inputs)
    values = config.resolve(files, list(o.overrides))
    params = config.to_sim_params(values)
    duration = o.duration_s if o.duration_s is not None else (scenario.duration if scenario else None)
    if duration is None:
        msg = 'give --duration (or --scenario)'
        raise SimulateError(msg)
    duration = number('--duration', duration, low=0.0, high=MAX_DURATION_S, low_open=True, smallest=1e-3, unit=' s')
    period = _period_ns(o.output_rate_hz, params.integrator.rate_hz)
    out = o.out or Path('out') / (scenario.name if scenario else 'simulation')
    inputs = read_inputs(input_bags) if input_bags else []
    inputs = with_wind(inputs, o.wind, duration, values['frame_id'])
    custom = {
        PARAMS_KEY: config.dump_param_file(values),
        'crane_wind_sim.version': __version__,
        'crane_wind_sim.source': 'offline simulate',
    }
    if scenario:
        custom['crane_wind_sim.scenario'] = scenario.name
    if o.wind:
        custom['crane_wind_sim.wind'] = o.wind
    if o.output_rate_hz is not None:
        custom['crane_wind_sim.output_rate_hz'] = f'{o.output_rate_hz:g}'
    duration_ns = round(duration * 1e9)
    progress = _Progress(duration_ns, log)
    out.parent.mkdir(parents=True, exist_ok=True)
    with BagWriter(out, storage=o.storage, custom_data=custom, overwrite=o.overwrite,
                   compression=o.compression) as writer:
        for key, t in INPUTS.items():
            if t.optional and not any(m.key == key for m in inputs):
                continue  # a feature that is off: its topic stays out of the bag
            writer.add_topic(resolve(t.name), t.msgtype,
                             qos=None if t.qos != 'sensor' else qos_profile(reliability='best_effort', depth=5))
        for output in outputs(values).values():
            writer.add_topic(resolve(output.name), output.msgtype)
        marks = _Markers(values, writer) if o.markers else None
        loop = _batched if o.batch else _per_tick
        loop(Simulation(params), inputs, values, writer, duration_ns, period, marks, progress, warn)
    wall = time.monotonic() - progress.start
    return SimulateResult(out, duration, wall)


class _Markers:
    """The markers' topic in the bag, and which ticks send them (markers.due at markers.rate_hz)."""

    def __init__(self, values: dict[str, Any], writer: BagWriter) -> None:
        self.period = markers.period_ns(values['markers.rate_hz'])
        if self.period is None:
            msg = '--markers needs markers.rate_hz > 0'
            raise SimulateError(msg)
        self.params = markers.MarkerParams.from_values(values)
        self.topic = resolve(markers.TOPIC.name)
        writer.add_topic(self.topic, markers.TOPIC.msgtype)
        self.last: int | None = None

    def due(self, time_ns: int) -> bool:
        if markers.due(time_ns, self.last, self.period):  # type: ignore[arg-type]
            self.last = time_ns
            return True
        return False


def _warn_at(warn: Callable[[str], None] | None) -> Callable[[int, str], None]:
    def say(time_ns: int, text: str) -> None:
        if warn is not None:
            warn(f't = {time_ns * 1e-9:.3f} s: {text}')

    return say


def _tick(extra: tuple[int, int, str, int, bytes]) -> int:
    return extra[0]


def _tick_phase(extra: tuple[int, int, str, int, bytes]) -> tuple[int, int]:
    return extra[0], extra[1]


def _per_tick(sim: Simulation, inputs: list[InputMessage], values: dict[str, Any], writer: BagWriter,
              duration_ns: int, period: int | None, marks: _Markers | None, progress: _Progress,
              warn: Callable[[str], None] | None) -> None:
    """The tick-by-tick loop: each tick's snapshot encoded message by message (OutputEncoder.encode)."""
    frame_id = values['frame_id']
    encoder = OutputEncoder(frame_id=frame_id, load_frame_id=values['load_frame_id'])
    out_topics = {key: resolve(t.name) for key, t in outputs(values).items()}
    in_topics = {key: resolve(t.name) for key, t in INPUTS.items()}
    more = [key for key in outputs(values) if key not in OUTPUTS]
    last: int | None = None

    def fed() -> Iterator[InputMessage]:
        for m in inputs:
            if m.time_ns < duration_ns:
                writer.write(in_topics[m.key], m.time_ns, m.msg)
            yield m

    def on_tick(snap: Snapshot) -> None:
        nonlocal last
        if period is None or markers.due(snap.time_ns, last, period):
            last = snap.time_ns
            for key in OUTPUTS:
                writer.write_raw(out_topics[key], snap.time_ns, encoder.encode(snap, key))
            for key in more:  # not in a Snapshot: from the record
                data = encoder.pack_rows(key, np.array([snap.time_ns]), sim.snapshot_row()[None])[0].tobytes()
                writer.write_raw(out_topics[key], snap.time_ns, data)
        if marks is not None and marks.due(snap.time_ns):
            writer.write(marks.topic, snap.time_ns, markers.marker_array(snap, marks.params))
        progress(snap.time_ns)

    run(sim, fed(), duration_ns=duration_ns, on_tick=on_tick, command_interface=values['command_interface'],
        joint_interfaces=command_interfaces(values), frame_id=frame_id, on_warning=_warn_at(warn))


def _batched(sim: Simulation, inputs: list[InputMessage], values: dict[str, Any], writer: BagWriter,
             duration_ns: int, period: int | None, marks: _Markers | None, progress: _Progress,
             warn: Callable[[str], None] | None) -> None:
    """The batched loop: blocks of ticks of offline.replay, their outputs packed and written at once.

    The writes come in the order of the tick-by-tick loop: an input message when the one before
    it is applied (the first before the first tick), a tick's outputs after it, then its markers.
    """
    frame_id = values['frame_id']
    encoder = OutputEncoder(frame_id=frame_id, load_frame_id=values['load_frame_id'])
    keys = list(outputs(values))
    out_topics = [resolve(outputs(values)[k].name) for k in keys]
    in_topics = {key: resolve(t.name) for key, t in INPUTS.items()}
    typestore = jazzy_typestore()
    packer = InputEncoder()
    extras: list[tuple[int, int, str, int, bytes]] = []
    """(tick, phase, topic, time, data): phase 0 before the tick's outputs, 2 after them."""

    def pulled(tick: int, m: InputMessage) -> None:
        if m.time_ns < duration_ns:
            extras.append((tick, 0, in_topics[m.key], m.time_ns, packer.encode(m.key, m.msg)))

    last: int | None = None
    base = 0
    for batch in batches(sim, inputs, duration_ns=duration_ns, command_interface=values['command_interface'],
                         joint_interfaces=command_interfaces(values),
                         frame_id=frame_id, on_warning=_warn_at(warn), on_pull=pulled):
        n = batch.rows.shape[0]
        times = batch.times_ns()
        if period is None:
            chosen = np.ones(n, dtype=bool)
        else:
            slot = times // period
            before = np.concatenate([[-1 if last is None else last // period], slot[:-1]])
            chosen = slot != before
            if chosen.any():
                last = int(times[np.flatnonzero(chosen)[-1]])
        marked = np.zeros(n, dtype=bool)
        if marks is not None:
            for k in range(n):
                marked[k] = marks.due(int(times[k]))
        needed = np.flatnonzero(chosen | marked)
        rows = sim.fill(batch, needed)
        where = np.full(n, -1)
        where[needed] = np.arange(needed.size)
        out_rows = where[chosen]
        out_times = times[chosen]
        for k in np.flatnonzero(marked).tolist():
            snap = Snapshot.of(int(times[k]), rows[where[k]])
            data = bytes(typestore.serialize_cdr(markers.marker_array(snap, marks.params), markers.TOPIC.msgtype))  # type: ignore[union-attr]
            extras.append((base + k, 2, marks.topic, snap.time_ns, data))  # type: ignore[union-attr]
        if marks is not None:
            extras.sort(key=_tick_phase)  # the markers after the inputs of their tick and the ones before
        split = bisect.bisect_left(extras, base + n, key=_tick)
        here, extras[:split] = extras[:split], []
        # Row index of each extra: the chosen ticks before it (its own tick's outputs if after them).
        ticks_chosen = np.flatnonzero(chosen)
        at = np.array([e[0] - base for e in here], dtype=np.int64)
        after = np.array([e[1] == 2 for e in here], dtype=bool)
        index = np.where(after, np.searchsorted(ticks_chosen, at, side='right'),
                         np.searchsorted(ticks_chosen, at, side='left')).tolist()
        placed = [(i, e[2], e[3], e[4]) for i, e in zip(index, here, strict=True)]
        payloads = [encoder.pack_rows(key, out_times, rows[out_rows]) for key in keys]
        writer.write_rows(out_topics, out_times, payloads, placed)
        base += n
        progress(int(times[-1]))
