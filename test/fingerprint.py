"""The numbers the product gives, as SHA-256 digests: bags, validate reports, a sweep table and the core's paths.

test_fingerprints.py holds the code to the digests in test/data/fingerprints.json, so that a change
of structure (a new kernel, a new encoder, a moved module) keeps every byte. After an intended change
of the numbers, write them again and say why in the commit:

    .venv/bin/python -m test.fingerprint --write
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import math
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STORE = ROOT / 'test' / 'data' / 'fingerprints.json'
SWEEP_SPEC = """\
name: fingerprint
seed: 7
runs: 2
warmup: 2.0
duration: 6.0
base:
  scenario: paper-crane-cycle
  set:
    aero.relative_velocity: true
cycle: [{joint: slew, start: 0.5, end: 3.0, speed: 0.2}, {joint: winch, start: 2.0, end: 4.0, speed: -0.1}]
metrics:
  sample_rate_hz: 20.0
parameters:
  wind.mean: {uniform: [4.0, 12.0]}
  wind.turbulence: {choice: [A, B]}
  gust.amplitude: {uniform: [0.0, 6.0]}
  gust.start: {uniform: [0.0, 4.0]}
  rope.length: {grid: [3.0, 6.0]}
"""


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _cli(argv: list[str], *, tmp: Path) -> tuple[int, str]:
    """Run crane-wind-sim in this process; return its exit code and stdout, tmp and the checkout's path replaced."""
    from crane_wind_sim.app import cli

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        code = cli.main(argv)
    return code, out.getvalue().replace(str(tmp), '<tmp>').replace(str(ROOT), '<root>')


SIMULATIONS: dict[str, list[str]] = {
    'crane_cycle': ['--scenario', 'paper-crane-cycle'],
    'wind_tunnel': ['--scenario', 'paper-wind-tunnel'],
    'crane_cycle_markers_elastic': ['--scenario', 'paper-crane-cycle', '--markers', '--output-rate', '50',
                                    '-p', 'rope.model:=elastic', '--duration', '12'],
    'gusts_tip_anemometer': ['--scenario', 'paper-crane-cycle', '--wind', 'eog:mean=10,gust=6,start=2',
                             '-p', 'wind.profile:=power_law', '-p', 'wind.anemometer_mount:=boom_tip',
                             '-p', 'aero.relative_velocity:=true', '--duration', '15'],
    'kaimal_stale': ['--scenario', 'paper-crane-cycle', '--wind', 'kaimal:mean=12,class=A,seed=3,components=3',
                     '-p', 'commands.timeout:=0.3', '-p', 'wind.timeout:=0.2', '-p', 'wind.stale_policy:=zero',
                     '--duration', '12'],
}


def simulations(tmp: Path) -> dict[str, str]:
    """Digests of simulate's bags and of validate's reports of them and of the golden bags."""
    from crane_wind_sim.resources import share_path

    out: dict[str, str] = {}
    for name, args in SIMULATIONS.items():
        bag = tmp / name
        code, _ = _cli(['simulate', *args, '--out', str(bag), '--quiet'], tmp=tmp)
        assert code == 0, (name, code)
        for f in sorted(bag.glob('*.mcap')):
            out[f'simulate/{name}'] = _sha(f.read_bytes())
        code, report = _cli(['validate', str(bag), '--no-plots'], tmp=tmp)
        out[f'validate/{name}'] = _sha(f'{code}\n{report}'.encode())
    for golden in ('paper_crane_cycle_golden', 'paper_wind_tunnel_golden'):
        bag = share_path('bags', golden)
        for base in ('auto', 'log', 'bag-start'):
            code, report = _cli(['validate', str(bag), '--no-plots', '--time-base', base], tmp=tmp)
            out[f'validate/{golden}/{base}'] = _sha(f'{code}\n{report}'.replace(str(bag), '<bag>').encode())
    code, report = _cli(['validate', str(tmp / 'crane_cycle'), '--no-plots',
                         '--against', str(share_path('bags', 'paper_crane_cycle_golden'))], tmp=tmp)
    out['validate/against'] = _sha(f'{code}\n{report}'.encode())
    return out


def sweep(tmp: Path) -> dict[str, str]:
    """The digest of a small sweep's table."""
    spec = tmp / 'sweep.yaml'
    spec.write_text(SWEEP_SPEC)
    code, _ = _cli(['sweep', str(spec), '--out', str(tmp / 'sweep'), '--workers', '1', '--no-plots', '--quiet'],
                   tmp=tmp)
    assert code == 0, code
    return {'sweep/results.csv': _sha((tmp / 'sweep' / 'results.csv').read_bytes())}


def _script(sim, k: int) -> None:
    """Tick k's inputs: every command kind, stale gaps, wind changes."""
    if k == 0:
        sim.set_wind((6.0, 1.0, 0.0))
        sim.command_velocity('slew', 0.2)
        sim.command_velocity('telescope', 0.3)
    if k == 40:
        sim.command_position('luff', 0.9)
        sim.command_velocity('winch', -0.2)
    if k == 90:
        sim.set_wind_speed(14.0)
        sim.command_position('slew', -0.4)
    if 120 <= k < 200 and k % 7 == 0:
        sim.command_velocity('telescope', -0.5 + 0.01 * k)
        sim.set_wind((8.0 + math.sin(k), -2.0, 0.5))
    if k == 230:
        sim.command_velocity('winch', 0.3)


