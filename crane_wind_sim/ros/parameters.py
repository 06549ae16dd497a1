"""The node's ROS parameters: descriptors from the schema (config.PARAMETERS), start values, runtime checks."""

from __future__ import annotations

import array
import math
from collections.abc import Mapping
from typing import Any, NamedTuple

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from .. import config
from ..core import ParameterError, SimParams
from ..core.safety import LiftParams
from ..messages import markers
from .wind import Anemometer, parse_anemometers

TYPES: dict[str, Parameter.Type] = {kind: Parameter.Type(code) for kind, code in config.ROS_TYPES.items()}
"""rclpy's parameter type of each kind of config.ROS_TYPES (the one table of the type codes)."""


def descriptor(spec: config.ParamSpec) -> ParameterDescriptor:
    """Return the ROS descriptor of a parameter: type, description, range, choices, read-only."""
    d = ParameterDescriptor(
        name=spec.name,
        type=TYPES[spec.kind].value,
        description=spec.description,
        read_only=spec.read_only,
    )
    if spec.choices:
        d.additional_constraints = f'one of: {", ".join(spec.choices)}'
    if spec.low is not None or spec.high is not None:
        if spec.kind == 'double':
            d.floating_point_range = [FloatingPointRange(
                from_value=-math.inf if spec.low is None else float(spec.low),
                to_value=math.inf if spec.high is None else float(spec.high),
                step=0.0,
            )]
        elif spec.kind == 'integer':
            d.integer_range = [IntegerRange(
                from_value=-(2 ** 63) if spec.low is None else int(spec.low),
                to_value=2 ** 63 - 1 if spec.high is None else int(spec.high),
                step=1,
            )]
    return d


def plain(name: str, value: Any) -> Any:
    """Return a ROS parameter value as config expects it: arrays as lists, unset arrays as []."""
    spec = config.SPECS.get(name)
    if value is None and spec is not None and spec.kind.endswith('_array'):
        return []
    if isinstance(value, (array.array, tuple)):
        return list(value)
    return value


def start_values(overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Return every parameter's value at start: the defaults, updated by the overrides.

    Args:
        overrides: Name -> value given on the command line, in parameter files or to the node.

    Raises:
        ParameterError: An unknown name (all of them are named), a value of the wrong type or out
            of range, or values that the core or the anemometer list refuses.
    """
    unknown = []
    for name, value in overrides.items():
        if name in config.SPECS:
            continue
        try:
            config.check_value(name, value)
        except ParameterError:
            unknown.append(name)
    if unknown:
        names = ', '.join(f'{n!r}{config.did_you_mean(n, config.SPECS)}' for n in sorted(unknown))
        msg = f'unknown parameter{"s" if len(unknown) > 1 else ""} {names}'
        raise ParameterError(msg)
    values = config.defaults()
    for name, value in overrides.items():
        if name in config.SPECS:
            values[name] = config.check_value(name, plain(name, value))
    check(values)
    return values


class Checked(NamedTuple):
    """What complete parameter values mean to the core, the safety monitor and the node."""

    sim: SimParams
    lift: LiftParams
    anemometers: tuple[Anemometer, ...]
    markers: markers.MarkerParams
    markers_period_ns: int | None
    """Sim time between ~/markers, ns; None: no markers."""


def check(values: Mapping[str, Any]) -> Checked:
    """Return what complete parameter values mean: core, lift, anemometers, markers.

    Raises:
        ParameterError: The values are invalid; the message names the parameter.
    """
    anemometers = parse_anemometers(
        values['anemometers.topics'], values['anemometers.types'], values['anemometers.heights']
    )
    return Checked(
        config.to_sim_params(values), config.to_lift_params(values), anemometers,
        markers.MarkerParams.from_values(values), markers.period_ns(values['markers.rate_hz']),
    )


def merged(values: Mapping[str, Any], changes: list[Parameter]) -> dict[str, Any]:
    """Return values updated by parameters being set, each checked against its spec.

    Parameters that are not in config.PARAMETERS (qos_overrides.*, use_sim_time) are skipped.

    Raises:
        ParameterError: A changed value does not suit its parameter.
    """
    out = dict(values)
    for p in changes:
        if p.name in config.SPECS:
            out[p.name] = config.check_value(p.name, plain(p.name, p.value))
    return out
