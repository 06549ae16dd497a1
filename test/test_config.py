"""Tests of parameter files, overrides and their mapping onto the core's parameters."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from crane_wind_sim import config
from crane_wind_sim.core import ParameterError

ROOT = Path(__file__).resolve().parent.parent


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / 'params.yaml'
    path.write_text(text)
    return path


def test_shipped_files_are_valid() -> None:
    """Every parameter file of the node in msg_config/ loads and maps onto valid parameters (the other
    file there, ros2_controllers.yaml, is the controller manager's: test_ros2_control_files.py)."""
    files = sorted(p for p in (ROOT / 'msg_config').glob('*.yaml') if p.name != 'ros2_controllers.yaml')
    assert len(files) >= 2
    for path in files:
        params = config.to_sim_params(config.resolve([path]))
        assert params.integrator.rate_hz > 0


def test_paper_crane_file_is_table_2() -> None:
    """paper_crane.yaml holds the paper's crane (Table 2)."""
    p = config.to_sim_params(config.resolve([ROOT / 'msg_config' / 'paper_crane.yaml']))
    assert (p.load.mass, p.rope.length, p.load.drag_coefficient) == (1200.0, 3.0, 1.05)
    assert (p.crane.pivot_radius, p.crane.pivot_height, p.crane.initial_telescope) == (1.25, 1.55, 8.0)
    assert math.degrees(p.crane.initial_slew) == pytest.approx(90.0)
    assert math.degrees(p.crane.initial_luff) == pytest.approx(20.0)


def test_nested_and_dotted_keys_and_overrides(tmp_path: Path) -> None:
    """Nested and dotted keys mean the same; later files and -p overrides win."""
    path = _write(tmp_path, '/**/crane_wind_sim:\n  ros__parameters:\n    load:\n      mass: 50.0\n    rope.length: 2.5\n')
    values = config.resolve([path], ['load.mass:=60.0', 'aero.relative_velocity:=true'])
    p = config.to_sim_params(values)
    assert (p.load.mass, p.rope.length, p.aero.relative_velocity) == (60.0, 2.5, True)


def test_exponent_floats_are_doubles(tmp_path: Path) -> None:
    """5.0e7 is a double, as the ROS 2 parameter parser reads it."""
    path = _write(tmp_path, 'crane_wind_sim:\n  ros__parameters:\n    rope:\n      stiffness: 5.0e7\n')
    assert config.read_param_file(path) == {'rope.stiffness': 5.0e7}


@pytest.mark.parametrize(
    ('text', 'match'),
    [
        ('/**/crane_wind_sim:\n  ros__parameters:\n    load:\n      masss: 5.0\n', r"unknown parameter 'load\.masss'"),
        ('/**/crane_wind_sim:\n  ros__parameters:\n    load:\n      mass: 5\n',
         r"'load\.mass' must be a double, got integer 5 \(write it with a decimal point\)"),
        ('/**/crane_wind_sim:\n  ros__parameters:\n    rope:\n      model: chain\n', r"must be one of rigid, elastic, got 'chain'"),
        ('/**/crane_wind_sim:\n  ros__parameters:\n    rate_hz: .nan\n', r"'rate_hz' must not be NaN"),
        ('other_node:\n  ros__parameters:\n    x: 1\n', r"no section for node 'crane_wind_sim'"),
        ('/**/crane_wind_sim:\n  params: {}\n', r'has no ros__parameters mapping'),
        ('[1, 2', r'not valid YAML'),
        ('- 1\n- 2\n', r'not a ROS 2 parameter file'),
    ],
)
def test_bad_files_refused(tmp_path: Path, text: str, match: str) -> None:
    """Bad parameter files are refused with the file and the problem named."""
    path = _write(tmp_path, text)
    with pytest.raises(ParameterError, match=match) as info:
        config.resolve([path])
    assert str(path) in str(info.value)


def test_missing_file_refused(tmp_path: Path) -> None:
    """A missing parameter file is refused naming it."""
    with pytest.raises(ParameterError, match=r'nope\.yaml: cannot read parameter file'):
        config.resolve([tmp_path / 'nope.yaml'])


@pytest.mark.parametrize(
    ('override', 'match'),
    [
        ('load.mass=5.0', r'not of the form name:=value'),
        ('load.mass:=-5.0', r"'load\.mass' = -5\.0 is outside"),
        ('joints.luff.min:=2.0', r'joints\.luff\.min = 2\.0 is greater than joints\.luff\.max = 1\.4'),
        ('load.hook_offset:=[0.0, 0.0, 2.0]', r'load\.hook_offset\[2\] = 2\.0 m lies outside the box'),
        ('bogus:=1', r"unknown parameter 'bogus'"),
    ],
)
def test_bad_overrides_refused(override: str, match: str) -> None:
    """Bad overrides are refused naming the parameter and value."""
    with pytest.raises(ParameterError, match=match):
        config.to_sim_params(config.resolve([], [override]))


def test_dump_round_trip(tmp_path: Path) -> None:
    """A dumped parameter file reads back to the same values."""
    values = config.resolve([], ['load.mass:=42.0', 'wind.profile:=power_law'])
    path = _write(tmp_path, config.dump_param_file(values))
    assert config.resolve([path]) == values


def test_every_spec_has_a_description_and_default() -> None:
    """Every parameter has a type, a default of that type and a description."""
    for spec in config.PARAMETERS:
        assert spec.description
        assert config.check_value(spec.name, spec.default) == spec.default


def test_dump_writes_arrays_as_their_type_says(tmp_path: Path) -> None:
    """An array given as a tuple is written as a list (the schema's kind), and reads back."""
    values = config.defaults()
    values['load.size'] = (1.0, 2.0, 3.0)
    path = _write(tmp_path, config.dump_param_file(values))
    assert config.resolve([path])['load.size'] == [1.0, 2.0, 3.0]
