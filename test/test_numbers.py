"""Every number from outside is checked: NaN, infinities, 1e300 and 1e-300 give one line, never a traceback."""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from crane_wind_sim import config
from crane_wind_sim.app import cli
from crane_wind_sim.core.checks import NumberError, number
from crane_wind_sim.errors import CraneSimError, ParameterError
from crane_wind_sim.sweep import load_spec

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / 'bags' / 'paper_crane_cycle_inputs'
SPEC = ROOT / 'examples' / 'sweep_crane_cycle.yaml'
BAD = ('nan', 'inf', '-inf', '1e300', '-1e300')
"""Refused by every numeric option and every double parameter."""
TINY = ('1e-300', '-1e-300')
"""Refused where they would break something (a rate, a duration), elsewhere taken as the number."""
POSITIONALS = {'play': [str(BAG)], 'plot': [str(BAG)], 'validate': [str(BAG)], 'sweep': [str(SPEC)]}


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = cli._parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _numeric_options() -> list[tuple[str, str]]:
    out = []
    for name, parser in sorted(_subcommands().items()):
        for action in parser._actions:
            if action.option_strings and hasattr(action.type, 'bounds'):
                out.append((name, action.option_strings[-1]))
    return out


OPTIONS = _numeric_options()


def _parse(command: str, option: str, text: str, capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str]]:
    """Parse `command POSITIONALS option=text`; return (exit code, 0 if parsed, and stderr's lines)."""
    parser = cli._parser()
    try:
        parser.parse_args([command, *POSITIONALS.get(command, []), f'{option}={text}'])
    except SystemExit as exc:
        return int(exc.code or 0), capsys.readouterr().err.strip().splitlines()
    return 0, capsys.readouterr().err.strip().splitlines()


def test_every_numeric_option_is_checked() -> None:
    """No option of any subcommand reads a bare float or int: each goes through core.checks.number()."""
    bare = [(name, a.option_strings[-1]) for name, p in _subcommands().items() for a in p._actions
            if a.type in (float, int)]
    assert bare == []
    assert len(OPTIONS) >= 14  # simulate, demo, record, play, validate and sweep have numeric options
    assert ('record', '--flush-interval') in OPTIONS
    assert ('play', '--start-offset') in OPTIONS


