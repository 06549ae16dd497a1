"""Tests of the FMU: built by `crane-wind-sim fmu`, validated and simulated by fmpy against `simulate`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import BagWriter, read_messages
from crane_wind_sim.control.cycle import cycle_velocities
from crane_wind_sim.core import JOINT_NAMES
from crane_wind_sim.design.fmu.slave import INPUTS, OUTPUTS
from crane_wind_sim.messages.interface import INPUTS as TOPICS
from crane_wind_sim.messages.interface import TYPESTORE, resolve
from crane_wind_sim.scenarios.builtin import SCENARIOS, crane_cycle_commands
from crane_wind_sim.scenarios.wind_spec import held_wind, parse_wind_spec

CRANE = str(SCENARIOS['paper-crane-cycle'].param_path())
STEP = 0.05


@pytest.fixture(scope='module')
def crane_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper's crane as an FMU, built by the CLI."""
    out = tmp_path_factory.mktemp('fmu') / 'crane.fmu'
    assert main(['fmu', str(out), '--params', CRANE]) == 0
    return out


def _signals(times: np.ndarray, commands: np.ndarray, wind: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
    sig = np.zeros(times.size, dtype=[('time', float)] + [(n, float) for n in INPUTS])
    sig['time'] = times
    for j, name in enumerate(JOINT_NAMES):
        sig[f'joint_commands.{name}'] = commands[:, j]
    for i, axis in enumerate('xyz'):
        sig[f'wind_velocity.{axis}'] = wind[:, i]
        if base is not None:
            sig[f'base_acceleration.{axis}'] = base[:, i]
    return sig


def test_fmu_passes_fmpys_validation(crane_fmu: Path) -> None:
    """fmpy finds no problem in the FMU; it is FMI 2.0 co-simulation with the documented variables."""
    assert validate_fmu(str(crane_fmu)) == []
    md = read_model_description(str(crane_fmu))
    assert md.fmiVersion == '2.0' and md.coSimulation is not None
    by_causality: dict[str, set[str]] = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, set()).add(v.name)
    assert by_causality['input'] == set(INPUTS)
    assert by_causality['output'] == set(OUTPUTS)
    assert {'load.mass', 'rope.length', 'load.size[3]', 'wind.profile'} <= by_causality['parameter']
    sea_state = {f'base.{m}.{k}' for m in ('heave', 'roll', 'pitch') for k in ('amplitude', 'period', 'phase')}
    assert sea_state | {'base.tilt[1]', 'base.tilt[2]'} <= by_causality['parameter']
    assert float(next(v for v in md.modelVariables if v.name == 'load.mass').start) == 1200.0


def test_fmu_and_simulate_give_the_same_trajectory(crane_fmu: Path, tmp_path: Path) -> None:
    """The paper's cycle under an EOG through the FMU (fmpy) and through `simulate` agree to 1e-9 m, 1e-6 N."""
    duration = 12.0
    spec = 'eog:mean=8,gust=6,start=2'
    bag = tmp_path / 'commands'
    with BagWriter(bag) as writer:
        topic = resolve(TOPICS['joint_commands'].name)
        writer.add_topic(topic, TOPICS['joint_commands'].msgtype)
        for m in crane_cycle_commands(duration):
            writer.write(topic, m.time_ns, m.msg)
    out = tmp_path / 'sim'
    assert main(['simulate', '--params', CRANE, '--inputs', str(bag), '--wind', spec,
                 '--duration', str(duration), '--out', str(out), '--quiet']) == 0
    topics = {'/load/pose': 'geometry_msgs/msg/PoseStamped', '/rope/tension': 'geometry_msgs/msg/WrenchStamped',
              '/joint_states': 'sensor_msgs/msg/JointState'}
    recorded: dict[str, dict[int, object]] = {t: {} for t in topics}
    for m in read_messages(out, topics=topics):
        recorded[m.topic][m.time_ns] = m.msg

    n = round(duration / STEP)
    times = np.arange(n + 1) * STEP
    ticks = np.round(times * 1e9).astype(np.int64)
    commands = np.array([cycle_velocities(t) for t in times])
    wind = held_wind(parse_wind_spec(spec), ticks, duration=duration, wind_direction=0.0)
    result = simulate_fmu(str(crane_fmu), stop_time=duration, step_size=STEP, output_interval=STEP,
                          input=_signals(times, commands, wind), output=list(OUTPUTS))
    assert result.size == n + 1
    position = orientation = tension = joints = 0.0
    for row in result[1:]:
        t_ns = round(row['time'] * 1e9)
        pose = recorded['/load/pose'][t_ns].pose
        p, q = pose.position, pose.orientation
        position = max(position, math.dist((p.x, p.y, p.z), [row[f'load.position.{a}'] for a in 'xyz']))
        orientation = max(orientation, *(abs(a - row[f'load.orientation.{k}']) for a, k in zip((q.w, q.x, q.y, q.z), 'wxyz')))
        f = recorded['/rope/tension'][t_ns].wrench.force
        tension = max(tension, abs(math.hypot(f.x, f.y, f.z) - row['rope.tension']))
        js = recorded['/joint_states'][t_ns]
        joints = max(joints, *(abs(js.position[js.name.index(j)] - row[f'joint_states.{j}']) for j in JOINT_NAMES))
    assert position <= 1e-9 and orientation <= 1e-12 and joints <= 1e-12
    assert tension <= 1e-6  # of about 12 kN
    # Not a trivial agreement: the load travelled and the tension varied.
    assert math.dist([result[0][f'load.position.{a}'] for a in 'xyz'],
                     [result[-1][f'load.position.{a}'] for a in 'xyz']) > 5.0
    assert np.ptp(result['rope.tension']) > 100.0