def _params(**changes: object):
    from crane_wind_sim import config
    from crane_wind_sim.resources import share_path

    values = config.resolve([share_path('msg_config', 'paper_crane.yaml')])
    values.update({'commands.timeout': 0.4, 'wind.timeout': 0.5, 'wind.stale_policy': 'zero',
                   'aero.relative_velocity': True, **changes})
    return config.to_sim_params(values)


OLD_ROW = ('position', 'orientation', 'velocity', 'angular_velocity', 'bryant_angles', 'tension', 'rope_force', 'hook',
           'boom_tip', 'wind', 'wind_force', 'effective_area', 'joint_positions', 'joint_velocities',
           'constraint_error', 'slack', 'body_velocity')
"""The fields of a snapshot row in the order the digests were first taken in (46 floats)."""


def _old_rows(rows: np.ndarray) -> bytes:
    from crane_wind_sim.core.snapshot import records

    rec = records(np.atleast_2d(rows))
    return np.column_stack([rec[f].reshape(rec.shape[0], -1) for f in OLD_ROW]).tobytes()


def core(_: Path) -> dict[str, str]:
    """Digests of the core's paths: step(), tick by tick, in blocks, the batch, the env, linearize."""
    from crane_wind_sim.core.batch import Batch
    from crane_wind_sim.core.simulation import Simulation
    from crane_wind_sim.design.linear import linearize
    from crane_wind_sim.messages import cdr, interface

    out: dict[str, str] = {}
    n = 300
    for label, changes in (('default', {}), ('elastic', {'rope.model': 'elastic'}),
                           ('tip', {'wind.profile': 'power_law', 'wind.anemometer_mount': 'boom_tip'})):
        params = _params(**changes)
        sim = Simulation(params)
        snaps = []
        for k in range(n):
            _script(sim, k)
            snaps.append(sim.step())
        out[f'core/{label}/step'] = _sha(repr(snaps).encode())
        out[f'core/{label}/applied'] = _sha(repr(sim.applied()).encode())
        encoder = cdr.OutputEncoder()
        out[f'core/{label}/encode'] = _sha(b''.join(encoder.encode(s, key) for s in snaps[::17]
                                                    for key in interface.OUTPUTS))
        sim = Simulation(params)
        rows = []
        for k in range(n):
            _script(sim, k)
            rows.append(sim.advance().rows[0])
        out[f'core/{label}/advance_row'] = _sha(_old_rows(np.array(rows)))
        packer = encoder.row_packer(list(interface.OUTPUTS))
        out[f'core/{label}/row_packer'] = _sha(b''.join(bytes(b) for k in range(0, n, 13)
                                                        for b in packer.pack(k * 1000, rows[k])))
        sim = Simulation(params)
        batch = sim.advance(n, lambda k, s=sim: _script(s, k))
        from crane_wind_sim.core.snapshot import records

        out[f'core/{label}/advance_many'] = _sha(_old_rows(batch.rows) + np.ascontiguousarray(
            records(batch.rows)['state']).tobytes())
        out[f'core/{label}/pack_rows'] = _sha(b''.join(
            encoder.pack_rows(key, batch.times_ns(), batch.rows).tobytes() for key in interface.OUTPUTS))
    params = _params()
    batch = Batch(params, 3)
    rng = np.random.default_rng(5)
    obs = []
    for _k in range(40):
        batch.advance_ticks(rng.uniform(-0.2, 0.2, (3, 4)), rng.uniform(0.0, 10.0, (3, 5, 3)))
        obs.append(batch.observe())
    out['core/batch'] = _sha(np.asarray(obs).tobytes())
    lin = linearize(params)
    out['core/linearize'] = _sha(repr(lin).encode())
    return out


def env(_: Path) -> dict[str, str]:
    """The digest of a Gymnasium episode's observations and rewards."""
    from crane_wind_sim.design.envs.crane_wind import CraneWindEnv

    e = CraneWindEnv()
    obs, info = e.reset(seed=3)
    rng = np.random.default_rng(1)
    parts = [obs.tobytes()]
    for _k in range(60):
        obs, reward, done, truncated, info = e.step(rng.uniform(-1.0, 1.0, e.action_space.shape))
        parts.append(obs.tobytes() + repr((reward, done, truncated)).encode())
        if done or truncated:
            break
    return {'env/episode': _sha(b''.join(parts))}


JOBS: dict[str, Callable[[Path], dict[str, str]]] = {'simulations': simulations, 'sweep': sweep, 'core': core,
                                                     'env': env}


def fingerprints(jobs: list[str] | None = None) -> dict[str, str]:
    """Return the digests of the given jobs (all by default)."""
    out: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in jobs or list(JOBS):
            out.update(JOBS[name](Path(tmp)))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--write', action='store_true', help=f'store the digests in {STORE}')
    args = parser.parse_args()
    got = fingerprints()
    if args.write:
        STORE.parent.mkdir(exist_ok=True)
        STORE.write_text(json.dumps(got, indent=1, sort_keys=True) + '\n')
        print(f'{len(got)} digests written to {STORE}')
        return 0
    want = json.loads(STORE.read_text())
    bad = sorted(k for k in set(want) | set(got) if want.get(k) != got.get(k))
    for k in bad:
        print(f'differs: {k}')
    print(f'{len(got) - len(bad)} of {len(got)} digests as stored')
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
