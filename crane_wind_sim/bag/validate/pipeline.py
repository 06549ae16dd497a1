"""Validate the simulator against a bag: what ``crane-wind-sim validate`` runs.

A fresh simulation re-runs the bag's inputs, and its outputs are compared with the bag's recorded
ones: ``load/pose`` (or a reference pose topic), ``rope/tension`` and ``joint_states``.
``compare_runs`` compares two recorded runs on the same scales instead (``validate A --against B``).

How the inputs are replayed (the time base):
    ``applied`` (exact): the bag has the node's ``~/applied/joint_commands``, ``~/applied/wind``
    and ``~/applied/parameters`` from its first tick on (``record`` takes them by default; they
    are transient local, so a recorder that joins late still gets them if fewer than
    interface.APPLIED_DEPTH changes came before it). Each says what the node
    fed the physics from the tick its stamp names on: the commands after clamping and the
    dead-man timeout, the wind after the fusion of anemometers and the stale policy, the
    parameters at the first tick and each runtime change. The replay starts from the parameters
    of the first tick and feeds the same numbers at the same ticks through the same
    ``Simulation.step``, so it reproduces the live run to the last bit, whatever the machine's
    load was, at any rate, real time or as fast as possible.
    ``log`` (exact for bags of ``simulate``): the log times are sim times: an input logged at
    ``t`` is applied before the first tick that starts at or after ``t``, as the offline
    simulator and the node apply it. Bags of ``simulate`` replay exactly this way.
    ``receive`` (approximate): the log times are receive times (a live bag without the applied
    topics). An input received at ``r`` is applied at the tick of the first output received
    after ``r``: at that output's stamp minus one tick. (An input that reaches the node while a
    tick is computing is applied one tick later than this.) Then, if the bag has the node's
    ``load/wind`` and ``wind.profile`` is ``none``, each wind input is moved to the tick at
    which ``load/wind`` first shows its value, at most :data:`MAX_WIND_SHIFT_TICKS` later or earlier; a
    wind input no tick shows was overridden in its tick by the next one and goes with it.
    Inputs received after the last output are left out. Reference samples are placed by
    interpolating stamp against receive time.
    ``bag start``: no simulator outputs in the bag (a measured experiment with a reference): sim
    time 0 is the bag's first message; everything is placed at its log time minus that.
    ``auto`` (default): ``applied`` when the bag has the applied topics from the first tick;
    ``log`` for bags of ``simulate``, bags recorded in sim time and bags whose output log times
    equal their stamps; else ``receive``; ``bag start`` without outputs. The re-simulation starts
    from the parameters' initial state at sim time 0.

What is compared, on which scale, and the pass test:
    ``position`` (m): |p_sim - p_rec| of the load's centre of mass. Scale: the swing, the largest
    peak-to-peak range of the recorded load's x, y, z relative to the boom tip (the recorded
    ``crane/boom_tip``, else the re-simulated tip), at least 1 mm: the load's motion on its rope,
    not its travel with the slew. ``orientation`` (deg): the angle of the rotation between the
    simulated and recorded orientations. Scale: the largest recorded rotation from the first
    recorded orientation, at least 1 deg. ``tension`` (N): |F_sim - F_rec| of the rope force.
    Scale: the load's weight m g. ``joint <name>`` (m or rad): |q_sim - q_rec|. Scale: the
    peak-to-peak range of the recorded position, at least 0.01. Recorded samples are compared
    with the simulation at their stamps (exact ticks); reference samples with the simulation
    interpolated linearly between ticks. For each quantity the RMS and the maximum error are
    reported; a quantity passes if its maximum error is within its limit: the absolute tolerance
    given for it (``Tolerances``), else ``percent`` of its scale. The defaults (1 %) reject a
    5 cm shift of the pose on a 1.3 m swing and a 2 deg twist (any rotation is at most 180 deg).
    An exact replay is *reproduced* if every maximum error is within :data:`EXACT_LIMITS`.

The percentage variation of X (the paper's Fig. 10):
    dX(t) = 100 (X_sim(t) - X_rec(t)) / X_rec(t), X the world x of the load's centre of mass,
    at each recorded sample, leaving out samples where |X_rec| < 1 % of the largest |X_rec|
    (the ratio means nothing near a zero crossing). Its largest magnitude and RMS are
    reported and plotted; it is information, not part of the pass test.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .. import config
from ..core import JOINT_NAMES, Applied, InputError, ParameterError, SimParams, Simulation
from ..core.crane import boom_tip
from ..core.rotation import quat_to_bryant
from ..core.simulation import (
    S_BRYANT,
    S_JOINT_POSITIONS,
    S_ORIENTATION,
    S_POSITION,
    S_ROPE_FORCE,
    S_TIP,
    S_WIND,
    HeldInputs,
    TickBatch,
    check_applied,
    command_arrays,
)
from ..interface import (
    APPLIED,
    OUTPUTS,
    applied_joints,
    command_interfaces,
    input_key,
    input_topics,
    parameter_values,
    resolve,
)
from ..offline import InputMessage, Messages, Scheduled, replay, tick_count
from .compare import (
    DEFAULT_TOLERANCE_PCT,
    EXACT_LIMITS,
    FIG10_FLOOR,
    Quantity,
    Side,
    Tolerances,
    Variation,
    interpolate,
    joint_quantities,
    pose_quantities,
    tension_quantity,
)
from .errors import BagError
from .keys import LOG_TIME_KEY, PARAMS_KEY, SOURCE_KEY
from .reader import bag_info, read_messages

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator, Sequence

TIME_BASES = ('auto', 'applied', 'log', 'receive', 'bag start')
MAX_WIND_SHIFT_TICKS = 50
"""How far a wind input of a live bag may be moved to where the recorded load/wind shows it."""
REFERENCE_TYPES = (
    'geometry_msgs/msg/PoseStamped',
    'geometry_msgs/msg/PoseWithCovarianceStamped',
    'geometry_msgs/msg/PointStamped',
    'geometry_msgs/msg/TransformStamped',
    'nav_msgs/msg/Odometry',
)
_S = 1_000_000_000


class Report(NamedTuple):
    """The outcome of a validation."""

    bag: Path
    time_base: str
    parameters: str
    """Where the parameters came from, in words."""
    rate_hz: float
    duration_s: float
    inputs: int
    skipped_inputs: int
    """Inputs after the last output (receive time base) or invalid (skipped, as the node does)."""
    quantities: list[Quantity]
    variation: Variation | None
    tolerance_pct: float
    plots: list[Path]
    wind_ticks: tuple[int, int] | None = None
    """(ticks whose re-simulated wind at the load differs from the recorded load/wind, ticks
    compared): how well the inputs were placed in time; None without load/wind."""
    aligned: int = 0
    """Wind inputs moved to the tick at which the recorded load/wind shows them."""
    exact_inputs: bool = False
    """The inputs were replayed exactly as the run took them (applied topics, or a simulate bag)."""
    why_approximate: str = ''
    """Why an approximate time base was taken, if a reason is known."""
    parameter_changes: int = 0
    """Runtime parameter changes replayed at their ticks."""
    against: Path | None = None
    """compare_runs: the run compared with (the golden bag)."""

    @property
    def passed(self) -> bool:
        """Tell whether every quantity is within its limit."""
        return all(q.passed for q in self.quantities)

    @property
    def reproduced(self) -> bool:
        """Tell whether an exact replay gave the recorded run (every error within EXACT_LIMITS)."""
        return self.exact_inputs and bool(self.quantities) and all(
            q.max <= EXACT_LIMITS[q.kind] for q in self.quantities
        )


class _Series(NamedTuple):
    """Recorded samples of one topic: sim time (ns, float for reference), log time, values."""

    time_ns: np.ndarray
    log_ns: np.ndarray
    values: np.ndarray


class _Run(NamedTuple):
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


class _Recorded(NamedTuple):
    """What a bag holds for validation."""

    inputs: list[tuple[int, str, Any]]
    """(log time, INPUTS key, message) of the interface's input topics."""
    series: dict[str, _Series]
    applied: dict[str, list[tuple[int, Any]]]
    """APPLIED key -> (stamp, value) in stamp order: (velocity, position), a wind vector, or
    (first, name -> value) for parameters."""
    reference_frames: list[tuple[int, str]]
    """(log time, frame_id) of each reference sample."""


