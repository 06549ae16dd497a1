"""The four ROS executables read their command line as ROS tools do: --help, stray arguments, parameter names."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from crane_wind_sim import config
from crane_wind_sim.core import ParameterError
from crane_wind_sim.ros import anti_sway, cycle_publisher, executable, wind_publisher
from crane_wind_sim.ros.launch import Launched, LaunchTimeout, wait_for

ROOT = Path(__file__).resolve().parents[2]
MAINS: dict[str, Callable[[list[str] | None], int]] = {
    'crane_sim': executable.run_simulator,
    'wind_publisher': wind_publisher.main,
    'cycle_publisher': cycle_publisher.main,
    'anti_sway': anti_sway.main,
}
"""Each console script of setup.py and its entry function."""
USAGES = {
    'crane_sim': executable.simulator_usage,
    'wind_publisher': wind_publisher.usage,
    'cycle_publisher': cycle_publisher.usage,
    'anti_sway': anti_sway.usage,
}


@pytest.fixture
def no_ros(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make rclpy.init fail the test: what is tested must end before ROS starts."""
    def init(*args: object, **kwargs: object) -> None:
        raise AssertionError('rclpy.init was called')

    monkeypatch.setattr(rclpy, 'init', init)


def test_every_console_script_is_tested() -> None:
    """MAINS names the ROS console scripts of setup.py, each with its entry point."""
    text = (ROOT / 'setup.py').read_text(encoding='utf-8')
    for prog, main in MAINS.items():
        assert f"'{prog} = {main.__module__}:{main.__name__}'" in text


@pytest.mark.parametrize('prog', sorted(MAINS))
@pytest.mark.parametrize('flag', ['--help', '-h'])
def test_help_tells_usage_parameters_topics_and_page(
    prog: str, flag: str, capsys: pytest.CaptureFixture[str], no_ros: None,
) -> None:
    """--help or -h prints the usage, every declared parameter with its default, the topics and the page; exit 0."""
    assert MAINS[prog]([prog, flag]) == 0
    out, err = capsys.readouterr()
    assert err == ''
    assert out.startswith(f'usage: {prog} [-h] [--ros-args')
    usage = USAGES[prog]()
    assert usage.parameters
    lines = out.splitlines()
    for spec in usage.parameters:
        line = next((x for x in lines if x.startswith(f'  {spec.name} = ')), None)
        assert line is not None, f'{spec.name} is not in the help'
        assert line.startswith(f'  {spec.name} = {executable._yaml(spec.default)}  ({spec.kind}')
        assert f'      {spec.description}' in lines
    for _, topic, msgtype in usage.topics:
        assert any(topic in x and msgtype.replace('/msg/', '/') in x for x in lines), topic
    assert lines[-1] == f'Reference: {usage.doc} (in the crane_wind_sim sources)'
    assert (ROOT / usage.doc).is_file()


def test_the_simulators_help_is_its_parameter_table() -> None:
    """crane_sim's help lists config.PARAMETERS (what the node declares) and its input and output topics."""
    usage = executable.simulator_usage()
    assert tuple(usage.parameters) == config.PARAMETERS
    named = {t for _, t, _ in usage.topics}
    assert {'wind/speed', 'joint_commands', 'load/pose', '~/markers', '~/applied/wind'} <= named
    assert executable._yaml(1200.0) == '1200.0'
    assert executable._yaml([True, 'a']) == "[true, 'a']"


def test_help_after_the_ros_arguments_is_help(capsys: pytest.CaptureFixture[str], no_ros: None) -> None:
    """--help counts wherever it stands outside --ros-args, e.g. after its closing --."""
    assert anti_sway.main(['anti_sway', '--ros-args', '-p', 'shaper:=zv', '--', '--help']) == 0
    assert capsys.readouterr().out.startswith('usage: anti_sway ')


@pytest.mark.parametrize('prog', sorted(MAINS))
def test_a_stray_argument_exits_2_on_one_line(prog: str, capsys: pytest.CaptureFixture[str], no_ros: None) -> None:
    """An argument outside --ros-args ends the executable with exit 2 and one line, before ROS starts."""
    assert MAINS[prog]([prog, '--speed', '3', '--ros-args', '-p', 'a:=1.0']) == 2
    out, err = capsys.readouterr()
    assert out == ''
    assert err == f'{prog}: error: unexpected argument(s) --speed 3 (ROS parameters go after --ros-args)\n'


@pytest.fixture
def context() -> Context:
    """A context of its own, shut down after the test."""
    ctx = Context()
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _params_file(path: Path, node: str, body: str) -> Path:
    path.write_text(f'/{node}:\n  ros__parameters:\n{body}', encoding='utf-8')
    return path