@pytest.mark.parametrize(('command', 'option'), OPTIONS)
@pytest.mark.parametrize('text', BAD)
def test_numeric_options_refuse_non_finite_and_huge(command: str, option: str, text: str,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """NaN, +-inf and +-1e300 end the command with exit 2 and one line that names the option."""
    code, lines = _parse(command, option, text, capsys)
    assert code == 2
    assert len(lines) == 1, lines
    assert lines[0].startswith(f'crane-wind-sim: error: {option} must '), lines[0]


@pytest.mark.parametrize(('command', 'option'), OPTIONS)
@pytest.mark.parametrize('text', TINY)
def test_numeric_options_take_or_refuse_tiny_values_on_one_line(command: str, option: str, text: str,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    """+-1e-300 is either the number (a start offset of ~0 s) or one line naming the option."""
    code, lines = _parse(command, option, text, capsys)
    assert code in (0, 2)
    if code == 2:
        assert len(lines) == 1, lines
        assert lines[0].startswith(f'crane-wind-sim: error: {option} must '), lines[0]


@pytest.mark.parametrize(('command', 'option'), [
    ('simulate', '--duration'), ('record', '--flush-interval'), ('record', '--duration'), ('play', '--rate'),
    ('play', '--clock'), ('play', '--playback-duration'), ('demo', '--rate'),
])
def test_rates_and_durations_refuse_1e_minus_300(command: str, option: str, capsys: pytest.CaptureFixture[str]) -> None:
    """A rate or a duration of 1e-300 would overflow a period or never end: refused."""
    code, lines = _parse(command, option, '1e-300', capsys)
    assert code == 2
    assert lines == [lines[0]]
    assert f'{option} must be at least 0.001' in lines[0]


def _main(argv: list[str]) -> tuple[int, list[str]]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as exc:
            code = int(exc.code or 0)
    return code, err.getvalue().strip().splitlines()


@pytest.mark.parametrize(('argv', 'text'), [
    (['record', '--flush-interval', 'inf'], '--flush-interval must be finite, got inf'),
    (['play', str(BAG), '--start-offset', 'nan'], '--start-offset must be finite, got nan'),
    (['simulate', '-p', 'load.mass:=1.0e-300', '--duration', '0.1'],
     "parameter 'load.mass' = 1e-300 is too small: 0 or at least 0.001"),
    (['simulate', '-p', 'rate_hz:=1.0e-300', '--duration', '0.1'],
     "parameter 'rate_hz' = 1e-300 is too small: 0 or at least 0.001"),
])
def test_the_cases_of_the_issue_end_on_one_line(tmp_path: Path, argv: list[str], text: str) -> None:
    """The numbers a new user tried: exit 2 and one line, no traceback."""
    code, lines = _main([*argv, *(['--out', str(tmp_path / 'out')] if argv[0] == 'simulate' else [])])
    assert code == 2
    assert len(lines) == 1, lines
    assert text in lines[0]


def test_a_rate_of_1e_minus_300_in_a_parameter_file_is_refused_by_the_node(tmp_path: Path) -> None:
    """The node refuses rate_hz: 1.0e-300 in a parameter file with exit 2 and one line naming it."""
    path = tmp_path / 'slow.yaml'
    path.write_text('/**/crane_wind_sim:\n  ros__parameters:\n    rate_hz: 1.0e-300\n')
    result = subprocess.run([sys.executable, '-m', 'crane_wind_sim.ros.executable', '--ros-args', '--params-file', str(path)],
                            capture_output=True, text=True, timeout=120, check=False, stdin=subprocess.DEVNULL)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert f"{path}: parameter 'rate_hz' = 1e-300 is too small" in lines[0]


DOUBLES = [s for s in config.PARAMETERS if s.kind in ('double', 'double_array') and not s.name.startswith('anemometers')]


def _value(spec: config.ParamSpec, x: float) -> object:
    return [x] * (len(spec.default) or 3) if spec.kind == 'double_array' else x


@pytest.mark.parametrize('spec', DOUBLES, ids=lambda s: s.name)
@pytest.mark.parametrize('x', [math.nan, math.inf, -math.inf, 1e300, -1e300])
def test_double_parameters_refuse_non_finite_and_huge(spec: config.ParamSpec, x: float) -> None:
    """Parameter files, overrides and runtime sets all pass check_value: it names the parameter."""
    with pytest.raises(ParameterError, match=spec.name.replace('.', r'\.')):
        config.check_value(spec.name, _value(spec, x))


@pytest.mark.parametrize('spec', DOUBLES, ids=lambda s: s.name)
@pytest.mark.parametrize('x', [1e-300, -1e-300])
def test_tiny_parameters_run_offline_or_end_on_one_line(tmp_path: Path, spec: config.ParamSpec, x: float) -> None:
    """+-1e-300 for any double parameter: the offline run succeeds or ends with exit 2 on one line."""
    value = yaml.safe_dump(_value(spec, x), default_flow_style=True).strip()
    argv = ['simulate', '--duration', '0.05', '--quiet', '--out', str(tmp_path / 'out'), '-p', f'{spec.name}:={value}']
    if spec.name.startswith('markers.'):
        argv.append('--markers')
    code, lines = _main(argv)
    assert code in (0, 2), lines
    errors = [line for line in lines if ': error: ' in line]
    if code == 2:
        assert lines == errors and len(errors) == 1, lines
    else:
        assert errors == []


def test_number_names_what_it_refuses() -> None:
    """The one check: finite, in range, not tiny; its message starts with the name."""
    assert number('x', 3, low=0.0, high=5.0) == 3.0
    assert number('n', 7.0, low=1, high=10, integer=True) == 7
    assert number('z', 0.0, low=0.0, high=1.0, smallest=1e-3) == 0.0
    for value, text in ((math.nan, 'x must be finite, got nan'), (True, 'x must be a number, got True'),
                        (6.0, 'x must be in (0, 5], got 6.0'), (0.0, 'x must be in (0, 5], got 0.0'),
                        (1e-9, 'x must be at least 0.001, got 1e-09')):
        with pytest.raises(NumberError, match=text.replace('(', r'\(').replace(')', r'\)').replace('[', r'\[')):
            number('x', value, low=0.0, high=5.0, low_open=True, smallest=1e-3)
    with pytest.raises(NumberError, match=r'must be in \[-1e9, 1e9\], got 1e\+300'):
        number('y', 1e300)
    with pytest.raises(NumberError, match=r'y must be 0 or at least 0\.001 in magnitude, got -1e-300'):
        number('y', -1e-300, smallest=1e-3)
    with pytest.raises(NumberError, match=r'w must be in \(0, 1e4\] Hz, got 0\.0'):
        number('w', 0.0, low=0.0, high=1.0e4, low_open=True, unit=' Hz')
    assert issubclass(NumberError, CraneSimError)


@pytest.mark.parametrize(('path', 'value', 'text'), [
    (('duration',), math.inf, 'duration: must be finite, got inf'),
    (('warmup',), 1e300, r'warmup: must be in \[0, 1e7\], got 1e\+300'),
])
def test_sweep_spec_numbers_are_checked(tmp_path: Path, path: tuple[str, ...], value: float, text: str) -> None:
    """A sweep spec's numbers pass the same check: a one-line SpecError naming the key."""
    doc = yaml.safe_load(SPEC.read_text())
    doc[path[0]] = value
    spec = tmp_path / 'spec.yaml'
    spec.write_text(yaml.safe_dump(doc))
    with pytest.raises(CraneSimError, match=text):
        load_spec(spec)


@pytest.mark.parametrize('name', ['rate_hz', 'real_time_factor', 'diagnostics_rate_hz', 'markers.rate_hz', 'load.mass',
                                  'integrator.atol', 'integrator.rtol'])
def test_rates_tolerances_and_the_mass_refuse_1e_minus_300(name: str) -> None:
    """Parameter files, overrides and the node's runtime sets refuse a tiny rate, tolerance or mass; 0 passes."""
    with pytest.raises(ParameterError, match=f"parameter '{name}' = 1e-300 is too small: 0 or at least"):
        config.check_value(name, 1e-300)
    assert config.check_value(name, 0.0) == 0.0  # off, as fast as possible; the core refuses a zero rate or mass


@pytest.mark.parametrize(('spec', 'text'), [
    ('eog:mean=nan,gust=1', "mean='nan': must be finite, got nan"),
    ('eog:mean=-inf,gust=1', "mean='-inf': must be finite, got -inf"),
    ('eog:mean=10,gust=6,start=1e300', r"start='1e300': must be in \[-1e9, 1e9\], got 1e\+300"),
    ('constant:speed=1,rate=1e-300', r'rate must be at least 0\.001 Hz, got 1e-300'),
])
def test_wind_spec_numbers_are_checked(tmp_path: Path, spec: str, text: str) -> None:
    """--wind SPEC's numbers pass the same check: exit 2, one line naming the key."""
    code, lines = _main(['simulate', '--duration', '0.1', '--quiet', '--out', str(tmp_path / 'out'), '--wind', spec])
    assert code == 2
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"crane-wind-sim: error: wind spec '{spec}': ")
    assert re.search(text, lines[0]), lines[0]


@pytest.mark.parametrize(('module', 'override', 'text'), [
    ('cycle_publisher', 'rate_hz:=1.0e-300', 'rate_hz must be at least 0.001 Hz, got 1e-300'),
    ('cycle_publisher', 'start_time:=1.0e300', 'start_time must be in [-1e12, 1e12] s, got 1e+300'),
    ('anti_sway', 'rate_hz:=1.0e-300', 'rate_hz must be 0 or at least 0.001, got 1e-300'),
    ('anti_sway', 'damping_ratio:=.nan', 'damping_ratio must be finite, got nan'),
    ('wind_publisher', 'source:=constant:speed=1,rate=1e-300', 'rate must be at least 0.001 Hz, got 1e-300'),
])
def test_the_small_executables_check_their_numbers(module: str, override: str, text: str) -> None:
    """The cycle publisher, the anti-sway controller and the wind publisher: exit 2 and one line."""
    result = subprocess.run([sys.executable, '-m', f'crane_wind_sim.ros.{module}', '--ros-args', '-p', override],
                            capture_output=True, text=True, timeout=120, check=False, stdin=subprocess.DEVNULL)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert lines[-1].startswith(f'{module}: error: '), result.stderr
    assert text in lines[-1]