class _Plan(NamedTuple):
    """How to replay: the parameters at sim time 0 and the inputs placed in sim time."""

    base: str
    values: dict[str, Any]
    where: str
    inputs: list[tuple[int, str, Any]]
    """Interface inputs (sim time, key, message), for the approximate and log time bases."""
    applied: dict[str, list[tuple[int, Any]]]
    """The applied stream, for the applied time base."""
    skipped: int
    aligned: int
    exact: bool
    why_approximate: str


def _stamp(msg: Any) -> int:
    return int(msg.header.stamp.sec) * _S + int(msg.header.stamp.nanosec)


def _pose_of(msgtype: str, msg: Any) -> tuple[list[float], list[float] | None]:
    """Return the position and orientation (w, x, y, z; None for a point) of a pose-like message."""
    if msgtype == 'geometry_msgs/msg/PointStamped':
        p = msg.point
        return [p.x, p.y, p.z], None
    if msgtype == 'geometry_msgs/msg/TransformStamped':
        p, q = msg.transform.translation, msg.transform.rotation
    elif msgtype == 'geometry_msgs/msg/PoseStamped':
        p, q = msg.pose.position, msg.pose.orientation
    else:  # PoseWithCovarianceStamped, Odometry
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return [p.x, p.y, p.z], [q.w, q.x, q.y, q.z]


def _resolve_values(bag: Path, files_text: Sequence[tuple[str, str]], params: Sequence[Path],
                    overrides: Sequence[str]) -> dict[str, Any]:
    """Return config.resolve over parameter files given as text (what, text), then params, overrides."""
    with tempfile.TemporaryDirectory() as tmp:
        files: list[Path] = []
        for i, (what, text) in enumerate(files_text):
            path = Path(tmp) / f'recorded{i}.yaml'
            path.write_text(text, encoding='utf-8')
            try:
                config.read_param_file(path)
            except ParameterError as err:
                problem = str(err).removeprefix(f'{path}: ')
                msg = f'{bag}: {what}: {problem}'
                raise BagError(msg) from None
            files.append(path)
        return config.resolve([*files, *params], overrides)


def _recorded_parameters(
    bag: Path, custom: dict[str, str], params: Sequence[Path], overrides: Sequence[str]
) -> tuple[dict[str, Any], str]:
    """Return the parameter values recorded in custom_data (then params, overrides) and whence."""
    recorded = custom.get(PARAMS_KEY)
    if recorded is None and not params:
        msg = (
            f'{bag}: no parameters recorded in the bag (custom_data {PARAMS_KEY!r});'
            ' give them with --params FILE'
        )
        raise BagError(msg)
    texts = [] if recorded is None else [(f'recorded parameters (custom_data {PARAMS_KEY!r})', recorded)]
    values = _resolve_values(bag, texts, params, overrides)
    where = (['recorded in the bag'] if recorded is not None else []) + [str(p) for p in params]
    if overrides:
        where.append(f'{len(overrides)} override(s)')
    return values, ', '.join(where)


