"""The parameters as ROS sees them: flat dotted names, types, defaults and parameter files.

One table, PARAMETERS, names every parameter of the node and the offline simulator; the node
declares exactly these, parameter files (`/**/crane_wind_sim: ros__parameters: ...`) and `-p
name:=value` overrides are checked against them, and to_sim_params() maps them onto the core's
dataclasses. Types are strict as in ROS: a double parameter given as 1200 (an integer) is refused.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from .core import safety
from .core.checks import LARGEST
from .core.errors import ParameterError
from .core.params import (
    JOINT_NAMES,
    AeroParams,
    CraneParams,
    InitialParams,
    InputParams,
    IntegratorParams,
    JointLimits,
    LoadParams,
    RopeParams,
    SimParams,
)
from .core.wind import meteorological_to_enu

NODE_NAME = 'crane_wind_sim'

_D = SimParams()
_DL = LoadParams(hook_offset=None)


class ParamSpec(NamedTuple):
    """One parameter: name, ROS type, default, description and constraints."""

    name: str
    kind: str
    """'double', 'integer', 'bool', 'string' or 'double_array'."""
    default: Any
    description: str
    read_only: bool = False
    """Structural: fixed for the node's lifetime."""
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    smallest: float | None = None
    """The smallest magnitude but 0 (a double): a rate of 1e-300 Hz is refused, 0 (off) is not."""


SMALLEST_RATE_HZ = IntegratorParams.SMALLEST_RATE_HZ
"""The lowest non-zero rate of a tick, a timer or a real-time factor, Hz (smaller ones overflow)."""


def _joint_specs() -> list[ParamSpec]:
    specs = []
    unit = {'slew': 'rad', 'telescope': 'm', 'luff': 'rad', 'winch': 'm'}
    for name, lim in zip(JOINT_NAMES, _D.crane.limits):
        u = unit[name]
        specs += [
            ParamSpec(f'joints.{name}.min', 'double', lim.min, f'Lowest {name} position, {u}.'),
            ParamSpec(f'joints.{name}.max', 'double', lim.max, f'Highest {name} position, {u}.'),
            ParamSpec(
                f'joints.{name}.max_velocity', 'double', lim.max_velocity,
                f'{name} speed limit, {u}/s.', low=0.0,
            ),
            ParamSpec(
                f'joints.{name}.max_acceleration', 'double', lim.max_acceleration,
                f'{name} acceleration limit, {u}/s^2 (ramp time = speed / this).', low=0.0,
            ),
            ParamSpec(f'joy.{name}.axis', 'integer', -1,
                      f'The joystick axis (sensor_msgs/Joy on joy) that moves {name}; -1: none.', low=-1, high=1000),
            ParamSpec(f'joy.{name}.scale', 'double', lim.max_velocity,
                      f'{name} velocity at full joystick deflection, {u}/s (negative: reversed).',
                      low=-1.0e6, high=1.0e6),
            ParamSpec(
                f'joints.{name}.command_interface', 'string', 'velocity',
                f"How ros2_control commands {name}: its <ros2_control> command interface, by which "
                f"packed joint_commands arrays are read ('velocity' or 'position').",
                choices=('velocity', 'position'),
            ),
        ]
    return specs


PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('rate_hz', 'double', _D.integrator.rate_hz,
              'Tick rate, Hz: every tick advances 1/rate_hz s of sim time.', True, 0.0, 1.0e6,
              smallest=SMALLEST_RATE_HZ),
    ParamSpec('integrator.rtol', 'double', _D.integrator.rtol,
              'Relative tolerance of the Dormand-Prince 5(4) error control.', low=0.0, high=1.0,
              smallest=IntegratorParams.SMALLEST_TOLERANCE),
    ParamSpec('integrator.atol', 'double', _D.integrator.atol,
              'Absolute tolerance of the Dormand-Prince 5(4) error control.', low=0.0, high=1.0,
              smallest=IntegratorParams.SMALLEST_TOLERANCE),
    ParamSpec('integrator.max_steps_per_tick', 'integer', _D.integrator.max_steps_per_tick,
              'Step budget of one tick.', low=1, high=1e9),
    ParamSpec('gravity', 'double', _D.gravity, 'Gravitational acceleration, m/s^2.', True, 0.0, 100.0),
    ParamSpec('load.mass', 'double', _D.load.mass, 'Load mass, kg.', True, 0.0, 1.0e7,
              smallest=LoadParams.SMALLEST_MASS),
    ParamSpec('load.size', 'double_array', list(_D.load.size),
              'Load box edges [a, b, c] along body x, y, z, m.', True),
    ParamSpec('load.hook_offset', 'double_array', [],
              'Hook point [x, y, z] in the body frame from the centre of mass, m; '
              '[] = top-face centre [0, 0, c/2].', True),
    ParamSpec('load.inertia', 'double_array', [],
              'Principal moments [Jx, Jy, Jz] about the centre of mass, kg m^2; [] = homogeneous box.',
              True),
    ParamSpec('load.drag_coefficient', 'double', _D.load.drag_coefficient,
              'Drag coefficient C_D of the load.', low=0.0, high=10.0),
    ParamSpec('rope.length', 'double', _D.rope.length,
              'Initial paid-out rope length chi(0), m.', True, 0.0, 1.0e4),
    ParamSpec('rope.model', 'string', _D.rope.model,
              "Rope model: 'rigid' (inextensible) or 'elastic' (EA, damping, no compression).",
              True, choices=('rigid', 'elastic')),
    ParamSpec('rope.stiffness', 'double', _D.rope.stiffness, 'Elastic rope axial stiffness EA, N.',
              True, 0.0, 1.0e12),
    ParamSpec('rope.damping', 'double', _D.rope.damping, 'Elastic rope axial damping, N s/m.',
              True, 0.0, 1.0e9),
    ParamSpec('air.density', 'double', _D.aero.air_density, 'Air density, kg/m^3.', low=0.0, high=10.0),
    ParamSpec('aero.relative_velocity', 'bool', _D.aero.relative_velocity,
              'Drag from the air velocity relative to the load (aerodynamic damping); '
              'false = the paper (air velocity only).'),
    ParamSpec('wind.direction', 'double', _D.inputs.wind_direction,
              'Direction of wind/speed messages, rad, in wind.direction_convention '
              '(default ENU, where the air goes: 0 = +X).'),
    ParamSpec('wind.direction_convention', 'string', 'enu_towards',
              "How wind.direction reads: 'enu_towards' (where the air goes, counter-clockwise from "
              "+X) or 'met_from' (meteorological: where it comes from, clockwise from north; "
              "0 = from the north, blowing towards -Y).",
              choices=('enu_towards', 'met_from')),
    ParamSpec('wind.profile', 'string', _D.aero.profile,
              "Wind profile from the anemometer to the load: 'none' (the paper) or 'power_law'.",
              choices=('none', 'power_law')),
    ParamSpec('wind.anemometer_mount', 'string', _D.aero.anemometer_mount,
              "Where the anemometer of wind/speed and wind/velocity is: 'boom_tip' (moving with "
              "the crane: the power-law profile runs from the tip's height to the load's) or "
              "'fixed' (at wind.anemometer_height).",
              choices=('boom_tip', 'fixed')),
    ParamSpec('wind.anemometer_height', 'double', _D.aero.anemometer_height,
              'Anemometer height z_a of the power-law profile, m (with wind.anemometer_mount '
              'fixed; the reference height of further anemometers).', low=0.0, high=1.0e4),
    ParamSpec('wind.profile_exponent', 'double', _D.aero.profile_exponent,
              'Exponent of the power-law profile.', low=0.0, high=1.0),
    ParamSpec('wind.timeout', 'double', _D.inputs.wind_timeout,
              'Sim-time age after which the wind input is stale, s (0 = never).', low=0.0, high=1.0e6),
    ParamSpec('wind.stale_policy', 'string', _D.inputs.wind_stale_policy,
              "What a stale wind does: 'hold' the last value or fall to 'zero'.",
              choices=('hold', 'zero')),
    ParamSpec('safety.chart_wind_speed', 'double', 9.0,
              "EN 13000: the load chart's permissible 3-second gust v_max for the configuration, m/s.",
              low=0.0, high=100.0),
    ParamSpec('safety.wind_coefficient', 'double', 0.0,
              "EN 13000: the load's wind coefficient c_W (A_W = A_P c_W); 0 = load.drag_coefficient.",
              low=0.0, high=10.0),
    ParamSpec('safety.projected_area', 'double', 0.0,
              "EN 13000: the load's projected area A_P, m^2; 0 = the box's largest area across a "
              'horizontal wind, c sqrt(a^2 + b^2).', low=0.0, high=1.0e4),
    ParamSpec('safety.load_chart.radii', 'double_array', list(safety.EXAMPLE_CHART_RADII),
              "Load chart: working radii, m, increasing (the load's horizontal distance from the slew "
              'axis); [] with rated_loads [] = no load-moment indicator. Default: an example chart '
              '(docs/safety.md).'),
    ParamSpec('safety.load_chart.rated_loads', 'double_array', list(safety.EXAMPLE_CHART_LOADS),
              'Load chart: the rated load at each radius, kg, linear between them (0 beyond the last).'),
    ParamSpec('joy.enable_button', 'integer', 0,
              "The joystick's dead-man button: its axes act while it is held; -1: always.", low=-1, high=1000),
    ParamSpec('joy.deadzone', 'double', 0.05, 'Joystick deflection under which an axis counts as 0.',
              low=0.0, high=1.0),
    ParamSpec('trajectory.position_gain', 'double', 1.0,
              'Position feedback of the trajectory follower (~/joint_trajectory, follow_joint_trajectory): '
              'velocity command = setpoint velocity + gain x position error, 1/s.', low=0.0, high=1.0e3),
    ParamSpec('trajectory.stopped_velocity_tolerance', 'double', 0.01,
              'Speed under which a joint counts as stopped at a trajectory goal, rad/s or m/s.', low=0.0, high=1.0e3),
    ParamSpec('commands.timeout', 'double', _D.inputs.command_timeout,
              'Sim-time age after which a velocity command falls to zero (dead man), s (0 = never).',
              low=0.0, high=1.0e6),
    ParamSpec('command_interface', 'string', 'velocity',
              "Meaning of ~/commands entries: 'velocity' or 'position'.",
              choices=('velocity', 'position')),
    ParamSpec('crane.pivot_radius', 'double', _D.crane.pivot_radius,
              'R0: radius of the jib pivot from the slew axis, m.', True, 0.0, 1.0e3),
    ParamSpec('crane.pivot_height', 'double', _D.crane.pivot_height,
              'Z0: height of the jib pivot, m.', True, -1.0e3, 1.0e3),
    ParamSpec('crane.initial.slew', 'double', _D.crane.initial_slew, 'Initial slew angle, rad.', True),
    ParamSpec('crane.initial.telescope', 'double', _D.crane.initial_telescope,
              'Initial jib length, m.', True),
    ParamSpec('crane.initial.luff', 'double', _D.crane.initial_luff,
              'Initial jib inclination above horizontal, rad.', True),
    *_joint_specs(),
    ParamSpec('initial.rope_angles', 'double_array', list(_D.initial.rope_angles),
              'Initial rope angles from vertical [about world x, about world y], rad.', True),
    ParamSpec('initial.bryant_angles', 'double_array', list(_D.initial.bryant_angles),
              'Initial Bryant angles [Psi, theta, Phi] of the load, rad.', True),
    ParamSpec('initial.angular_velocity', 'double_array', list(_D.initial.angular_velocity),
              'Initial angular velocity of the load, body frame, rad/s.', True),
    ParamSpec('frame_id', 'string', 'world', 'Frame of all world-frame outputs.', True),
    ParamSpec('load_frame_id', 'string', 'load', 'Frame of the load (child frame of load/odom).', True),
    ParamSpec('boom_tip_frame_id', 'string', 'boom_tip',
              'TF frame at the boom tip (child of frame_id; z up, x along the jib, turned by the slew).', True),
    ParamSpec('hook_frame_id', 'string', 'hook',
              'TF frame at the hook point (child of load_frame_id, at load.hook_offset; on /tf_static).', True),
    ParamSpec('publish_clock', 'bool', False, 'Publish /clock with the sim time.', True),
    ParamSpec('publish_tf', 'bool', True,
              'Publish /tf (frame_id -> boom tip, -> load) and /tf_static (load -> hook), '
              'where tf2_msgs is installed.', True),
    ParamSpec('publish_boom_tip_tf', 'bool', True,
              'Publish frame_id -> boom tip on /tf (false: leave the crane frames to a robot_state_publisher '
              'fed with robot_description and joint_states).', True),
    ParamSpec('tf_rate_hz', 'double', 0.0,
              'Rate of /tf in sim time, Hz (0 = every tick).', True, 0.0, 1.0e6),
    ParamSpec('real_time_factor', 'double', 1.0,
              'Sim seconds per wall second (0 = as fast as possible).', low=0.0, high=1.0e6,
              smallest=SMALLEST_RATE_HZ),
    ParamSpec('lockstep', 'bool', False, 'Advance only on ~/step service calls.', True),
    ParamSpec('steps_per_call', 'integer', 1, 'Ticks advanced by one ~/step call.', low=1, high=1e9),
    ParamSpec('diagnostics_rate_hz', 'double', 1.0,
              'Rate of /diagnostics on the steady clock, Hz (0 = none).', True, 0.0, 1.0e3,
              smallest=SMALLEST_RATE_HZ),
    ParamSpec('markers.rate_hz', 'double', 20.0,
              'Rate of ~/markers (visualization_msgs/MarkerArray) in sim time, Hz (0 = none).',
              True, 0.0, 1.0e3, smallest=SMALLEST_RATE_HZ),
    ParamSpec('markers.wind_arrow_scale', 'double', 0.2,
              'Length of the wind arrow of ~/markers per wind speed, m per m/s.', low=0.0, high=1.0e3),
    ParamSpec('anemometers.topics', 'string_array', [],
              'Topics of further anemometers, fused with wind/speed and wind/velocity by taking '
              'the fresh one with the highest 3-s gust at the boom tip; [] = none.', True),
    ParamSpec('anemometers.types', 'string_array', [],
              "Message of each further anemometer: 'speed' (std_msgs/Float64, towards "
              "wind.direction) or 'velocity' (geometry_msgs/Vector3Stamped).", True),
    ParamSpec('anemometers.heights', 'double_array', [],
              'Mounting height of each further anemometer, m (used by the power-law profile).',
              True),
)