def test_fmu_on_a_moving_base_gives_simulates_trajectory(crane_fmu: Path, tmp_path: Path) -> None:
    """A constant base acceleration (FMU inputs) on a heaving base (FMU parameters) gives simulate's trajectory.

    `simulate` takes the same acceleration from a base/acceleration bag (one message at t = 0, held)
    and the sea state from -p: the load's centre of mass agrees to 1e-9 m at every step (the same
    code: in fact exactly), and the base really moved it.
    """
    duration, accel = 6.0, (0.4, -0.15, 0.05)
    sea = {'base.heave.amplitude': 0.3, 'base.heave.period': 4.0}
    topic = resolve(TOPICS['base_acceleration'].name)
    bag = tmp_path / 'base'
    T = TYPESTORE.types
    v3 = T['geometry_msgs/msg/Vector3']
    msg = T['geometry_msgs/msg/AccelStamped'](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id='world'),
        accel=T['geometry_msgs/msg/Accel'](linear=v3(x=accel[0], y=accel[1], z=accel[2]),
                                           angular=v3(x=0.0, y=0.0, z=0.0)))
    with BagWriter(bag) as writer:
        writer.add_topic(topic, TOPICS['base_acceleration'].msgtype)
        writer.write(topic, 0, msg)
    out = tmp_path / 'sim'
    overrides = [a for k, v in sea.items() for a in ('-p', f'{k}:={v!r}')]
    assert main(['simulate', '--params', CRANE, '--inputs', str(bag), *overrides, '--duration', str(duration),
                 '--out', str(out), '--quiet']) == 0
    recorded = {m.time_ns: m.msg.pose.position
                for m in read_messages(out, topics={'/load/pose': 'geometry_msgs/msg/PoseStamped'})}

    n = round(duration / STEP)
    times = np.arange(n + 1) * STEP
    result = simulate_fmu(str(crane_fmu), stop_time=duration, step_size=STEP, output_interval=STEP,
                          start_values=sea, output=list(OUTPUTS),
                          input=_signals(times, np.zeros((n + 1, 4)), np.zeros((n + 1, 3)),
                                         np.tile(accel, (n + 1, 1))))
    assert result.size == n + 1
    worst = 0.0
    for row in result[1:]:
        p = recorded[round(row['time'] * 1e9)]
        worst = max(worst, math.dist((p.x, p.y, p.z), [row[f'load.position.{a}'] for a in 'xyz']))
    assert worst <= 1e-9
    travel = [result[-1][f'load.position.{a}'] - result[0][f'load.position.{a}'] for a in 'xyz']
    # The base went 0.5 a t^2 (7.2 m along x at 0.4 m/s^2 over 6 s); the load followed it.
    assert abs(travel[0] - 0.5 * accel[0] * duration**2) < 1.0


def test_fmu_parameters_override_the_baked_ones(crane_fmu: Path) -> None:
    """A start value for an FMU parameter replaces the baked one: a lighter load on a longer rope hangs at m g."""
    result = simulate_fmu(str(crane_fmu), stop_time=1.0, step_size=0.1, output=list(OUTPUTS),
                          start_values={'load.mass': 1000.0, 'rope.length': 5.0})
    assert result['joint_states.winch'][-1] == 5.0
    np.testing.assert_allclose(result['rope.tension'], 1000.0 * 9.81, rtol=1e-9)


def test_a_step_of_no_whole_ticks_is_refused(crane_fmu: Path) -> None:
    """A communication step that is not a whole number of 10 ms ticks is refused with an error naming it."""
    messages = []

    def log(env: object, name: bytes, status: int, category: bytes, message: bytes) -> None:
        messages.append((status, message.decode()))

    result = simulate_fmu(str(crane_fmu), stop_time=0.1, output_interval=0.015, output=list(OUTPUTS),
                          logger=log, debug_logging=True)
    assert result['time'][-1] == 0.0  # no step was taken
    assert (3, 'step from 0.0 s by 0.015 s is not whole ticks of 0.01 s from the sim time 0.0 s') in messages