def _first_tick_parameters(
    bag: Path, first: dict[str, Any], params: Sequence[Path], overrides: Sequence[str]
) -> tuple[dict[str, Any], str]:
    """Return the parameters the node sent at its first tick (then params, overrides) and whence."""
    text = config.dump_param_file({k: v for k, v in first.items() if k in config.SPECS})
    values = _resolve_values(bag, [('~/applied/parameters at the first tick', text)], params, overrides)
    where = ['applied at the first tick (~/applied/parameters)'] + [str(p) for p in params]
    if overrides:
        where.append(f'{len(overrides)} override(s)')
    return values, ', '.join(where)


# Reading ------------------------------------------------------------------------------------


def _topics(namespace: str) -> dict[str, str]:
    """Return the OUTPUTS keys compared, by absolute topic name (and 'boom_tip', 'wind')."""
    return {resolve(OUTPUTS[k].name, namespace=namespace): k
            for k in ('pose', 'tension', 'joint_states', 'wind', 'boom_tip')}


def _read(
    bag: Path,
    *,
    namespace: str,
    reference: str | None = None,
    reference_type: str | None = None,
) -> _Recorded:
    """Read the inputs, the applied stream and the recorded series of a bag."""
    outputs = _topics(namespace)
    applied_topics = {resolve(t.name, namespace=namespace, node=config.NODE_NAME): k for k, t in APPLIED.items()}
    topics = dict(input_topics(namespace=namespace))
    topics.update({t: OUTPUTS[k].msgtype for t, k in outputs.items()})
    topics.update({t: APPLIED[k].msgtype for t, k in applied_topics.items()})
    if reference is not None and reference_type is not None:
        topics[reference] = reference_type
    inputs: list[tuple[int, str, Any]] = []
    rows: dict[str, list[tuple[int, int, list[float]]]] = {
        'pose': [], 'tension': [], 'joints': [], 'reference': [], 'wind': [], 'boom_tip': [],
    }
    applied: dict[str, list[tuple[int, Any]]] = {k: [] for k in APPLIED}
    frames: list[tuple[int, str]] = []
    for m in read_messages(bag, topics=topics):
        key = outputs.get(m.topic)
        if m.topic == reference:
            frames.append((m.time_ns, m.msg.header.frame_id))
            position, orientation = _pose_of(m.msgtype, m.msg)
            rows['reference'].append((m.time_ns, m.time_ns, position + (orientation or [])))
        elif key == 'pose':
            position, orientation = _pose_of(m.msgtype, m.msg)
            rows['pose'].append((_stamp(m.msg), m.time_ns, position + (orientation or [])))
        elif key == 'tension':
            f = m.msg.wrench.force
            rows['tension'].append((_stamp(m.msg), m.time_ns, [f.x, f.y, f.z]))
        elif key == 'joint_states':
            rows['joints'].append((_stamp(m.msg), m.time_ns, _joint_positions(bag, m)))
        elif key == 'wind':
            v = m.msg.vector
            rows['wind'].append((_stamp(m.msg), m.time_ns, [v.x, v.y, v.z]))
        elif key == 'boom_tip':
            p = m.msg.point
            rows['boom_tip'].append((_stamp(m.msg), m.time_ns, [p.x, p.y, p.z]))
        elif m.topic in applied_topics:
            kind = applied_topics[m.topic]
            applied[kind].append(_applied_item(bag, m, kind))
        else:
            key = input_key(m.topic, namespace=namespace)
            if key is not None:
                inputs.append((m.time_ns, key, m.msg))
    series = {}
    for name, r in rows.items():
        if r:
            series[name] = _Series(
                np.array([x[0] for x in r], dtype=np.int64),
                np.array([x[1] for x in r], dtype=np.int64),
                np.array([x[2] for x in r], dtype=float),
            )
    for items in applied.values():
        items.sort(key=lambda x: x[0])  # stable: the order of arrival within a stamp
    return _Recorded(inputs, series, applied, frames)


def _applied_item(bag: Path, m: Any, kind: str) -> tuple[int, Any]:
    """Return (stamp, value) of an applied message, checked as the physics would take it."""
    try:
        if kind == 'parameters':
            stamp = int(m.msg.stamp.sec) * _S + int(m.msg.stamp.nanosec)
            return stamp, (bool(len(m.msg.new_parameters)), parameter_values(m.msg))
        if kind == 'joint_commands':
            value: Any = applied_joints(m.msg)
            check_applied(Applied(value[0], value[1], (0.0, 0.0, 0.0)))
        else:
            v = m.msg.vector
            value = (float(v.x), float(v.y), float(v.z))
            check_applied(Applied((0.0,) * 4, (math.nan,) * 4, value))
    except InputError as exc:
        msg = f'{bag}: {m.topic} at {m.time_ns} ns: {exc}'
        raise BagError(msg) from None
    return _stamp(m.msg), value


def _frame(bag: Path, topic: str, frame: str, frame_id: str, time_ns: int) -> None:
    if frame not in ('', frame_id):
        msg_ = (
            f'{bag}: reference {topic!r} at {time_ns} ns is in frame {frame!r}, not the'
            f' simulation frame {frame_id!r}'
        )
        raise BagError(msg_)


def _joint_positions(bag: Path, m: Any) -> list[float]:
    names = list(m.msg.name)
    positions = list(m.msg.position)
    try:
        return [float(positions[names.index(j)]) for j in JOINT_NAMES]
    except (ValueError, IndexError):
        msg = (
            f'{bag}: topic {m.topic!r} at {m.time_ns} ns: joint_states lacks a position of one'
            f' of {", ".join(JOINT_NAMES)} (names {names!r})'
        )
        raise BagError(msg) from None


# Planning the replay ----------------------------------------------------------------------


