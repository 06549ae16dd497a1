"""MuJoCo against the core on paper-crane-cycle at equal accuracy (prints tables, asserts nothing).

    .venv/bin/pip install -r benchmarks/requirements.txt   # MuJoCo: optional, for this script only
    .venv/bin/python benchmarks/mujoco_bench.py [--rate 100] [--duration 40] [--repeat 3] [--target 1e-4]

The same load on the same rope under the same wind, in MuJoCo (MJCF built below from the scenario's
parameters): the boom tip is a mocap body put each step on the exact tip trajectory of the core's
run (its joint positions and velocities per tick, the tip from crane.boom_tip); from it a light
capsule (the rope, 1 mg) on a ball joint; in the capsule's frame the box (mass and principal
inertia of the parameters, a homogeneous 1200 kg box 2.21 x 0.85 x 0.85 m) on a slide joint along
the rope (the winch) and a ball joint at its hook (the top-face centre). Gravity -9.81 z, no contacts.

- MuJoCo gives a mocap body no velocity and no acceleration: its subtree is carried along rigidly,
  and its dynamics is that of the frame translating with the tip. The d'Alembert force -m a_tip
  (a uniform field, like gravity) is therefore applied at the centre of mass of the box and of the
  rope through xfrc_applied, a_tip being the step's mean tip acceleration (the change of the tip's
  velocity over the step, divided by the step). Without it the model converges to something else
  (printed below).
- The rope is a rigid link with ball joints, not a tendon held by an equality constraint: MuJoCo's
  constraints are soft (solref/solimp, timeconst at least two steps) and their reference velocity
  does not see the mocap body's motion. Tried on this scenario (a free box, a spatial tendon from a
  tip site to a hook site, RK4 at 1 ms, timeconst 2 ms, solimp 0.9999): the rope stretches by up to
  1.7 mm as the slew starts and the centre of mass ends 7.5 mm off, 8 mm at 0.25 ms; the default
  timeconst (20 ms) gives 32 mm. A rigid link keeps |hook - tip| exact by construction.
- The winch pays out in the last 10 s: the slide joint carries an armature of 1e16 kg (a drum of
  effectively infinite inertia) driven by the generalised force armature x chi''. It follows the
  core's chi(t) to within T t^2 / (2 armature), about 1e-9 m over 40 s, whatever the load does.
- The wind is eq. 14-15 with v_r = W (the paper's): air density, C_D and the box's edges of the
  parameters, the area from the box's orientation in MuJoCo, the wind speed of the input bag held
  per tick as the core holds it. It is applied as xfrc_applied at the box's centre of mass, set once
  per step from the state at the step's start (RK4: after mj_kinematics; implicitfast: between
  mj_step1 and mj_step2), so it is held over the step. A last configuration writes the same forces
  from mjcb_passive instead, evaluated at every RK4 stage, to show what that hold costs. (Euler gives
  the numbers of implicitfast here: nothing in the model depends on velocity.)

Each configuration's step is swept (h = tick / steps per tick) until the centre of mass is within
--target of the DOP853 reference (largest distance over the run); then the core's cheapest setting
of core_bench's table within the target, side by side. Every wall time is the best of --repeat runs.
MuJoCo's wall time includes the Python that drives it (the tip's kinematics once per tick, the forces
once per step or stage), not reading the joints off the core's run; "mj_step alone" is a loop of bare
mj_step calls, as many as the run takes: MuJoCo's own share.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from reference import (
    TOLERANCES,
    Run,
    Scenario,
    batched_trajectory,
    best_of,
    load_scenario,
    max_distance,
    reference,
    trajectory,
)

from crane_wind_sim import config
from crane_wind_sim.core import SimParams
from crane_wind_sim.core.crane import boom_tip
from crane_wind_sim.core.jit import jit
from crane_wind_sim.scenarios.offline import InputMessage

ROPE_MASS = 1e-6
"""Mass of the rope capsule, kg (MuJoCo needs some; it moves the load by ~1e-8 m)."""
ROPE_RADIUS = 0.01
"""Radius of the rope capsule, m."""
WINCH_ARMATURE = 1e16
"""Armature of the winch slide, kg: large enough that the load cannot push it off chi(t)."""

SWEEP = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000)
"""Steps per tick tried first."""
REFINE = (3, 4, 6, 8, 12, 15, 25, 30, 40, 60, 80, 120, 150, 250, 300, 400, 600, 800)
"""Steps per tick tried between the last miss and the first hit of the target."""


class Track(NamedTuple):
    """What drives MuJoCo, per tick: the joints at the tick's start and their accelerations over it."""

    position: np.ndarray
    """(ticks, 4): slew, telescope, luff, winch."""
    velocity: np.ndarray
    """(ticks, 4)."""
    acceleration: np.ndarray
    """(ticks, 4), constant over each tick."""
    wind: np.ndarray
    """(ticks, 3), air velocity held over each tick, m/s."""