SPECS: dict[str, ParamSpec] = {s.name: s for s in PARAMETERS}

class _Loader(yaml.SafeLoader):
    """YAML 1.1 with floats as ROS reads them: 5.0e7 and 1e-9 are doubles, not strings."""


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.VERBOSE,
    ),
    list('-+0123456789.'),
)


def load_yaml(text: str) -> Any:
    """Return the YAML document in text, typed as the ROS 2 parameter parser types it."""
    return yaml.load(text, Loader=_Loader)


_PASSTHROUGH_PREFIXES = ('qos_overrides.',)
_PASSTHROUGH_NAMES = ('use_sim_time',)


def kind_of(value: Any) -> str:
    """Return the ROS parameter type a value has when read as ROS reads it ('double', 'string_array', ...)."""
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'integer'
    if isinstance(value, float):
        return 'double'
    if isinstance(value, str):
        return 'string'
    if isinstance(value, (list, tuple)):
        if all(isinstance(v, float) for v in value):
            return 'double_array'
        if all(isinstance(v, bool) for v in value):
            return 'bool_array'
        if all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            return 'integer_array'
        if all(isinstance(v, str) for v in value):
            return 'string_array'
        return 'mixed_array'
    return type(value).__name__


_kind_of = kind_of  # its former, private name


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """Return " (did you mean 'x'?)" with the known name closest to name (difflib), '' if none is close."""
    close = difflib.get_close_matches(name, list(known), n=1)
    return f' (did you mean {close[0]!r}?)' if close else ''