def _applied_gap(applied: dict[str, list[tuple[int, Any]]]) -> str:
    """Return why the applied stream cannot be replayed exactly ('' if it can)."""
    if not any(applied.values()):
        return 'no ~/applied/* topics in the bag'
    for kind, items in applied.items():
        name = APPLIED[kind].name
        if not items:
            return f'no {name} in the bag'
        first = items[0]
        if first[0] != 0 or (kind == 'parameters' and not first[1][0]):
            return f'{name} starts at {first[0] * 1e-9:.9g} s, not at the first tick (recorded late?)'
    return ''


def _time_base(choice: str, custom: dict[str, str], outputs: _Series | None, gap: str) -> str:
    if choice not in TIME_BASES:
        msg = f'time base {choice!r} is not one of {", ".join(TIME_BASES)}'
        raise BagError(msg)
    if choice != 'auto':
        return choice
    if outputs is None:
        return 'bag start'
    if not gap:
        return 'applied'
    if custom.get(LOG_TIME_KEY) == 'sim' or custom.get(SOURCE_KEY) == 'offline simulate':
        return 'log'
    if np.array_equal(outputs.time_ns, outputs.log_ns):
        return 'log'
    return 'receive'


class _Clock:
    """Place log times of inputs and reference samples on the sim time axis."""

    def __init__(self, base: str, *, outputs: _Series | None, start_ns: int, dt_ns: int) -> None:
        self.base = base
        self._start = start_ns
        self._dt = dt_ns
        if base in ('receive', 'applied') and outputs is not None:
            self._recv = outputs.log_ns
            self._stamps = outputs.time_ns

    def input_time(self, log_ns: int) -> int | None:
        """Return when an input logged at log_ns takes effect; None if after the last output."""
        if self.base == 'log':
            return log_ns
        if self.base == 'bag start':
            return log_ns - self._start
        i = int(np.searchsorted(self._recv, log_ns, side='right'))
        if i == len(self._recv):
            return None
        return max(0, int(self._stamps[i]) - self._dt)

    def sample_time(self, log_ns: np.ndarray) -> np.ndarray:
        """Return the sim times (ns, float) of reference samples logged at log_ns."""
        if self.base == 'log':
            return log_ns.astype(float)
        if self.base == 'bag start':
            return (log_ns - self._start).astype(float)
        return np.interp(
            log_ns.astype(float), self._recv.astype(float), self._stamps.astype(float),
            left=np.nan, right=np.nan,
        )


def _plan(
    bag: Path,
    info: Any,
    recorded: _Recorded,
    *,
    choice: str,
    params: Sequence[Path],
    overrides: Sequence[str],
    align_wind: bool,
) -> tuple[_Plan, _Clock]:
    """Choose the time base and place every input on the sim time axis."""
    series = recorded.series
    outputs = next((series[k] for k in ('pose', 'joints', 'tension') if k in series), None)
    restarts = [t for t, (first, _) in recorded.applied['parameters'][1:] if first]
    if restarts:
        msg = (
            f'{bag}: ~/applied/parameters starts again at {restarts[0] * 1e-9:.9g} s (a ~/reset during the'
            ' recording?): validate one run per bag'
        )
        raise BagError(msg)
    gap = _applied_gap(recorded.applied)
    base = _time_base(choice, info.custom_data, outputs, gap)
    if base == 'applied' and gap:
        msg = f'{bag}: time base applied: {gap}'
        raise BagError(msg)
    if base in ('log', 'receive', 'applied') and outputs is None:
        msg = f'{bag}: time base {base!r} needs simulator outputs in the bag'
        raise BagError(msg)
    if outputs is not None and np.any(np.diff(outputs.time_ns) < 0):
        i = int(np.argmax(np.diff(outputs.time_ns) < 0))
        msg = (
            f'{bag}: output stamps go back from {outputs.time_ns[i] * 1e-9:.9g} s to'
            f' {outputs.time_ns[i + 1] * 1e-9:.9g} s (a ~/reset?): validate one run per bag'
        )
        raise BagError(msg)
    if base == 'applied':
        values, where = _first_tick_parameters(bag, recorded.applied['parameters'][0][1][1], params, overrides)
    else:
        values, where = _recorded_parameters(bag, info.custom_data, params, overrides)
        if values.get('anemometers.topics'):
            msg = (
                f'{bag}: the run fused further anemometers (anemometers.topics); without the'
                ' ~/applied/* topics validate re-simulates wind/speed and wind/velocity only'
            )
            raise BagError(msg)
    dt_ns = config.to_sim_params(values).integrator.dt_ns
    clock = _Clock(base, outputs=outputs, start_ns=info.start_ns, dt_ns=dt_ns)
    exact = base == 'applied' or (base == 'log' and info.custom_data.get(SOURCE_KEY) == 'offline simulate')
    why = '' if exact else gap if base in ('receive', 'log') else ''
    if base == 'applied':
        return _Plan(base, values, where, [], recorded.applied, 0, 0, True, ''), clock
    inputs = []
    skipped = 0
    for log_ns, key, msg_ in recorded.inputs:
        t = clock.input_time(log_ns)
        if t is None or t < 0:
            skipped += 1
            continue
        inputs.append((t, key, msg_))
    aligned = 0
    if base == 'receive' and align_wind and 'wind' in series:
        inputs, aligned = _align_wind(inputs, series['wind'], values, dt_ns=dt_ns)
    inputs.sort(key=lambda x: x[0])
    return _Plan(base, values, where, inputs, {}, skipped, aligned, exact, why), clock