class MjRun(NamedTuple):
    """One MuJoCo run."""

    wall: float
    positions: np.ndarray
    """Centre of mass of the box at the end of every tick, (ticks, 3), m."""
    steps: int


class Config(NamedTuple):
    """A way of running MuJoCo."""

    label: str
    integrator: str
    stagewise: bool
    """Forces written from mjcb_passive at every stage instead of once per step."""


CONFIGS = (
    Config('RK4, forces per step', 'RK4', stagewise=False),
    Config('implicitfast, forces per step', 'implicitfast', stagewise=False),
    Config('RK4, forces per stage', 'RK4', stagewise=True),
)


def check_supported(params: SimParams) -> None:
    """Refuse parameters whose model the MJCF here does not build.

    Raises:
        SystemExit: Elastic rope, wind profile, aerodynamic damping or a start off the hanging rest.
    """
    unsupported = []
    if params.rope.model != 'rigid':
        unsupported.append(f'rope.model = {params.rope.model!r} (only rigid)')
    if params.aero.profile != 'none':
        unsupported.append(f'wind.profile = {params.aero.profile!r} (only none)')
    if params.aero.relative_velocity:
        unsupported.append("aero.relative_velocity = true (only the paper's v_r = W)")
    init = params.initial
    if any(init.rope_angles) or any(init.bryant_angles) or any(init.angular_velocity):
        unsupported.append('a start off the hanging rest (initial.*)')
    if unsupported:
        msg = 'mujoco_bench does not model ' + '; '.join(unsupported)
        raise SystemExit(msg)


def held_wind(params: SimParams, inputs: list[InputMessage], ticks: int) -> np.ndarray:
    """Return the wind held over each tick: the last message stamped at or before the tick's start."""
    dt_ns = params.integrator.dt_ns
    direction = params.inputs.wind_direction
    wind = np.zeros((ticks, 3))
    current = (0.0, 0.0, 0.0)
    messages = iter(m for m in inputs if m.key in ('wind_speed', 'wind_velocity'))
    nxt = next(messages, None)
    for k in range(ticks):
        while nxt is not None and nxt.time_ns <= k * dt_ns:
            if nxt.key == 'wind_speed':
                speed = float(nxt.msg.data)
                current = (speed * math.cos(direction), speed * math.sin(direction), 0.0)
            else:
                v = nxt.msg.vector
                current = (v.x, v.y, v.z)
            nxt = next(messages, None)
        wind[k] = current
    return wind