@pytest.mark.parametrize(
    ('make', 'given', 'name', 'hint'),
    [
        (anti_sway.AntiSwayNode, ['-p', 'shapr:=zv'], 'shapr', " (did you mean 'shaper'?)"),
        (cycle_publisher.CyclePublisher, ['-p', 'speed_scal:=0.5', '-p', 'xyz:=1'], 'speed_scal',
         " (did you mean 'speed_scale'?)"),
        (wind_publisher.WindPublisher, ['-p', 'frame:=map'], 'frame', " (did you mean 'frame_id'?)"),
    ],
)
def test_an_unknown_parameter_is_warned_of_with_the_closest_name(
    make: type, given: list[str], name: str, hint: str, context: Context, capfd: pytest.CaptureFixture[str],
) -> None:
    """A parameter name a small node does not declare is logged as a warning, with difflib's suggestion."""
    rclpy.init(context=context, args=['prog', '--ros-args', *given])
    node = make(context=context)
    try:
        unknown = executable.warn_unknown(node)
    finally:
        node.destroy_node()
    assert name in unknown
    assert 'use_sim_time' not in unknown
    err = capfd.readouterr().err
    assert f'unknown parameter {name!r} ignored{hint}' in err
    if 'xyz' in unknown:
        assert "unknown parameter 'xyz' ignored\n" in err  # nothing close: no suggestion


def test_an_unknown_parameter_in_a_parameter_file_is_warned_of(
    tmp_path: Path, context: Context, capfd: pytest.CaptureFixture[str],
) -> None:
    """Names from a parameter file's section for the node are checked as those of -p are."""
    params = _params_file(tmp_path / 'p.yaml', 'anti_sway', '    swing_gain: 0.5\n    swing_highpass: 5.0\n')
    rclpy.init(context=context, args=['anti_sway', '--ros-args', '--params-file', str(params)])
    node = anti_sway.AntiSwayNode(context=context)
    try:
        assert executable.warn_unknown(node) == ['swing_highpass']
        assert node.controller.params.swing_gain == 0.5
    finally:
        node.destroy_node()
    assert "unknown parameter 'swing_highpass' ignored (did you mean 'swing_highpass_s'?)" in capfd.readouterr().err


def test_the_simulator_names_the_closest_parameter_in_its_error() -> None:
    """crane_sim refuses an unknown name (it does not warn); the error suggests the closest one."""
    with pytest.raises(ParameterError, match=r"unknown parameter 'load\.mas' \(did you mean 'load\.mass'\?\)"):
        config.check_value('load.mas', 1.0)
    with pytest.raises(ParameterError, match=r"unknown parameters 'bogus', 'rate_hzz' \(did you mean 'rate_hz'\?\)$"):
        from crane_wind_sim.ros import parameters

        parameters.start_values({'rate_hzz': 1.0, 'bogus': 1.0})


@pytest.mark.parametrize(('text', 'spelled'), [('nan', '.nan'), ('inf', '.inf'), ('-inf', '-.inf'), ('NaN', '.nan')])
def test_a_non_finite_number_read_as_a_string_is_told_its_yaml_spelling(text: str, spelled: str) -> None:
    """nan, inf, -inf that arrive as strings for a double get the hint of their YAML spelling."""
    with pytest.raises(ParameterError, match=rf"'load\.mass' must be a double, got string '{text}' "
                                             rf'\(YAML spells it {spelled}, but the parameter must be finite\)'):
        config.check_value('load.mass', text)
    assert config.wrong_type('rate_hz', 'double', text) == (
        f"parameter 'rate_hz' must be a double, got string {text!r} (YAML spells it {spelled})")
    assert config.wrong_type('frame_id', 'string', 1.0) == "parameter 'frame_id' must be a string, got double 1.0"


def test_the_simulators_parameter_file_check_hints_at_yaml_spelling(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_ros: None,
) -> None:
    """In a parameter file crane_sim reads `mass: nan` as a string: its one error line tells the spelling."""
    params = _params_file(tmp_path / 'p.yaml', 'crane_wind_sim', '    load:\n      mass: nan\n')
    assert executable.run_simulator(['crane_sim', '--ros-args', '--params-file', str(params)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert err.startswith('crane_sim: error: ')
    assert "'load.mass' must be a double, got string 'nan' (YAML spells it .nan" in err


def test_a_small_node_tells_the_yaml_spelling_of_a_quoted_nan(context: Context) -> None:
    """A string 'nan' for a double parameter of a small node is refused with the spelling hint."""
    rclpy.init(context=context)
    with pytest.raises(ParameterError, match=r"'swing_gain' must be a double, got string 'nan' \(YAML spells it \.nan\)"):
        anti_sway.AntiSwayNode(context=context, parameter_overrides=[Parameter('swing_gain', value='nan')])


def _exit_within(proc: Launched, timeout: float = 0.05) -> None:
    """Wait up to timeout s for proc to exit (a poll of wait_for)."""
    try:
        proc.wait(timeout=timeout)
    except LaunchTimeout:
        pass


def test_the_executable_warns_of_an_unknown_parameter_and_keeps_running(tmp_path: Path) -> None:
    """anti_sway -p shapr:=zv logs the warning with the suggestion, runs on and stops cleanly on SIGINT."""
    proc = Launched([sys.executable, '-m', 'crane_wind_sim.ros.anti_sway', '--ros-args', '-p', 'shapr:=zv'],
                    name='anti_sway', stderr_apart=True)
    try:
        try:
            wait_for(lambda: 'ignored (did you mean' in proc.stderr() or not proc.running, lambda: _exit_within(proc),
                     timeout=30.0, what='the warning')
        except LaunchTimeout as exc:
            raise AssertionError(f'{exc}:\n{proc.stderr()}') from None
        assert proc.running, proc.stderr()
        assert "unknown parameter 'shapr' ignored (did you mean 'shaper'?)" in proc.stderr()
    finally:
        code = proc.stop()
    assert code == 0, proc.stderr()