_YAML_SPELLING = {'nan': '.nan', 'inf': '.inf', '+inf': '.inf', 'infinity': '.inf', '-inf': '-.inf',
                  '-infinity': '-.inf'}
"""What is written for a NaN or an infinity that YAML (and so ROS) reads as a string -> its YAML spelling."""


def wrong_type(name: str, kind: str, value: Any, *, finite: bool = False) -> str:
    """Return the message for a parameter of ROS type kind given a value of another type.

    It hints at the spelling where one is likely meant: 1200 for a double wants a decimal point,
    and nan, inf or -inf are strings in YAML, whose double spellings are .nan, .inf and -.inf.

    Args:
        name: The parameter.
        kind: Its type ('double', ...).
        value: The value given.
        finite: The parameter refuses NaN and infinities anyway (the hint says so).
    """
    got = kind_of(value)
    hint = ''
    if kind == 'double' and got == 'integer':
        hint = ' (write it with a decimal point)'
    elif kind == 'double' and isinstance(value, str) and value.strip().lower() in _YAML_SPELLING:
        spelled = _YAML_SPELLING[value.strip().lower()]
        hint = f' (YAML spells it {spelled}{", but the parameter must be finite" if finite else ""})'
    return f'parameter {name!r} must be a {kind}, got {got} {value!r}{hint}'


