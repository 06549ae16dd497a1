"""The parameters as ROS sees them: flat dotted names, types, defaults and parameter files.

One table, PARAMETERS (the schema, core/schema.py), names every parameter of the node and the
offline simulator; the node declares exactly these, parameter files (`/**/crane_wind_sim:
ros__parameters: ...`) and `-p name:=value` overrides are checked against them, and
to_sim_params() puts each where its spec's target says in the core's dataclasses. Types are strict
as in ROS: a double parameter given as 1200 (an integer) is refused.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from .core import safety
from .core.checks import LARGEST
from .core.params import SimParams
from .core.schema import PARAMETERS, ROS_TYPES, SMALLEST_RATE_HZ, SPECS, ParamSpec, from_values, wind_direction
from .errors import ParameterError

__all__ = [
    'NODE_NAME', 'PARAMETERS', 'ROS_TYPES', 'SMALLEST_RATE_HZ', 'SPECS', 'ParamSpec', 'check_double', 'check_value',
    'defaults', 'did_you_mean', 'dump_param_file', 'kind_of', 'load_yaml', 'parse_override', 'read_param_file',
    'resolve', 'to_lift_params', 'to_sim_params', 'wind_direction', 'wrong_type',
]

NODE_NAME = 'crane_wind_sim'

_ELEMENT = ParamSpec(name='', kind='double', default=0.0, description='an array element')
"""The ROS-level bounds of an array's elements: finite, within +-LARGEST (the core checks the rest)."""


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
    """Return value if it suits the parameter called name, as far as its ROS descriptor says.

    The type, the closed range [low, high] of a number (+-LARGEST if none), the smallest magnitude
    but 0, the choices; an array's elements need only be finite within +-LARGEST. The rest is the
    core's to refuse, in to_sim_params (a zero rate, an array's length and elements).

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
            check_double(_ELEMENT, f'{name}[{i}]', x)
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


def to_sim_params(values: Mapping[str, Any]) -> SimParams:
    """Return the core's parameters from flat parameter values (defaults fill what is missing).

    Each value is checked (check_value), then put where its spec's target says; the core's records
    check the rest.

    Raises:
        ParameterError: A value is invalid; the message names the parameter.
    """
    merged = defaults()
    for name, value in values.items():
        merged[name] = check_value(name, value)
    return from_values(SimParams, merged)  # type: ignore[no-any-return]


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


def _default_addition(name: str, value: Any) -> bool:
    spec = SPECS.get(name)
    return spec is not None and spec.addition and value == spec.default


def _as_written(name: str, value: Any) -> Any:
    spec = SPECS.get(name)
    return list(value) if spec is not None and spec.kind.endswith('_array') else value


def dump_param_file(values: Mapping[str, Any]) -> str:
    """Return values as a ROS 2 parameter file for this node (flat dotted names, sorted).

    A parameter of the schema is written as its type says (an array as a list, also from a tuple);
    others (qos_overrides.*, use_sim_time) as given. A model addition at its default (off) is left out.
    """
    params = {k: _as_written(k, values[k]) for k in sorted(values) if not _default_addition(k, values[k])}
    return yaml.safe_dump({f'/**/{NODE_NAME}': {'ros__parameters': params}}, sort_keys=False)
