"""Faults in parameters: files of the wrong type, unknown keys, missing files; invalid runtime sets.

Beyond test/test_config.py (the file reader), test/ros/test_process.py (bad files at the
installed executable) and test/ros/test_node.py (a first set of runtime rejections).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from rclpy.parameter import Parameter

from crane_wind_sim.app.cli import main

from ..ros.support import run_to_exit, running, step

LOCKSTEP = {'lockstep': True}


def write_params(path: Path, body: str) -> Path:
    """Write a ROS 2 parameter file for the node."""
    path.write_text('/**/crane_wind_sim:\n  ros__parameters:\n' + body, encoding='utf-8')
    return path


FILES = {
    'int_array_for_doubles': ('    load:\n      size: [1, 2, 3]\n',
                              "parameter 'load.size' must be a double_array, got integer_array [1, 2, 3]"),
    'string_for_double': ('    load:\n      mass: heavy\n', "parameter 'load.mass' must be a double, got string 'heavy'"),
    'int_for_bool': ('    lockstep: 1\n', "parameter 'lockstep' must be a bool, got integer 1"),
    'scalar_for_array': ('    load:\n      size: 2.0\n', "parameter 'load.size' must be a double_array, got double 2.0"),
    'unknown_nested_key': ('    rope:\n      lenght: 3.0\n', "unknown parameter 'rope.lenght' (did you mean 'rope.length'?)"),
}


@pytest.mark.parametrize('case', ['missing', 'empty', 'int_array_for_doubles', 'string_for_double', 'int_for_bool'])
def test_node_refuses_a_bad_parameter_file_with_one_line(tmp_path: Path, case: str) -> None:
    """The node's executable: exit 2, one line naming the file and the problem, no traceback."""
    path = tmp_path / 'p.yaml'
    if case == 'missing':
        problem = f'{path}: cannot read parameter file: No such file or directory'
    elif case == 'empty':
        path.write_text('')
        problem = f'{path}: not a ROS 2 parameter file (expected a mapping of node names)'
    else:
        body, text = FILES[case]
        write_params(path, body)
        problem = f'{path}: {text}'
    result = run_to_exit(['--ros-args', '--params-file', str(path)])
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip().splitlines() == [f'crane_sim: error: {problem}']


def test_node_refuses_a_wrong_typed_override_with_one_line() -> None:
    """-p load.mass:=heavy at the node: exit 2, the parameter named."""
    result = run_to_exit(['--ros-args', '-p', 'load.mass:=heavy'])
    assert result.returncode == 2, result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith('crane_sim: error: ')
    assert "'load.mass' must be a double" in line


@pytest.mark.parametrize('case', sorted(FILES))
def test_simulate_refuses_a_bad_parameter_file_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                             case: str) -> None:
    """crane-wind-sim simulate --params: exit 2, one line naming the file and the problem, no bag."""
    body, text = FILES[case]
    path = write_params(tmp_path / 'p.yaml', body)
    out = tmp_path / 'out'
    assert main(['simulate', '--params', str(path), '--duration', '0.1', '--out', str(out), '--quiet']) == 2
    assert capsys.readouterr().err.strip().splitlines() == [f'crane-wind-sim: error: {path}: {text}']
    assert not out.exists()


def test_simulate_refuses_a_missing_file_and_a_wrong_typed_override(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """A missing --params file and -p NAME:=wrong type: exit 2, one line each."""
    nope = tmp_path / 'nope.yaml'
    assert main(['simulate', '--params', str(nope), '--duration', '0.1', '--out', str(tmp_path / 'a')]) == 2
    assert main(['simulate', '--scenario', 'paper-wind-tunnel', '-p', 'rope.length:=long',
                 '--duration', '0.1', '--out', str(tmp_path / 'b')]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f'crane-wind-sim: error: {nope}: cannot read parameter file: No such file or directory',
        "crane-wind-sim: error: parameter 'rope.length' must be a double, got string 'long'",
    ]


# Runtime parameter sets ------------------------------------------------------------------

RUNTIME: list[tuple[str, Any, str]] = [
    ('integrator.rtol', 0.0, 'integrator.rtol must be positive, got 0.0'),
    ('integrator.rtol', 2.0, 'Parameter integrator.rtol out of range Min: 0.0, Max: 1.0, value: 2.0'),
    ('integrator.max_steps_per_tick', 0,
     'Parameter integrator.max_steps_per_tick out of range. Min: 1, Max: 1000000000, value: 0'),
    ('joints.slew.max_velocity', 0.0, 'joints.slew.max_velocity must be positive, got 0.0'),
    ('joints.telescope.min', 10.0,
     'crane.initial.telescope = 8.0 lies outside [joints.telescope.min, joints.telescope.max] = [10.0, 20.0]'),
    ('wind.direction', math.inf, 'wind.direction must be finite, got inf'),
    ('wind.direction', 'north', "Wrong parameter type, expected 'Type.DOUBLE' got 'Type.STRING'"),
    ('wind.timeout', -1.0, 'Parameter wind.timeout out of range Min: 0.0, Max: 1000000.0, value: -1.0'),
    ('load.drag_coefficient', math.nan, 'Parameter load.drag_coefficient out of range Min: 0.0, Max: 10.0, value: nan'),
    ('command_interface', 'torque', "parameter 'command_interface' must be one of velocity, position, got 'torque'"),
    ('rate_hz', 50.0, 'Trying to set a read-only parameter: rate_hz.'),
    ('lockstep', False, 'Trying to set a read-only parameter: lockstep.'),
]


def test_invalid_runtime_sets_are_rejected_with_the_reason_and_change_nothing(ros_domain_id: int) -> None:
    """Each invalid set is refused with its reason; the value in force and the ticks go on unchanged."""
    with running(LOCKSTEP, ros_domain_id) as h:
        node = h.node
        before = {name: node.get_parameter(name).value for name, _, _ in RUNTIME}
        sim_params = node.simulation.params
        for name, value, reason in RUNTIME:
            (result,) = node.set_parameters([Parameter(name, value=value)])
            assert not result.successful, name
            assert result.reason == reason, (name, result.reason)
            (response,) = step(h)
            assert response.success, response.message
        assert {name: node.get_parameter(name).value for name, _, _ in RUNTIME} == before
        assert node.simulation.params == sim_params
        assert node.simulation.time_ns == len(RUNTIME) * 10_000_000


def test_an_atomic_set_with_one_invalid_value_applies_none(ros_domain_id: int) -> None:
    """set_parameters_atomically: one bad value refuses the whole set, naming it; the good one is not taken."""
    with running(LOCKSTEP, ros_domain_id) as h:
        node = h.node
        result = node.set_parameters_atomically([
            Parameter('air.density', value=1.0), Parameter('wind.stale_policy', value='freeze'),
        ])
        assert not result.successful
        assert result.reason == "parameter 'wind.stale_policy' must be one of hold, zero, got 'freeze'"
        step(h)
        assert node.get_parameter('air.density').value == 1.225
        assert node.simulation.params.aero.air_density == 1.225