@pytest.mark.parametrize(('args', 'message'), [
    (['out.txt'], 'must end in .fmu'),
    (['x.fmu', '-p', 'load.mass:=-1.0'], 'load.mass'),
])
def test_fmu_command_refuses_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str],
                                       message: str) -> None:
    """A bad output name or parameter ends with one line naming it and exit 2."""
    args = [str(tmp_path / args[0]), *args[1:]]
    assert main(['fmu', *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_fmu_instantiates_again_and_again(crane_fmu: Path) -> None:
    """Many instances in one process (pythonfmu 0.7.0's wrapper lost the model after the first, issue #228)."""
    for k in range(4):
        result = simulate_fmu(str(crane_fmu), stop_time=0.1, step_size=0.1, output=['rope.tension'],
                              start_values={'load.mass': 1000.0 + k})
        assert result['rope.tension'][-1] == pytest.approx((1000.0 + k) * 9.81, rel=1e-9)


def test_a_c_host_gets_what_fmpy_gets(crane_fmu: Path, tmp_path: Path) -> None:
    """A co-simulation host written in C (no Python of its own) runs the FMU to the same outputs as fmpy, to 1e-12.

    The host sets the first seven inputs (the joints and the wind); the base acceleration keeps its start, 0.
    """
    import os
    import shutil
    import subprocess
    import sys
    import sysconfig
    import zipfile

    import fmpy

    gcc = shutil.which('gcc')
    libpython = Path(sysconfig.get_config_var('LIBDIR') or '') / (sysconfig.get_config_var('INSTSONAME') or '')
    if gcc is None or '.so' not in libpython.name or not libpython.is_file():
        pytest.skip(f'needs gcc and a shared libpython (gcc {gcc}, libpython {libpython})')
    host = tmp_path / 'host'
    headers = Path(fmpy.__file__).parent / 'c-code'
    subprocess.run([gcc, '-O1', '-I', str(headers), '-o', str(host), str(Path(__file__).with_name('host.c')), '-ldl'],
                   check=True)
    unzipped = tmp_path / 'fmu'
    with zipfile.ZipFile(crane_fmu) as z:
        z.extractall(unzipped)
    md = read_model_description(str(crane_fmu))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    outputs = ['load.position.x', 'load.position.y', 'load.position.z', 'rope.tension', 'joint_states.slew']
    inputs = (0.2, 0.0, 0.0, 0.0, 6.0, 2.0, 0.0)
    args = [str(host), str(unzipped / 'binaries' / 'linux64' / 'CraneWindSim.so'), (unzipped / 'resources').as_uri(),
            md.guid, '40', '0.05', *(str(refs[n]) for n in INPUTS[:7]), str(len(outputs)),
            *(str(refs[n]) for n in outputs), *(repr(v) for v in inputs)]
    env = dict(os.environ, LD_PRELOAD=str(libpython), PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    done = subprocess.run(args, capture_output=True, text=True, env=env, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    got = [float(line) for line in done.stdout.split()]
    sig = _signals(np.array([0.0, 2.0]), np.array([inputs[:4]] * 2), np.array([inputs[4:]] * 2))
    ref = simulate_fmu(str(crane_fmu), stop_time=2.0, step_size=STEP, output_interval=STEP, input=sig, output=outputs)
    np.testing.assert_allclose(got, [ref[-1][n] for n in outputs], rtol=1e-12, atol=1e-12)
    assert ref[-1]['joint_states.slew'] - ref[0]['joint_states.slew'] > 0.3  # it slewed


def test_fmu_takes_a_hook_block(crane_fmu: Path) -> None:
    """hook.mass and sling.length are FMU parameters: at rest the rope carries the hook block and the load."""
    names = {v.name for v in read_model_description(str(crane_fmu)).modelVariables}
    assert {'hook.mass', 'hook.size', 'sling.length'} <= names
    plain = simulate_fmu(str(crane_fmu), stop_time=1.0, step_size=0.1, output=list(OUTPUTS))
    result = simulate_fmu(str(crane_fmu), stop_time=1.0, step_size=0.1, output=list(OUTPUTS),
                          start_values={'load.mass': 1000.0, 'hook.mass': 80.0, 'sling.length': 1.5})
    np.testing.assert_allclose(result['rope.tension'], 1080.0 * 9.81, rtol=1e-9)
    # The load hangs the sling lower than on the rope alone.
    assert result['load.position.z'][-1] == pytest.approx(plain['load.position.z'][-1] - 1.5, abs=1e-9)