def check_value(name: str, value: Any) -> Any:
    """Return value if it suits the parameter called name.

    Raises:
        ParameterError: Unknown name, wrong type, out of range or not one of the choices.
    """
    if name in _PASSTHROUGH_NAMES or name.startswith(_PASSTHROUGH_PREFIXES):
        return value
    spec = SPECS.get(name)
    if spec is None:
        msg = f'unknown parameter {name!r}{did_you_mean(name, SPECS)}'
        raise ParameterError(msg)
    kind = kind_of(value)
    if spec.kind.endswith('_array') and isinstance(value, (list, tuple)) and not value:
        kind = spec.kind
    if kind != spec.kind:
        raise ParameterError(wrong_type(name, spec.kind, value, finite=True))
    if spec.kind == 'double':
        check_double(spec, name, value)
    if spec.kind == 'double_array':
        for i, x in enumerate(value):
            check_double(spec, f'{name}[{i}]', x)
    if spec.kind == 'integer' and (
        (spec.low is not None and value < spec.low) or (spec.high is not None and value > spec.high)
    ):
        msg = f'parameter {name!r} = {value!r} is outside [{spec.low:g}, {spec.high:g}]'
        raise ParameterError(msg)
    if spec.choices is not None and value not in spec.choices:
        msg = f'parameter {name!r} must be one of {", ".join(spec.choices)}, got {value!r}'
        raise ParameterError(msg)
    return list(value) if isinstance(value, tuple) else value


def check_double(spec: ParamSpec, name: str, value: float) -> None:
    """Refuse (ParameterError) NaN, infinities, values out of range (+-LARGEST if none) and tiny ones."""
    what = f'parameter {name!r}'
    if math.isnan(value):
        msg = f'{what} must not be NaN'
        raise ParameterError(msg)
    if math.isinf(value):
        msg = f'{name} must be finite, got {value!r}'
        raise ParameterError(msg)
    low = -LARGEST if spec.low is None else spec.low
    high = LARGEST if spec.high is None else spec.high
    if not low <= value <= high:
        msg = f'{what} = {value!r} is outside [{low!r}, {high!r}]'
        raise ParameterError(msg)
    if spec.smallest is not None and value != 0.0 and abs(value) < spec.smallest:
        msg = f'{what} = {value!r} is too small: 0 or at least {spec.smallest!r}'
        raise ParameterError(msg)