def make_track(params: SimParams, scenario: Scenario, ref: Run) -> Track:
    """Return the joints of the reference run per tick and the bag's wind as the core held it.

    Raises:
        SystemExit: A joint's acceleration jumps inside a tick, or the core held another wind.
    """
    crane = params.crane
    start = (crane.initial_slew, crane.initial_telescope, crane.initial_luff, params.rope.length)
    q = np.array([start] + [s.joint_positions for s in ref.snapshots])
    qd = np.array([(0.0,) * 4] + [s.joint_velocities for s in ref.snapshots])
    dt = params.integrator.dt_ns * 1e-9
    qdd = (qd[1:] - qd[:-1]) / dt
    drift = np.abs(q[:-1] + qd[:-1] * dt + 0.5 * qdd * dt * dt - q[1:])
    if drift.max() > 1e-9:
        tick = int(np.argmax(drift.max(axis=1)))
        msg = f'a joint acceleration jumps inside tick {tick}: this drive needs jumps at tick boundaries'
        raise SystemExit(msg)
    wind = held_wind(params, scenario.inputs, len(ref.snapshots))
    core_wind = np.array([s.wind for s in ref.snapshots])
    if not np.allclose(wind, core_wind, rtol=0.0, atol=1e-12):
        tick = int(np.argmax(np.abs(wind - core_wind).max(axis=1)))
        msg = f'the core held another wind at tick {tick}: {core_wind[tick]} m/s, not {wind[tick]}'
        raise SystemExit(msg)
    return Track(q[:-1], qd[:-1], qdd, wind)


