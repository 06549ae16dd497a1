"""One run of a sweep: the core driven directly, tick by tick, with no messages and no bag.

Each tick the wind (precomputed for every tick from the run's sources) and the cycle's velocity
commands are set, then Simulation.advance(); every 1/sample_rate the load is looked at (snapshot())
for the metrics. The wind of a run, in wind axes: the recorded wind (wind.record), or the mean
wind.mean with Kaimal turbulence (wind.turbulence or wind.intensity, seeded, a 600-s or longer
period, at wind.anemometer_height), plus an extreme operating gust (gust.amplitude) starting at
gust.start; all times the warm-up ramp (warmup_ramp); turned towards wind.direction. It is the
wind at the anemometer, as the node takes it (so wind.profile and wind.anemometer_mount apply).
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .. import config
from ..control.cycle import RAMP_S, Move, scaled
from ..core import Simulation
from ..core.actuator import HOLD, VELOCITY
from ..core.aero import profile_factor
from ..core.crane import boom_tip
from ..core.inputs import ABSURD_WIND, HeldInputs
from ..core.params import JOINT_NAMES, SimParams
from ..core.snapshot import FLOAT_OFFSET
from ..core.wind import Constant, Kaimal, Recorded, eog_speed, to_world, turbulence_intensity
from ..errors import one_line
from .metrics import METRICS, STABILITY_METRICS, chart_use, residual_swing, rope_angles, wind_limits
from .runs import RunDef, node_values, sweep_values
from .spec import SweepSpec

TURBULENCE_PERIOD = 600.0
"""Shortest period of a run's turbulence series, s (the IEC 10-minute mean; longer runs get their length)."""
TURBULENCE_DT = 0.05
"""Grid spacing of the turbulence series, s."""
REST_FRACTION = 1e-9
"""A joint is at rest below this fraction of its speed limit."""


class RunResult(NamedTuple):
    """What a run gave: its metrics, or why it failed."""

    number: int
    """The run's index in the sweep."""
    seed: int
    status: str
    """'ok' or 'failed'."""
    metrics: dict[str, Any] | None
    """METRICS name -> value (None if it failed)."""
    error: str
    """'' if it did not fail, else the exception's type and text."""


@lru_cache(maxsize=8)
def _record(path: str, mode: str) -> Recorded:
    from ..scenarios.wind_spec import recorded_source

    return recorded_source(Path(path), mode=mode)


def warmup_ramp(times: np.ndarray, warmup: float) -> np.ndarray:
    """Return the warm-up's factor on the wind: a raised cosine from 0 at t = 0 to 1 at warmup, then 1.

    Smooth at both ends, it leaves a swing of order theta_static (pi / (w warmup))^2 where a linear
    ramp would leave theta_static 2 / (w warmup) (w: the swing's angular frequency).
    """
    x = np.clip(times / warmup, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * x))


def wind_series(spec: SweepSpec, run: RunDef, values: dict[str, Any], times: np.ndarray, warmup: float) -> np.ndarray:
    """Return the wind at the anemometer (n, 3), world frame, m/s, at the tick times (see the module doc)."""
    w = sweep_values(run.values)
    if w['wind.record']:
        rec = _record(str(Path(spec.base_dir) / w['wind.record']), w['wind.record_mode'])
        u = w['wind.record_scale'] * rec.sample(times + w['wind.record_start'])
    else:
        mean = w['wind.mean']
        intensity = w['wind.intensity']
        if intensity == 0.0 and w['wind.turbulence'] != 'none':
            intensity = turbulence_intensity(w['wind.turbulence'])
        if intensity > 0.0:
            span = float(times[-1]) + 1.0 if times.size else 0.0
            period = TURBULENCE_DT * math.ceil(max(TURBULENCE_PERIOD, span) / TURBULENCE_DT)
            seed = run.seed if w['wind.seed'] < 0 else w['wind.seed']
            u = Kaimal(mean=mean, intensity=intensity, height=values['wind.anemometer_height'], seed=seed,
                       duration=period, dt=TURBULENCE_DT, components=w['wind.components']).sample(times)
        else:
            u = Constant(mean).sample(times)
    if w['gust.amplitude'] > 0.0:
        u[:, 0] += eog_speed(times - (warmup + w['gust.start']), 0.0, w['gust.amplitude'], w['gust.period'])
    if warmup > 0.0:
        u *= warmup_ramp(times, warmup)[:, None]
    return to_world(u, config.wind_direction(values))


def _ticks(seconds: float, dt_ns: int) -> int:
    return math.ceil(round(seconds * 1e9) / dt_ns - 1e-9)