def defaults() -> dict[str, Any]:
    """Return every parameter's default, by name."""
    return {s.name: (list(s.default) if isinstance(s.default, list) else s.default) for s in PARAMETERS}


def _flatten(prefix: str, tree: Mapping[str, Any], out: dict[str, Any]) -> None:
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            _flatten(f'{name}.', value, out)
        else:
            out[name] = value


_NODE_KEYS = ('/**', '**', f'/**/{NODE_NAME}', NODE_NAME, f'/{NODE_NAME}')


def read_param_file(path: str | Path) -> dict[str, Any]:
    """Return the parameters that a ROS 2 parameter file sets for this node, flattened.

    Raises:
        ParameterError: The file is missing, not YAML, or not a ROS 2 parameter file.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        msg = f'{path}: cannot read parameter file: {exc.strerror or exc}'
        raise ParameterError(msg) from None
    try:
        doc = load_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}' if mark is not None else ''
        msg = f'{path}: not valid YAML{where}'
        raise ParameterError(msg) from None
    if not isinstance(doc, Mapping):
        msg = f'{path}: not a ROS 2 parameter file (expected a mapping of node names)'
        raise ParameterError(msg)
    out: dict[str, Any] = {}
    found = False
    for key, section in doc.items():
        if str(key) not in _NODE_KEYS:
            continue
        if not isinstance(section, Mapping) or 'ros__parameters' not in section:
            msg = f'{path}: section {key!r} has no ros__parameters mapping'
            raise ParameterError(msg)
        params = section['ros__parameters']
        if not isinstance(params, Mapping):
            msg = f'{path}: {key}.ros__parameters is not a mapping'
            raise ParameterError(msg)
        found = True
        _flatten('', params, out)
    if not found:
        msg = f'{path}: no section for node {NODE_NAME!r} (expected /**/{NODE_NAME}: ros__parameters:)'
        raise ParameterError(msg)
    for name, value in out.items():
        try:
            check_value(name, value)
        except ParameterError as exc:
            msg = f'{path}: {exc}'
            raise ParameterError(msg) from None
    return out


def parse_override(text: str) -> tuple[str, Any]:
    """Return (name, value) of a 'name:=value' override; the value is read as YAML, as ROS does.

    Raises:
        ParameterError: Not of the form name:=value, or the value does not suit the parameter.
    """
    name, sep, raw = text.partition(':=')
    if not sep or not name:
        msg = f'override {text!r} is not of the form name:=value'
        raise ParameterError(msg)
    try:
        value = load_yaml(raw) if raw else ''
    except yaml.YAMLError:
        value = raw
    return name, check_value(name, value)


def resolve(
    files: Iterable[str | Path] = (), overrides: Iterable[str] = ()
) -> dict[str, Any]:
    """Return the defaults, updated by parameter files in order, then by overrides.

    Raises:
        ParameterError: A file or an override is invalid.
    """
    values = defaults()
    for path in files:
        values.update(read_param_file(path))
    for text in overrides:
        name, value = parse_override(text)
        values[name] = value
    return values


def _vec(values: Mapping[str, Any], name: str) -> tuple[float, ...] | None:
    v = values[name]
    return tuple(v) if v else None


def to_sim_params(values: Mapping[str, Any]) -> SimParams:
    """Return the core's parameters from flat parameter values (defaults fill what is missing).

    Raises:
        ParameterError: A value is invalid; the message names the parameter.
    """
    merged = defaults()
    for name, value in values.items():
        merged[name] = check_value(name, value)
    v = merged
    limits = tuple(
        JointLimits(
            v[f'joints.{j}.min'], v[f'joints.{j}.max'],
            v[f'joints.{j}.max_velocity'], v[f'joints.{j}.max_acceleration'],
        )
        for j in JOINT_NAMES
    )
    return SimParams(
        load=LoadParams(
            mass=v['load.mass'],
            size=tuple(v['load.size']),  # type: ignore[arg-type]
            hook_offset=_vec(v, 'load.hook_offset'),  # type: ignore[arg-type]
            drag_coefficient=v['load.drag_coefficient'],
            inertia=_vec(v, 'load.inertia'),  # type: ignore[arg-type]
        ),
        rope=RopeParams(
            length=v['rope.length'], model=v['rope.model'],
            stiffness=v['rope.stiffness'], damping=v['rope.damping'],
        ),
        aero=AeroParams(
            air_density=v['air.density'], relative_velocity=v['aero.relative_velocity'],
            profile=v['wind.profile'], anemometer_height=v['wind.anemometer_height'],
            profile_exponent=v['wind.profile_exponent'], anemometer_mount=v['wind.anemometer_mount'],
        ),
        crane=CraneParams(
            pivot_radius=v['crane.pivot_radius'], pivot_height=v['crane.pivot_height'],
            initial_slew=v['crane.initial.slew'], initial_telescope=v['crane.initial.telescope'],
            initial_luff=v['crane.initial.luff'], limits=limits,  # type: ignore[arg-type]
        ),
        initial=InitialParams(
            rope_angles=tuple(v['initial.rope_angles']),  # type: ignore[arg-type]
            bryant_angles=tuple(v['initial.bryant_angles']),  # type: ignore[arg-type]
            angular_velocity=tuple(v['initial.angular_velocity']),  # type: ignore[arg-type]
        ),
        integrator=IntegratorParams(
            rate_hz=v['rate_hz'], rtol=v['integrator.rtol'], atol=v['integrator.atol'],
            max_steps_per_tick=v['integrator.max_steps_per_tick'],
        ),
        inputs=InputParams(
            wind_direction=wind_direction(v), wind_timeout=v['wind.timeout'],
            wind_stale_policy=v['wind.stale_policy'], command_timeout=v['commands.timeout'],
        ),
        gravity=v['gravity'],
    )


def wind_direction(values: Mapping[str, Any]) -> float:
    """Return where wind/speed messages blow to (ENU, rad) from wind.direction and its convention."""
    direction = values['wind.direction']
    if values.get('wind.direction_convention', 'enu_towards') == 'met_from':
        return meteorological_to_enu(direction)
    return direction


def to_lift_params(values: Mapping[str, Any]) -> safety.LiftParams:
    """Return what the EN 13000 wind limit needs of the lift, from flat parameter values.

    The mass is load.mass; A_P is safety.projected_area or the box's largest horizontal
    projection; c_W is safety.wind_coefficient or load.drag_coefficient; the load chart is
    safety.load_chart.radii and .rated_loads (None if both are empty).

    Raises:
        ParameterError: A value is invalid.
    """
    merged = defaults()
    for name, value in values.items():
        merged[name] = check_value(name, value)
    v = merged
    area = v['safety.projected_area'] or safety.box_projected_area(v['load.size'])
    cw = v['safety.wind_coefficient'] or v['load.drag_coefficient']
    radii, loads = v['safety.load_chart.radii'], v['safety.load_chart.rated_loads']
    chart = safety.LoadChart(tuple(radii), tuple(loads)) if radii or loads else None
    return safety.LiftParams(
        mass=v['load.mass'], projected_area=area, wind_coefficient=cw,
        chart_wind_speed=v['safety.chart_wind_speed'], chart=chart, gravity=v['gravity'],
    )


def dump_param_file(values: Mapping[str, Any]) -> str:
    """Return values as a ROS 2 parameter file for this node (flat dotted names, sorted)."""
    params = {k: values[k] for k in sorted(values)}
    return yaml.safe_dump({f'/**/{NODE_NAME}': {'ros__parameters': params}}, sort_keys=False)