@jit
def tip_track(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, taus: np.ndarray, r0: float, z0: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the boom tip's position, velocity and acceleration at offsets taus into a tick, (n, 3) each."""
    n = taus.size
    pos = np.empty((n, 3))
    vel = np.empty((n, 3))
    acc = np.empty((n, 3))
    a = (qdd[0], qdd[1], qdd[2], qdd[3])
    for k in range(n):
        t = taus[k]
        x = (q[0] + (qd[0] + 0.5 * a[0] * t) * t, q[1] + (qd[1] + 0.5 * a[1] * t) * t,
             q[2] + (qd[2] + 0.5 * a[2] * t) * t, q[3] + (qd[3] + 0.5 * a[3] * t) * t)
        v = (qd[0] + a[0] * t, qd[1] + a[1] * t, qd[2] + a[2] * t, qd[3] + a[3] * t)
        p, pv, pa = boom_tip(x, v, a, r0, z0)
        for i in range(3):
            pos[k, i] = p[i]
            vel[k, i] = pv[i]
            acc[k, i] = pa[i]
    return pos, vel, acc


def mjcf(params: SimParams, integrator: str, timestep: float) -> str:
    """Return the MJCF of the load on its rope below a mocap boom tip."""
    crane = params.crane
    load = params.load
    q0 = (crane.initial_slew, crane.initial_telescope, crane.initial_luff, params.rope.length)
    tip, _, _ = boom_tip(q0, (0.0,) * 4, (0.0,) * 4, crane.pivot_radius, crane.pivot_height)
    chi = params.rope.length
    hook = load.hook_offset
    a, b, c = load.size

    def vec(v: tuple[float, ...]) -> str:
        return ' '.join(repr(float(x)) for x in v)

    return f"""
<mujoco model="crane_wind_sim load on rope">
  <option timestep="{timestep!r}" integrator="{integrator}" gravity="0 0 {-params.gravity!r}">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="tip" mocap="true" pos="{vec(tip)}">
      <body name="rope">
        <joint name="swing" type="ball"/>
        <geom type="capsule" fromto="0 0 0 0 0 {-chi!r}" size="{ROPE_RADIUS!r}" mass="{ROPE_MASS!r}"/>
        <body name="load" pos="{vec((-hook[0], -hook[1], -chi - hook[2]))}">
          <joint name="winch" type="slide" axis="0 0 -1" armature="{WINCH_ARMATURE!r}"/>
          <joint name="hook" type="ball" pos="{vec(hook)}"/>
          <inertial pos="0 0 0" mass="{load.mass!r}" diaginertia="{vec(load.principal_inertia)}"/>
          <geom type="box" size="{vec((a / 2, b / 2, c / 2))}" mass="0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


class Bench:
    """MuJoCo runs of one scenario."""

    def __init__(self, mujoco: Any, params: SimParams, track: Track) -> None:
        """Keep what every run needs."""
        self.mj = mujoco
        self.params = params
        self.track = track
        self.dt = params.integrator.dt_ns * 1e-9

    def model(self, integrator: str, n: int) -> tuple[Any, Any]:
        """Return a fresh (model, data) at steps of tick / n."""
        model = self.mj.MjModel.from_xml_string(mjcf(self.params, integrator, self.dt / n))
        return model, self.mj.MjData(model)

    def run(self, cfg: Config, n: int, *, dalembert: bool = True) -> MjRun:
        """Run the scenario with n steps per tick; return the centre of mass at every tick's end."""
        mj = self.mj
        model, data = self.model(cfg.integrator, n)
        h = self.dt / n
        load, rope = model.body('load').id, model.body('rope').id
        winch = model.jnt_dofadr[model.joint('winch').id]
        m_load, m_rope = float(model.body_mass[load]), float(model.body_mass[rope])
        lp = self.params.load
        a, b, c = lp.size
        area = (b * c, a * c, a * b)
        k_drag = 0.5 * self.params.aero.air_density * lp.drag_coefficient
        r0, z0 = self.params.crane.pivot_radius, self.params.crane.pivot_height
        tr = self.track
        ticks = len(tr.acceleration)
        out = np.empty((ticks, 3))
        xfrc, mocap, xmat, xipos = data.xfrc_applied, data.mocap_pos, data.xmat, data.xipos
        step_taus = np.arange(n + 1) * h
        stage_taus = np.arange(2 * n + 1) * (0.5 * h)
        tick_state: dict[str, Any] = {}

        def wind_force() -> tuple[float, float, float]:
            wx, wy, wz, ux, uy, uz, ks = tick_state['wind']
            r = xmat[load].tolist()
            s = (area[0] * abs(r[0] * ux + r[3] * uy + r[6] * uz)
                 + area[1] * abs(r[1] * ux + r[4] * uy + r[7] * uz)
                 + area[2] * abs(r[2] * ux + r[5] * uy + r[8] * uz))
            f = ks * s
            return f * wx, f * wy, f * wz

        def apply(fw: tuple[float, float, float], acc: list[float]) -> None:
            xfrc[load, 0] = fw[0] - m_load * acc[0]
            xfrc[load, 1] = fw[1] - m_load * acc[1]
            xfrc[load, 2] = fw[2] - m_load * acc[2]
            xfrc[rope, 0] = -m_rope * acc[0]
            xfrc[rope, 1] = -m_rope * acc[1]
            xfrc[rope, 2] = -m_rope * acc[2]

        def passive(_model: Any, d: Any) -> None:
            k = round((d.time - tick_state['t0']) * 2.0 / h)
            apply(wind_force(), tick_state['acc'][k])

        kinematics, step, step1, step2 = mj.mj_kinematics, mj.mj_step, mj.mj_step1, mj.mj_step2
        if cfg.stagewise:
            mj.set_mjcb_passive(passive)
        try:
            start = time.perf_counter()
            for tick in range(ticks):
                q, qd, qdd = tr.position[tick], tr.velocity[tick], tr.acceleration[tick]
                wx, wy, wz = tr.wind[tick].tolist()
                speed = math.sqrt(wx * wx + wy * wy + wz * wz)
                unit = (wx / speed, wy / speed, wz / speed) if speed > 0.0 else (0.0, 0.0, 0.0)
                tick_state['wind'] = (wx, wy, wz, *unit, k_drag * speed)
                data.qfrc_applied[winch] = WINCH_ARMATURE * qdd[3]
                if cfg.stagewise:
                    pos, _, acc = tip_track(q, qd, qdd, stage_taus, r0, z0)
                    tick_state['t0'] = data.time = tick * self.dt
                    tick_state['acc'] = acc.tolist() if dalembert else np.zeros_like(acc).tolist()
                    pos = pos[::2]
                else:
                    pos, vel, _ = tip_track(q, qd, qdd, step_taus, r0, z0)
                    mean = ((vel[1:] - vel[:-1]) / h if dalembert else np.zeros((n, 3))).tolist()
                positions = pos.tolist()
                for k in range(n):
                    mocap[0] = positions[k]
                    if cfg.stagewise:
                        step(model, data)
                    elif cfg.integrator == 'RK4':  # mj_step1/2 would fall back to Euler
                        kinematics(model, data)
                        apply(wind_force(), mean[k])
                        step(model, data)
                    else:
                        step1(model, data)
                        apply(wind_force(), mean[k])
                        step2(model, data)
                mocap[0] = positions[n]
                kinematics(model, data)
                out[tick] = xipos[load]
            wall = time.perf_counter() - start
        finally:
            if cfg.stagewise:
                mj.set_mjcb_passive(None)
        return MjRun(wall, out, ticks * n)

    def bare(self, integrator: str, n: int, steps: int) -> float:
        """Return the wall time of steps bare mj_step calls at steps of tick / n."""
        model, data = self.model(integrator, n)
        step = self.mj.mj_step
        start = time.perf_counter()
        for _ in range(steps):
            step(model, data)
        return time.perf_counter() - start


class Row(NamedTuple):
    """One step size of a sweep."""

    n: int
    run: MjRun
    error: float


def sweep(
    measure: Callable[[int], MjRun], ref: np.ndarray, target: float
) -> list[Row]:
    """Try SWEEP until the target is reached (and at least three steps, to show the order of
    convergence), then REFINE between the last miss and the first hit."""
    rows: list[Row] = []
    for n in SWEEP:
        result = measure(n)
        rows.append(Row(n, result, max_distance(result.positions, ref)))
        if len(rows) >= 3 and any(r.error <= target for r in rows):
            break
    hits = [r.n for r in rows if r.error <= target]
    if not hits:
        return rows
    hit = hits[0]
    miss = max((r.n for r in rows if r.n < hit), default=0)
    for n in REFINE:
        if miss < n < hit:
            result = measure(n)
            rows.append(Row(n, result, max_distance(result.positions, ref)))
    return sorted(rows, key=lambda r: r.n)


def first_hit(rows: list[Row], target: float) -> Row | None:
    """Return the row of the largest step within the target, if any."""
    return next((r for r in rows if r.error <= target), None)


def main() -> None:
    """Print the sweeps and the comparison at the target accuracy."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate', type=float, default=100.0, help='tick rate, Hz')
    parser.add_argument('--duration', type=float, default=40.0, help='sim seconds')
    parser.add_argument('--repeat', type=int, default=3, help='runs per timing; the best is kept')
    parser.add_argument('--target', type=float, default=1e-4, help='largest CoM distance, m')
    args = parser.parse_args()
    try:
        import mujoco
    except ImportError:
        print('mujoco_bench: MuJoCo is not installed, nothing to compare; '
              'install it with: .venv/bin/pip install -r benchmarks/requirements.txt')
        sys.exit(0)

    scenario = load_scenario('paper-crane-cycle', rate=args.rate, duration=args.duration)
    params = config.to_sim_params(scenario.values)
    check_supported(params)
    trajectory(scenario.values, scenario.inputs, round(0.1 * 1e9))  # compile before timing
    ref = reference(scenario)
    ref_pos = ref.positions
    track = make_track(params, scenario, ref)
    bench = Bench(mujoco, params, track)
    bench.run(CONFIGS[0], 1)  # compile tip_track
    dur = args.duration
    repeat = args.repeat

    def timed(cfg: Config) -> Callable[[int], MjRun]:
        return lambda n: best_of(repeat, lambda: bench.run(cfg, n), lambda r: r.wall)

    print(f'paper-crane-cycle, {dur:g} s at {args.rate:g} Hz; reference: the core with DOP853 rtol 1e-12 '
          f'({ref.wall:.1f} s wall); MuJoCo {mujoco.__version__}')
    print(f'every wall time is the best of {repeat} runs (a shared machine: timings are noisy); '
          f'target: centre of mass within {args.target:g} m of the reference, largest over the run')
    print()
    errs = [max_distance(bench.run(CONFIGS[0], n, dalembert=False).positions, ref_pos) for n in (1, 10)]
    print(f"check: without the d'Alembert force -m a_tip the mocap model converges elsewhere: "
          f'max CoM err {errs[0]:.3g} m at h = {bench.dt * 1e3:g} ms, {errs[1]:.3g} m at h = {bench.dt * 1e2:g} ms')

    hits: list[tuple[Config, Row]] = []
    for cfg in CONFIGS:
        print()
        print(f'MuJoCo {cfg.label}' + (' (written from mjcb_passive)' if cfg.stagewise else ' (xfrc_applied)'))
        print(f'{"steps/tick":>10} {"h ms":>8} {"wall s":>8} {"x real time":>12} {"max CoM err m":>14} {"order":>6}')
        rows = sweep(timed(cfg), ref_pos, args.target)
        prev: Row | None = None
        for row in rows:
            order = ''
            if prev is not None and row.error > 0.0 and prev.error > 0.0:
                order = f'{math.log(prev.error / row.error) / math.log(row.n / prev.n):6.2f}'
            print(f'{row.n:10d} {bench.dt / row.n * 1e3:8.4g} {row.run.wall:8.3f} {dur / row.run.wall:12.1f} '
                  f'{row.error:14.3e} {order:>6}')
            prev = row
        hit = first_hit(rows, args.target)
        if hit is None:
            print(f'  (not within {args.target:g} m at {SWEEP[-1]} steps per tick)')
        else:
            hits.append((cfg, hit))

    print()
    print(f"the core (core_bench's settings), best of {repeat}")
    print(f'{"rtol":>8} {"atol":>8} {"wall s":>8} {"x real time":>12} {"max CoM err m":>14}')
    core: list[tuple[float, Run, float]] = []
    for rtol, atol in TOLERANCES:
        values = dict(scenario.values, **{'integrator.rtol': rtol, 'integrator.atol': atol})
        result = best_of(repeat, lambda v=values: trajectory(v, scenario.inputs, scenario.duration_ns),
                         lambda r: r.wall)
        err = max_distance(result.positions, ref_pos)
        core.append((rtol, result, err))
        print(f'{rtol:8.0e} {atol:8.0e} {result.wall:8.3f} {dur / result.wall:12.1f} {err:14.3e}')
    within = [c for c in core if c[2] <= args.target]
    if not within:
        print(f'the core is not within {args.target:g} m at any setting')
        return
    rtol, best, best_err = min(within, key=lambda c: c[1].wall)
    values = dict(scenario.values, **{'integrator.rtol': rtol, 'integrator.atol': dict(TOLERANCES)[rtol]})
    blocks = best_of(repeat, lambda: batched_trajectory(values, scenario.inputs, scenario.duration_ns),
                     lambda r: r.wall)

    print()
    print(f"at {args.target:g} m: the largest MuJoCo step within it against the core's fastest setting "
          f'within it (best of {repeat})')
    print(f'{"":37} {"step":>10} {"wall s":>8} {"x real time":>12} {"max CoM err m":>14} '
          f'{"wall / core":>12} {"mj_step alone s":>16} {"alone / core":>13}')
    print(f'{"core DOPRI5, rtol " + format(rtol, ".0e"):37} {"tick":>10} {best.wall:8.3f} '
          f'{dur / best.wall:12.1f} {best_err:14.3e} {1.0:12.2f}')
    print(f'{"core DOPRI5 in compiled blocks":37} {"tick":>10} {blocks.wall:8.3f} '
          f'{dur / blocks.wall:12.1f} {max_distance(blocks.positions, ref_pos):14.3e} {blocks.wall / best.wall:12.2f}')
    for cfg, row in hits:
        alone = min(bench.bare(cfg.integrator, row.n, row.run.steps) for _ in range(repeat))
        step = f'{bench.dt / row.n * 1e3:.4g} ms'
        print(f'{"MuJoCo " + cfg.label:37} {step:>10} {row.run.wall:8.3f} {dur / row.run.wall:12.1f} '
              f'{row.error:14.3e} {row.run.wall / best.wall:12.2f} {alone:16.3f} {alone / best.wall:13.2f}')


if __name__ == '__main__':
    main()