def _moves(spec: SweepSpec, factor: float, warmup: float) -> tuple[Move, ...]:
    return tuple(m._replace(start=m.start + warmup, end=m.end + warmup) for m in scaled(spec.moves, factor))


def _tip_wind_needed(params: SimParams) -> bool:
    """Return whether the wind at the boom tip differs from the held wind (a fixed anemometer and a profile)."""
    return params.aero.profile == 'power_law' and params.aero.anemometer_mount == 'fixed'


BLOCK_TICKS = 20_000
"""Ticks per compiled call of a run."""


def _commands(
    params: SimParams, moves: tuple[Move, ...], n: int, dt: float, active: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Return the joint commands in force over each tick: the cycle's velocities, clamped as command_velocity does.

    Tick by tick, the run commands cycle_velocities(k dt) whenever it changes and at least every
    half command timeout, so no command goes stale: over tick k the velocity of tick k is in force.
    """
    velocities = np.zeros((n, len(JOINT_NAMES)))
    t = np.arange(n) * dt
    for move in moves:  # cycle_velocities' sum, in its order
        inside = (move.start <= t) & (t < move.end - RAMP_S - 1e-9)
        velocities[inside, JOINT_NAMES.index(move.joint)] += move.speed
    vmax = np.array([lim.max_velocity for lim in params.crane.limits])
    values = np.minimum(vmax, np.maximum(-vmax, velocities))
    modes = np.full((n, len(JOINT_NAMES)), VELOCITY if active else HOLD, dtype=np.int64)
    return modes, values


def _first_bad_wind(wind: np.ndarray) -> int | None:
    """Return the first tick whose wind set_wind refuses (not finite, or absurd), None if none."""
    speed = np.sqrt((wind * wind).sum(axis=1))
    suspect = np.flatnonzero(~np.isfinite(speed) | (speed > ABSURD_WIND * (1.0 - 1e-9)))
    for k in suspect.tolist():
        vel = tuple(wind[k].tolist())
        if not all(math.isfinite(v) for v in vel) or math.hypot(*vel) > ABSURD_WIND:
            return k
    return None


def _tip_speeds(params: SimParams, q_start: np.ndarray, wind: np.ndarray) -> np.ndarray:
    """Return the horizontal wind speed at the boom tip over each tick (Simulation.boom_tip_wind at its start)."""
    crane, aero = params.crane, params.aero
    out = np.empty(wind.shape[0])
    zero = (0.0, 0.0, 0.0, 0.0)
    for k, (q, w) in enumerate(zip(q_start.tolist(), wind.tolist(), strict=True)):
        tip, _, _ = boom_tip(tuple(q), zero, zero, crane.pivot_radius, crane.pivot_height)
        f = profile_factor(tip[2], aero.anemometer_height, aero.profile_exponent)
        out[k] = math.hypot(f * w[0], f * w[1])
    return out


def _look(sim: Simulation, params: SimParams, wind: np.ndarray, moves: tuple[Move, ...], n: int, dt: float,
          stride: int, tip_wind: bool, at_rest: list[float], speeds: np.ndarray) -> tuple:
    """Run the ticks in blocks of one kernel call each; return the samples (the start and every stride-th tick)."""
    modes, values = _commands(params, moves, n, dt, bool(moves))
    bad = _first_bad_wind(wind)
    sim.set_wind(tuple(wind[0].tolist()))  # what the first look sees
    first = sim.snapshot()
    sample_t = [first.time_ns * 1e-9]
    tension = [first.tension]
    position = [first.position]
    rope = [(first.hook[0] - first.boom_tip[0], first.hook[1] - first.boom_tip[1], first.hook[2] - first.boom_tip[2])]
    rest = [all(abs(v) <= r for v, r in zip(first.joint_velocities, at_rest))]
    slack = [first.slack]
    margin = [float(sim.snapshot_row()[FLOAT_OFFSET['tipping_margin'][0]])]
    q_start = np.array([first.joint_positions])
    end = n if bad is None else bad
    for k0 in range(0, end, BLOCK_TICKS):
        k1 = min(end, k0 + BLOCK_TICKS)
        ticks = np.arange(k0, k1)
        looked = ((ticks + 1) % stride == 0) | (ticks + 1 == n)
        block = sim.advance(held=HeldInputs(modes[k0:k1], values[k0:k1], wind[k0:k1]), snapshots=looked)
        rec = block.records()
        if tip_wind:
            speeds[k0:k1] = _tip_speeds(params, np.vstack([q_start, rec['joint_positions'][:-1]]), wind[k0:k1])
            q_start = rec['joint_positions'][-1:]
        sampled = np.flatnonzero(looked)
        rows = rec[sampled]
        sample_t += (block.times_ns()[sampled] * 1e-9).tolist()
        tension += rows['tension'].tolist()
        position += [tuple(r) for r in rows['position'].tolist()]
        rope += [tuple(r) for r in (rows['hook'] - rows['boom_tip']).tolist()]
        rest += (np.abs(rows['joint_velocities']) <= np.asarray(at_rest)).all(axis=1).tolist()
        slack += (rows['slack'] != 0.0).tolist()
        margin += rows['tipping_margin'].tolist()
    if bad is not None:
        sim.set_wind(tuple(wind[bad].tolist()))  # raises the InputError that names the wind
    return sample_t, tension, position, rope, rest, slack, margin


def simulate_run(spec: SweepSpec, run: RunDef) -> dict[str, Any]:
    """Run one simulation of the sweep; return its metrics (METRICS names).

    Raises:
        Exception: Whatever the parameters, the wind or the integration raise (ParameterError,
            InputError, IntegrationError, ...).
    """
    values = node_values(spec, run.values)
    params = config.to_sim_params(values)
    lift = config.to_lift_params(values)
    sim = Simulation(params)
    dt_ns = params.integrator.dt_ns
    dt = dt_ns * 1e-9
    warm_ticks = _ticks(spec.warmup, dt_ns)
    n = warm_ticks + _ticks(spec.duration, dt_ns)
    warmup = warm_ticks * dt_ns * 1e-9
    times = np.arange(n, dtype=np.int64) * dt_ns * 1e-9
    wind = wind_series(spec, run, values, times, warmup)
    moves = _moves(spec, sweep_values(run.values)['cycle.speed_factor'], warmup)
    stride = max(1, round(params.integrator.rate_hz / spec.sample_rate_hz))
    tip_wind = _tip_wind_needed(params)
    cycle_end = max((m.end for m in moves), default=warmup)
    # A joint that stops inside a tick may keep a velocity of rounding size (1e-17): that is rest.
    at_rest = [REST_FRACTION * lim.max_velocity for lim in params.crane.limits]

    speeds = np.hypot(wind[:, 0], wind[:, 1]) if not tip_wind else np.empty(n)
    sample_t, tension, position, rope, rest, slack, margin = _look(sim, params, wind, moves, n, dt, stride, tip_wind,
                                                                   at_rest, speeds)

    t = np.asarray(sample_t)
    measured = t >= warmup - 1e-12
    deflection, theta_x, theta_y = rope_angles(np.asarray(rope)[measured])
    tension_m = np.asarray(tension)[measured]
    k_max = int(np.argmax(deflection))
    after = np.asarray(rest)[measured] & (t[measured] >= cycle_end - 1e-12)
    first = int(np.argmax(after)) if after.any() else None
    residual = math.nan if first is None else residual_swing(theta_x[first:], theta_y[first:])
    gust_t = np.append(times, n * dt_ns * 1e-9)
    gust_s = np.append(speeds, speeds[-1])
    limits = wind_limits(gust_t, gust_s, lift, start=warmup)
    chart = chart_use(np.asarray(position)[measured], tension_m, lift)
    out = {
        'max_deflection_rad': float(deflection[k_max]),
        'max_deflection_time_s': float(t[measured][k_max] - warmup),
        'max_tension_n': float(tension_m.max()),
        'dynamic_factor': float(tension_m.max()) / (params.load.mass * params.gravity),
        'min_tension_n': float(tension_m.min()),
        'residual_swing_rad': residual,
        'slack': bool(np.asarray(slack)[measured].any()),
        'max_gust_mps': limits.max_gust,
        **{k: float(v) for k, v in limits.time_above.items()},
        'en13000_limit_mps': limits.permissible,
        'max_utilisation_pct': chart.utilisation,
        'max_utilisation_radius_m': chart.radius,
    }
    metrics = {m.name: out[m.name] for m in METRICS}
    if params.stability.enabled:
        metrics[STABILITY_METRICS[0].name] = float(np.min(np.asarray(margin)[measured]))
    return metrics


def execute_run(spec: SweepSpec, run: RunDef) -> RunResult:
    """Run one simulation of the sweep; return its metrics, or its failure (never raises for a failed run)."""
    try:
        metrics = simulate_run(spec, run)
    except Exception as exc:  # noqa: BLE001 - a failed run is a result, reported with its parameters
        text = one_line(exc)
        return RunResult(run.number, run.seed, 'failed', None, f'{type(exc).__name__}: {text}')
    return RunResult(run.number, run.seed, 'ok', metrics, '')


def warm_up() -> None:
    """Load the core's compiled code in this process (numba's cache), so that forked workers start warm."""
    sim = Simulation(SimParams())
    sim.set_wind((1.0, 0.0, 0.0))
    sim.command_velocity(0, 0.1)
    sim.advance()
    sim.snapshot()
