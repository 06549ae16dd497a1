"""Tests of parameter validation."""

from __future__ import annotations

import dataclasses
import math
import typing

import pytest

from crane_wind_sim.core import (
    CraneParams,
    IntegratorParams,
    JointLimits,
    LoadParams,
    ParameterError,
    RopeParams,
    SimParams,
    schema,
)


def test_defaults_are_the_papers_crane() -> None:
    """Default parameters are Table 2 of the paper."""
    p = SimParams()
    assert p.load.mass == 1200.0
    assert p.load.size[:2] == (2.21, 0.85)
    assert p.rope.length == 3.0
    assert p.crane.pivot_radius == 1.25
    assert p.crane.pivot_height == 1.55
    assert p.crane.initial_telescope == 8.0
    assert math.isclose(p.crane.initial_slew, math.pi / 2)
    assert math.isclose(p.crane.initial_luff, math.radians(20.0))
    assert p.load.hook_offset == (0.0, 0.0, 0.5 * p.load.size[2])


def test_box_inertia() -> None:
    """A homogeneous box has J = m/12 diag(b^2+c^2, a^2+c^2, a^2+b^2)."""
    load = LoadParams(mass=12.0, size=(1.0, 2.0, 3.0))
    assert load.principal_inertia == pytest.approx((13.0, 10.0, 5.0))


@pytest.mark.parametrize(
    ('kwargs', 'match'),
    [
        ({'mass': 0.0}, r'load\.mass must be positive, got 0\.0'),
        ({'mass': -5.0}, r'load\.mass must be positive, got -5\.0'),
        ({'mass': math.nan}, r'load\.mass must be finite, got nan'),
        ({'size': (1.0, 0.0, 1.0)}, r'load\.size\[1\] must be positive, got 0\.0'),
        ({'size': (1.0, 1.0)}, r'load\.size must have 3 elements'),
        ({'hook_offset': (0.0, 0.0, 0.6)}, r'load\.hook_offset\[2\] = 0\.6 m lies outside the box'),
        ({'hook_offset': (0.0, math.inf, 0.0)}, r'load\.hook_offset\[1\] must be finite'),
        ({'inertia': (1.0, -1.0, 1.0)}, r'load\.inertia\[1\] must be positive'),
    ],
)
def test_load_refused(kwargs: dict, match: str) -> None:
    """Invalid load parameters are refused with the field and value named."""
    base = {'mass': 10.0, 'size': (1.0, 1.0, 1.0)}
    base.update(kwargs)
    with pytest.raises(ParameterError, match=match):
        LoadParams(**base)


def test_rope_refused() -> None:
    """A non-positive rope length or an unknown rope model is refused."""
    with pytest.raises(ParameterError, match=r'rope\.length must be positive, got -1\.0'):
        RopeParams(length=-1.0)
    with pytest.raises(ParameterError, match=r"rope\.model must be one of rigid, elastic, got 'chain'"):
        RopeParams(model='chain')  # type: ignore[arg-type]


def test_limits_min_above_max_refused() -> None:
    """Joint limits with min > max are refused naming both."""
    limits = list(CraneParams().limits)
    limits[2] = JointLimits(1.0, 0.5, 0.1, 0.1)
    with pytest.raises(ParameterError, match=r'joints\.luff\.min = 1\.0 is greater than joints\.luff\.max = 0\.5'):
        CraneParams(limits=tuple(limits))  # type: ignore[arg-type]


def test_initial_outside_limits_refused() -> None:
    """An initial joint position or rope length outside the limits is refused."""
    with pytest.raises(ParameterError, match=r'crane\.initial\.telescope = 30\.0 lies outside'):
        SimParams(crane=CraneParams(initial_telescope=30.0))
    with pytest.raises(ParameterError, match=r'rope\.length = 50\.0 m lies outside the winch limits'):
        SimParams(rope=RopeParams(length=50.0))


def test_rate_refused() -> None:
    """A non-positive or NaN tick rate is refused."""
    with pytest.raises(ParameterError, match=r'rate_hz must be positive, got 0\.0'):
        IntegratorParams(rate_hz=0.0)
    with pytest.raises(ParameterError, match=r'rate_hz must be finite, got nan'):
        IntegratorParams(rate_hz=math.nan)


def _fields(cls: type, path: str) -> list[str]:
    """Return the attribute paths of a SimParams record's leaf fields (the limits by index)."""
    out = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        at = f'{path}.{f.name}' if path else f.name
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            out += _fields(hint, at)
        elif typing.get_origin(hint) is tuple and all(dataclasses.is_dataclass(a) for a in typing.get_args(hint)):
            for i, arg in enumerate(typing.get_args(hint)):
                out += _fields(arg, f'{at}[{i}]')
        else:
            out.append(at)
    return out


def test_every_field_of_the_core_is_a_parameter_of_the_schema() -> None:
    """Each leaf field of SimParams is the target of one parameter, and each target is a field."""
    assert sorted(_fields(SimParams, '')) == sorted(schema.BY_TARGET)
    assert len(schema.BY_TARGET) == len([s for s in schema.PARAMETERS if s.target is not None])


def test_the_records_default_to_the_schema() -> None:
    """A record's default is its parameter's default as the core takes it ([] = None, lists as tuples)."""
    p = SimParams()
    assert p.aero.air_density == schema.SPECS['air.density'].default
    assert p.crane.limits[3].max_velocity == schema.SPECS['joints.winch.max_velocity'].default
    assert p.initial.rope_angles == tuple(schema.SPECS['initial.rope_angles'].default)
    assert LoadParams.__dataclass_fields__['inertia'].default is None


@pytest.mark.parametrize(
    ('make', 'match'),
    [
        (lambda: IntegratorParams(rate_hz=2.0e6), r'rate_hz must be at most 1e6 Hz, got 2000000\.0'),
        (lambda: IntegratorParams(rate_hz=1.0e-4), r'rate_hz must be at least 0\.001 Hz, got 0\.0001'),
        (lambda: IntegratorParams(max_steps_per_tick=0), r'integrator\.max_steps_per_tick must be at least 1, got 0'),
        (lambda: LoadParams(mass=1.0e-4), r'load\.mass must be at least 0\.001 kg, got 0\.0001'),
        (lambda: RopeParams(damping=-1.0), r'rope\.damping must not be negative, got -1\.0'),
        (lambda: CraneParams(pivot_height=-2000.0), r'crane\.pivot_height must be at least -1000 m, got -2000\.0'),
    ],
)
def test_the_records_check_the_schemas_bounds(make: typing.Callable[[], object], match: str) -> None:
    """The core refuses what the schema's bounds refuse, naming the parameter."""
    with pytest.raises(ParameterError, match=match):
        make()