def _align_wind(
    inputs: list[tuple[int, str, Any]],
    wind: _Series,
    values: dict[str, Any],
    *,
    dt_ns: int,
) -> tuple[list[tuple[int, str, Any]], int]:
    """Move each wind input to the tick at which the recorded load/wind first shows it.

    Only with wind.profile 'none' (the wind at the load is then the input itself). A wind input
    placed at the tick starting at t is moved to t + j dt, |j| <= MAX_WIND_SHIFT_TICKS, for the
    first j whose recorded load/wind (stamped at the end of that tick) equals it, and no earlier
    than the tick the wind input before it went to: the recorder may log an input before or after
    the node took it (on a busy machine it lags, by a tick or several). One that no tick shows
    was overridden by the next wind input in the same tick: it goes to that one's tick (before
    it); failing that (the wind was stale) it stays.
    """
    if values.get('wind.profile') != 'none':
        return inputs, 0
    direction = float(values['wind.direction'])
    recorded = {int(t): v for t, v in zip(wind.time_ns, wind.values, strict=True)}
    limit = MAX_WIND_SHIFT_TICKS * dt_ns
    found: list[int | None] = []
    after = None  # the tick the last wind input was found at: the next one comes no earlier
    for t, key, msg in inputs:
        if key == 'wind_velocity':
            expected = np.array([msg.vector.x, msg.vector.y, msg.vector.z])
        elif key == 'wind_speed':
            expected = msg.data * np.array([math.cos(direction), math.sin(direction), 0.0])
        else:
            found.append(t)
            continue
        first = -MAX_WIND_SHIFT_TICKS if after is None else max(-MAX_WIND_SHIFT_TICKS, (after - t) // dt_ns)
        shown = next((t + j * dt_ns for j in range(first, MAX_WIND_SHIFT_TICKS + 1)
                      if (shown_at := recorded.get(t + (j + 1) * dt_ns)) is not None
                      and np.array_equal(shown_at, expected)), None)
        found.append(shown)
        after = after if shown is None else shown
    winds = [i for i, (_, key, _) in enumerate(inputs) if key in ('wind_speed', 'wind_velocity')]
    for i, nxt in reversed(list(zip(winds, [*winds[1:], None], strict=True))):  # last first
        if found[i] is None:
            later = found[nxt] if nxt is not None else None
            t = inputs[i][0]
            found[i] = later if later is not None and 0 <= later - t <= limit else t
    placed = [t if f is None else f for (t, _, _), f in zip(inputs, found, strict=True)]
    moved = sum(1 for (t, _, _), f in zip(inputs, placed, strict=True) if f != t)
    return [(f, key, msg) for (_, key, msg), f in zip(inputs, placed, strict=True)], moved


# Re-simulating ----------------------------------------------------------------------------


def _collect(sim: Simulation, blocks: Iterator[TickBatch]) -> _Run:
    """Return the run of replay()'s blocks: each block's snapshot rows, taken as it comes."""
    parts = [(batch.times_ns(), sim.snapshots(batch)) for batch in blocks]
    rows = np.concatenate([p[1] for p in parts])
    cols = [(S_POSITION, 3), (S_ORIENTATION, 4), (S_ROPE_FORCE, 3), (S_JOINT_POSITIONS, 4), (S_BRYANT, 3),
            (S_WIND, 3), (S_TIP, 3)]
    return _Run(np.concatenate([p[0] for p in parts]), *(rows[:, c:c + w].copy() for c, w in cols))


def _resimulate(bag: Path, plan: _Plan, *, duration_ns: int) -> tuple[_Run, int, int]:
    """Run the plan until duration_ns; return the run, invalid inputs and parameter changes."""
    if plan.base == 'applied':
        run, changes = _replay_applied(bag, plan.values, plan.applied, duration_ns=duration_ns)
        return run, 0, changes
    values = plan.values
    sim = Simulation(config.to_sim_params(values))
    invalid = []  # the node ignores them too
    feed = Messages([InputMessage(*m) for m in plan.inputs], command_interface=values['command_interface'],
                    joint_interfaces=command_interfaces(values), frame_id=values['frame_id'],
                    on_invalid=lambda m, exc: invalid.append(m))
    return _collect(sim, replay(sim, feed, ticks=tick_count(sim, duration_ns))), len(invalid), 0


class _Schedule(NamedTuple):
    """The applied stream tick by tick: what each tick takes, and the parameters from a tick on."""

    applied: list[Applied]
    """Per tick: what the node fed the physics."""
    params: dict[int, SimParams]
    """Tick -> the parameters in force from it on, where they changed."""


def _schedule(bag: Path, values: dict[str, Any], applied: dict[str, list[tuple[int, Any]]], ticks: int,
              dt_ns: int, start: Applied) -> _Schedule:
    """Place the applied stream on the ticks, as the node took it (parameters first, then inputs)."""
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
        out.append(current)
    return _Schedule(out, changes)


def _replay_applied(
    bag: Path, values: dict[str, Any], applied: dict[str, list[tuple[int, Any]]], *, duration_ns: int
) -> tuple[_Run, int]:
    """Feed what the node applied at the ticks it applied it; return the run and parameter changes.

    As the node: at each tick, first the parameter changes that take effect at its start (the
    core's parameters are replaced where they differ), then the applied commands and wind, then
    the tick with them, in blocks of offline.replay (the numbers of Simulation.step, to the last bit).
    """
    sim = Simulation(config.to_sim_params(values))
    dt_ns = sim.params.integrator.dt_ns
    ticks = -(-duration_ns // dt_ns)
    plan = _schedule(bag, values, applied, ticks, dt_ns, sim.applied())
    commands = [command_arrays(a) for a in plan.applied]
    modes = np.array([c[0] for c in commands], dtype=np.int64).reshape(ticks, -1)
    held_values = np.array([c[1] for c in commands], dtype=np.float64).reshape(ticks, -1)
    winds = np.array([a.wind for a in plan.applied], dtype=np.float64).reshape(ticks, 3)
    feed = Scheduled(HeldInputs(modes, held_values, winds), plan.params)
    return _collect(sim, replay(sim, feed, ticks=ticks)), len(plan.params)


def _checked_changes(changes: dict[str, Any]) -> dict[str, Any]:
    """Return the runtime changes of simulator parameters, each checked against its spec.

    Raises:
        ParameterError: A value does not suit its parameter.
    """
    return {n: config.check_value(n, v) for n, v in changes.items() if n in config.SPECS}


# Comparing --------------------------------------------------------------------------------


def _rows_at(bag: Path, topic: str, times: np.ndarray, stamps: np.ndarray, dt_ns: int) -> np.ndarray:
    """Return the row of times (one per tick, ascending) of each stamp, which must be among them."""
    rows = np.searchsorted(times, stamps)
    inside = (rows < len(times)) & (stamps % dt_ns == 0)
    bad = ~inside
    bad[inside] = times[rows[inside]] != stamps[inside]
    if bad.any():
        t = int(stamps[np.argmax(bad)])
        msg = (
            f'{bag}: {topic} stamp {t * 1e-9:.9g} s is not a tick of the simulation at'
            f' {_S / dt_ns:g} Hz (recorded with another rate_hz? give --params)'
        )
        raise BagError(msg)
    return rows


class _Compared(NamedTuple):
    quantities: list[Quantity]
    variation: Variation | None
    overlays: dict[str, Any]
    wind_ticks: tuple[int, int] | None


def _tip_at(series: dict[str, _Series], stamps: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Return the recorded boom tip at stamps where it was recorded at all of them, else fallback."""
    tips = series.get('boom_tip')
    if tips is None:
        return fallback
    rows = np.searchsorted(tips.time_ns, stamps)
    ok = rows < len(tips.time_ns)
    if not ok.all() or not np.array_equal(tips.time_ns[rows], stamps):
        return fallback
    return tips.values[rows]


def _compare(bag: Path, run: _Run, series: dict[str, _Series], *, dt_ns: int, weight: float,
             reference: str | None, pose_topic: str, tol: Tolerances) -> _Compared:
    quantities: list[Quantity] = []
    overlays: dict[str, Any] = {}
    variation = None
    pose = series.get('reference') if reference is not None else series.get('pose')
    if pose is not None:
        if reference is not None:
            ok = np.isfinite(pose.time_ns) & (pose.time_ns >= run.time_ns[0]) & (pose.time_ns <= run.time_ns[-1])
            pose = _Series(pose.time_ns[ok], pose.log_ns[ok], pose.values[ok])
            if not pose.time_ns.size:
                msg = f'{bag}: no reference sample of {reference!r} within the simulated time'
                raise BagError(msg)
            at = pose.time_ns
            side = Side(interpolate(run.time_ns, at, run.position), interpolate(run.time_ns, at, run.orientation),
                         interpolate(run.time_ns, at, run.bryant))
            tip = interpolate(run.time_ns, at, run.tip)
        else:
            rows = _rows_at(bag, pose_topic, run.time_ns, pose.time_ns, dt_ns)
            side = Side(run.position[rows], run.orientation[rows], run.bryant[rows])
            tip = _tip_at(series, pose.time_ns, run.tip[rows])
        rec_q = pose.values[:, 3:] if pose.values.shape[1] == 7 else None
        variation = pose_quantities(pose.time_ns, side, pose.values[:, :3], rec_q, tip, tol, quantities, overlays)
    if (tension := series.get('tension')) is not None:
        rows = _rows_at(bag, 'rope/tension', run.time_ns, tension.time_ns, dt_ns)
        sim_f = run.force[rows]
        quantities.append(tension_quantity(sim_f, tension.values, weight, tol))
        overlays['tension'] = (tension.time_ns * 1e-9, np.linalg.norm(sim_f, axis=1),
                               np.linalg.norm(tension.values, axis=1))
    if (joints := series.get('joints')) is not None:
        rows = _rows_at(bag, 'joint_states', run.time_ns, joints.time_ns, dt_ns)
        quantities += joint_quantities(run.joints[rows], joints.values, tol)
        overlays['joints'] = (joints.time_ns * 1e-9, run.joints[rows], joints.values)
    wind_ticks = None
    if (wind := series.get('wind')) is not None:
        rows = _rows_at(bag, 'load/wind', run.time_ns, wind.time_ns, dt_ns)
        same = np.all(np.abs(run.wind[rows] - wind.values) <= 1e-9 * (1.0 + np.abs(wind.values)), axis=1)
        wind_ticks = (int(np.count_nonzero(~same)), int(same.size))
    return _Compared(quantities, variation, overlays, wind_ticks)


# The pipelines ----------------------------------------------------------------------------


def _open(bag: Path) -> Any:
    """Return the bag's info once every topic is of a known type (checked before reading)."""
    info = bag_info(bag)
    if info.count == 0:
        msg = f'{bag}: empty bag, nothing to validate'
        raise BagError(msg)
    read_messages(bag)
    return info


def _reference_type(bag: Path, info: Any, reference: str | None) -> str | None:
    if reference is None:
        return None
    types = {t.topic: t.msgtype for t in info.topics}
    if reference not in types:
        msg = f'{bag}: no reference topic {reference!r} in the bag (it has {sorted(types)})'
        raise BagError(msg)
    if types[reference] not in REFERENCE_TYPES:
        msg = (
            f'{bag}: reference {reference!r} has type {types[reference]!r}, expected one of'
            f' {", ".join(REFERENCE_TYPES)}'
        )
        raise BagError(msg)
    return types[reference]


def _nothing_to_compare(bag: Path, namespace: str) -> BagError:
    names = ', '.join(resolve(OUTPUTS[k].name, namespace=namespace) for k in ('pose', 'tension', 'joint_states'))
    return BagError(f'{bag}: nothing to compare: no messages on {names}')


def _duration_ns(bag: Path, series: dict[str, _Series], dt_ns: int) -> int:
    ends = [float(np.nanmax(s.time_ns)) for k, s in series.items() if s.time_ns.size and k not in ('wind', 'boom_tip')]
    duration_ns = math.ceil(max(ends) / dt_ns) * dt_ns if ends else 0
    if duration_ns <= 0:
        msg = f'{bag}: the recorded samples end at sim time 0, nothing to simulate'
        raise BagError(msg)
    return duration_ns


def validate(
    bag: str | Path,
    *,
    params: Sequence[Path] = (),
    overrides: Sequence[str] = (),
    tolerance_pct: float = DEFAULT_TOLERANCE_PCT,
    tolerances: Tolerances | None = None,
    reference: str | None = None,
    time_base: str = 'auto',
    namespace: str = '/',
    plots: Path | None = None,
    align_wind: bool = True,
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Re-simulate a bag from its inputs and compare with its recorded outputs.

    Args:
        bag: The bag.
        params: Parameter files applied over the recorded parameters, in order.
        overrides: ``name:=value`` overrides applied last.
        tolerance_pct: Pass limit, percent of each quantity's scale (when tolerances is None).
        tolerances: The pass limits, percentages and absolute ones; None: tolerance_pct alone.
        reference: A topic of measured load poses (PoseStamped, PoseWithCovarianceStamped,
            PointStamped, TransformStamped or Odometry, in the simulation's frame) compared
            instead of ``load/pose``.
        time_base: ``auto``, ``applied``, ``log``, ``receive`` or ``bag start`` (module doc).
        namespace: The simulator node's namespace in the bag.
        plots: Directory for the overlay PNGs; None draws none.
        align_wind: With the receive time base, move wind inputs to the tick at which the
            recorded load/wind shows them (see the module docstring).
        progress: Called with a line before the (possibly long) re-simulation.

    Returns:
        The report.

    Raises:
        BagError: A bad bag, nothing to compare, stamps off the tick grid, a bad reference.
        ParameterError: A bad parameter (recorded or given).
        IntegrationError: The integrator failed.

    """
    bag = Path(bag)
    tol = (tolerances or Tolerances(percent=tolerance_pct)).check()
    info = _open(bag)
    reference_type = _reference_type(bag, info, reference)
    recorded = _read(bag, namespace=namespace, reference=reference, reference_type=reference_type)
    if reference is None and not any(k in recorded.series for k in ('pose', 'tension', 'joints')):
        raise _nothing_to_compare(bag, namespace)
    plan, clock = _plan(bag, info, recorded, choice=time_base, params=params, overrides=overrides,
                        align_wind=align_wind)
    sim_params = config.to_sim_params(plan.values)
    dt_ns = sim_params.integrator.dt_ns
    series = dict(recorded.series)
    if reference is not None:
        ref = series['reference']
        series['reference'] = _Series(clock.sample_time(ref.log_ns), ref.log_ns, ref.values)  # type: ignore[arg-type]
        for time_ns, frame in recorded.reference_frames:
            _frame(bag, reference, frame, plan.values['frame_id'], time_ns)
    duration_ns = _duration_ns(bag, series, dt_ns)
    count = len(plan.inputs) if plan.base != 'applied' else sum(len(v) for v in plan.applied.values())
    if progress is not None:
        progress(f're-simulating {duration_ns * 1e-9:.2f} s of {bag} ({count} inputs, time base {plan.base})')
    run, invalid, changes = _resimulate(bag, plan, duration_ns=duration_ns)
    pose_topic = resolve(OUTPUTS['pose'].name, namespace=namespace)
    weight = sim_params.load.mass * sim_params.gravity
    result = _compare(bag, run, series, dt_ns=dt_ns, weight=weight, reference=reference,
                      pose_topic=pose_topic, tol=tol)
    files = _draw(plots, result, bag.name)
    return Report(
        bag, plan.base, plan.where, _S / dt_ns, duration_ns * 1e-9, count, plan.skipped + invalid,
        result.quantities, result.variation, tol.percent, files, result.wind_ticks, plan.aligned,
        plan.exact, plan.why_approximate, changes,
    )


def _draw(plots: Path | None, result: _Compared, title: str) -> list[Path]:
    if plots is None:
        return []
    from .overlay import draw

    return draw(plots, result.overlays, result.variation, title=title)


def compare_runs(
    bag: str | Path,
    against: str | Path,
    *,
    params: Sequence[Path] = (),
    overrides: Sequence[str] = (),
    tolerances: Tolerances = Tolerances(),
    namespace: str = '/',
    plots: Path | None = None,
) -> Report:
    """Compare a recorded run with another (its golden bag) on validate's scales.

    The runs are compared at the output stamps they share; the scales are those of the run
    compared with (``against``): its swing about its boom tip (recorded ``crane/boom_tip``, else
    from its recorded joints through the crane's kinematics), its load's weight, its joints'
    ranges. The mass and the crane's geometry come from against's parameters (recorded, or
    ``params`` and ``overrides``).

    Raises:
        BagError: A bad bag, no common stamps, nothing to compare.
        ParameterError: A bad parameter.
    """
    bag, against = Path(bag), Path(against)
    tol = tolerances.check()
    _open(bag)
    got = _read(bag, namespace=namespace).series
    info = _open(against)
    golden = _read(against, namespace=namespace)
    gap = _applied_gap(golden.applied)
    if not gap:
        values, where = _first_tick_parameters(against, golden.applied['parameters'][0][1][1], params, overrides)
    else:
        values, where = _recorded_parameters(against, info.custom_data, params, overrides)
    sim_params = config.to_sim_params(values)
    want = golden.series
    quantities: list[Quantity] = []
    overlays: dict[str, Any] = {}
    variation = None
    common: list[np.ndarray] = []

    def shared(key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        if key not in got or key not in want:
            return None
        stamps, ia, ib = np.intersect1d(got[key].time_ns, want[key].time_ns, return_indices=True)
        if not stamps.size:
            msg = f'{bag} and {against}: no {key} samples at the same stamps'
            raise BagError(msg)
        common.append(stamps)
        return stamps, ia, ib

    if (m := shared('pose')) is not None:
        stamps, ia, ib = m
        a, b = got['pose'].values[ia], want['pose'].values[ib]
        tip = _golden_tip(against, want, stamps, sim_params)
        side = Side(a[:, :3], a[:, 3:], np.array([quat_to_bryant(tuple(q)) for q in a[:, 3:]]))
        variation = pose_quantities(stamps, side, b[:, :3], b[:, 3:], tip, tol, quantities, overlays)
    if (m := shared('tension')) is not None:
        stamps, ia, ib = m
        a, b = got['tension'].values[ia], want['tension'].values[ib]
        quantities.append(tension_quantity(a, b, sim_params.load.mass * sim_params.gravity, tol))
        overlays['tension'] = (stamps * 1e-9, np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1))
    if (m := shared('joints')) is not None:
        stamps, ia, ib = m
        a, b = got['joints'].values[ia], want['joints'].values[ib]
        quantities += joint_quantities(a, b, tol)
        overlays['joints'] = (stamps * 1e-9, a, b)
    if not quantities:
        msg = f'{bag} and {against}: no output they both recorded (load/pose, rope/tension, joint_states)'
        raise BagError(msg)
    compared = _Compared(quantities, variation, overlays, None)
    end = max(float(s[-1]) for s in common) * 1e-9
    return Report(
        bag, 'stamps shared with the run compared with', where, sim_params.integrator.rate_hz, end, 0, 0,
        quantities, variation, tol.percent, _draw(plots, compared, bag.name), against=against,
    )


def _golden_tip(bag: Path, series: dict[str, _Series], stamps: np.ndarray, params: Any) -> np.ndarray:
    """Return the boom tip of a recorded run at stamps: recorded, else from its recorded joints."""
    nan = np.full((len(stamps), 3), np.nan)
    tip = _tip_at(series, stamps, nan)
    if not np.isnan(tip).any():
        return tip
    joints = series.get('joints')
    if joints is not None:
        rows = np.searchsorted(joints.time_ns, stamps)
        if (rows < len(joints.time_ns)).all() and np.array_equal(joints.time_ns[rows], stamps):
            crane = params.crane
            zero = (0.0,) * 4
            return np.array([boom_tip(tuple(q), zero, zero, crane.pivot_radius, crane.pivot_height)[0]
                             for q in joints.values[rows]])
    msg = f'{bag}: neither crane/boom_tip nor joint_states at every load/pose stamp: the swing cannot be measured'
    raise BagError(msg)


def format_report(report: Report) -> str:
    """Return the report as the text ``validate`` prints."""
    if report.against is not None:
        head = (f'validate {report.bag} against {report.against}: {report.duration_s:.2f} s compared'
                f' at the stamps both recorded; parameters of {report.against.name}: {report.parameters}')
    else:
        kind = 'exact replay' if report.exact_inputs else 'approximate'
        head = (
            f'validate {report.bag}: re-simulated {report.duration_s:.2f} s at {report.rate_hz:g} Hz'
            f' from {report.inputs} inputs (time base: {report.time_base}, {kind}'
            + (f'; {report.skipped_inputs} inputs skipped' if report.skipped_inputs else '')
            + (f'; {report.aligned} wind inputs moved to their load/wind tick' if report.aligned else '')
            + (f'; {report.parameter_changes} parameter change(s) replayed' if report.parameter_changes else '')
            + f'); parameters: {report.parameters}'
        )
    lines = [
        head,
        (f'{"quantity":<16}{"unit":<6}{"samples":>8}{"RMS error":>13}{"max error":>13}'
         f'{"max/scale":>12}  scale; limit'),
    ]
    for q in report.quantities:
        mark = '' if q.passed else '  FAIL'
        lines.append(
            f'{q.name:<16}{q.unit:<6}{q.samples:>8}{q.rms:>13.4g}{q.max:>13.4g}'
            f'{q.percent:>11.4g}%  {q.scale:.4g} {q.unit}: {q.scale_is}; limit {q.limit:.4g} {q.unit}'
            f' ({q.limit_is}){mark}'
        )
    if (v := report.variation) is not None:
        lines.append(
            f'Fig. 10, dX = 100 (X_sim - X_rec) / X_rec: max |dX| {v.max_abs:.4g} %, RMS'
            f' {v.rms:.4g} % over {v.percent.size} samples ({v.left_out} left out where'
            f' |X_rec| < {100 * FIG10_FLOOR:g} % of its peak)'
        )
    if report.wind_ticks is not None:
        differ, total = report.wind_ticks
        lines.append(
            f'inputs in time: the wind at the load differs from the recorded load/wind at {differ}'
            f' of {total} ticks' + (' (inputs taken a tick early or late)' if differ else '')
        )
    if report.against is None:
        if report.exact_inputs:
            limits = ', '.join(f'{k} {v:g}' for k, v in EXACT_LIMITS.items())
            lines.append(
                'exact replay: the run reproduced (every maximum error within ' + limits + ')'
                if report.reproduced else
                'exact replay: the run was NOT reproduced (a maximum error above ' + limits + ')'
            )
        else:
            why = f' ({report.why_approximate})' if report.why_approximate else ''
            lines.append(f'approximate replay: inputs placed by their {report.time_base} times{why}')
    for path in report.plots:
        lines.append(f'plot {path}')
    relative = all(q.limit_is.endswith('of the scale') for q in report.quantities)
    within = f'{report.tolerance_pct:g} % of its scale' if relative else 'its limit'
    lines.append(f'PASS: every maximum error within {within}' if report.passed
                 else f'FAIL: a maximum error above {within}')
    return '\n'.join(lines)
