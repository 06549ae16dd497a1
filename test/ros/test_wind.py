"""Tests for the node's wind sources: anemometer lists, message conversion and fusion."""

from __future__ import annotations

import math

import pytest
from numpy.testing import assert_allclose

from crane_wind_sim import config
from crane_wind_sim.core import InputError, ParameterError, Simulation
from crane_wind_sim.messages import interface
from crane_wind_sim.ros.wind import (
    Anemometer,
    WindInputs,
    fuse_with,
    horizontal_speed,
    parse_anemometers,
    wind_vector,
)

T = interface.TYPESTORE.types


def speed_msg(v: float):
    """Return a std_msgs/Float64 of a wind speed."""
    return T['std_msgs/msg/Float64'](data=v)


def vector_msg(x: float, y: float, z: float, frame: str = 'world'):
    """Return a geometry_msgs/Vector3Stamped wind."""
    head = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=frame)
    return T['geometry_msgs/msg/Vector3Stamped'](header=head, vector=T['geometry_msgs/msg/Vector3'](x=x, y=y, z=z))


def test_parse_anemometers_reads_parallel_lists() -> None:
    """Three parallel lists become anemometers."""
    got = parse_anemometers(['wind/mast', '/site/top'], ['speed', 'velocity'], [20.0, 45.5])
    assert got == (Anemometer('wind/mast', 'speed', 20.0), Anemometer('/site/top', 'velocity', 45.5))
    assert parse_anemometers([], [], []) == ()


@pytest.mark.parametrize(
    ('topics', 'types', 'heights', 'match'),
    [
        (['a'], [], [1.0], 'same length'),
        (['a'], ['gust'], [1.0], r'anemometers.types\[0\] must be one of speed, velocity'),
        (['a'], ['speed'], [0.0], r'anemometers.heights\[0\] must be positive'),
        (['a'], ['speed'], [math.nan], r'anemometers.heights\[0\]'),
        ([''], ['speed'], [1.0], r'anemometers.topics\[0\] is empty'),
        (['a', 'a'], ['speed', 'speed'], [1.0, 2.0], r'anemometers.topics\[1\] .* already'),
        (['wind/speed'], ['speed'], [1.0], 'already a wind input'),
    ],
)
def test_parse_anemometers_refuses_bad_lists(topics, types, heights, match) -> None:
    """Bad anemometer lists are refused, naming the entry."""
    with pytest.raises(ParameterError, match=match):
        parse_anemometers(topics, types, heights)


@pytest.mark.parametrize('direction', [0.0, 0.7, -2.5])
@pytest.mark.parametrize('speed', [0.0, 3.25, 12.0, 149.0])
def test_wind_vector_matches_the_core(direction: float, speed: float) -> None:
    """A speed message reads the vector the core holds after interface.apply_input, bit for bit."""
    sim = Simulation(config.to_sim_params({'wind.direction': direction, 'air.density': 0.0}))
    interface.apply_input(sim, 'wind_speed', speed_msg(speed))
    got = wind_vector('speed', speed_msg(speed), direction=direction, frame_id='world')
    assert got == sim.snapshot().wind


@pytest.mark.parametrize(
    ('kind', 'msg', 'match'),
    [
        ('speed', speed_msg(math.nan), 'not finite'),
        ('speed', speed_msg(math.inf), 'not finite'),
        ('speed', speed_msg(-1.0), 'must not be negative'),
        ('speed', speed_msg(1e6), 'absurd'),
        ('velocity', vector_msg(math.nan, 0.0, 0.0), 'not finite'),
        ('velocity', vector_msg(0.0, -math.inf, 0.0), 'not finite'),
        ('velocity', vector_msg(1e6, 0.0, 0.0), 'absurd'),
        ('velocity', vector_msg(1.0, 0.0, 0.0, 'map'), "frame 'map'"),
    ],
)
def test_wind_vector_refuses_what_the_core_refuses(kind: str, msg, match: str) -> None:
    """Bad wind messages are refused by wind_vector and by the core alike."""
    with pytest.raises(InputError, match=match):
        wind_vector(kind, msg, direction=0.0, frame_id='world')
    sim = Simulation(config.to_sim_params({}))
    with pytest.raises(InputError):
        interface.apply_input(sim, 'wind_speed' if kind == 'speed' else 'wind_velocity', msg)


def test_inputs_fuse_the_strongest_fresh_gust() -> None:
    """The fused wind is the fresh source with the highest 3 s gust; none fresh: the newest."""
    w = WindInputs([None, 20.0, 5.0])
    assert w.fused(0, timeout=1.0, reference_height=10.0, exponent=0.14, profile='none') is None
    w.update(0, (5.0, 0.0, 0.0), 0)
    w.update(1, (0.0, 9.0, 0.0), 100_000_000)
    w.update(2, (7.0, 0.0, 0.0), 200_000_000)
    fuse = {'reference_height': 10.0, 'exponent': 0.14, 'profile': 'none'}
    assert w.fused(300_000_000, timeout=1.0, **fuse).vector == (0.0, 9.0, 0.0)
    # At 1.15 s sources 0 and 1 are stale, source 2 (0.2 s) is fresh.
    got = w.fused(1_150_000_000, timeout=1.0, **fuse)
    assert (got.source, got.fresh) == (2, True)
    assert w.stale(1, 1_150_000_000, 1.0)
    assert not w.stale(2, 1_150_000_000, 1.0)
    stale = w.fused(5_000_000_000, timeout=1.0, **fuse)
    assert (stale.source, stale.fresh) == (2, False)
    assert w.fused(5_000_000_000, timeout=0.0, **fuse).vector == (0.0, 9.0, 0.0)
    assert w.age(1, 1_100_000_000) == pytest.approx(1.0)
    assert w.gust(1, 300_000_000) == 9.0
    w.reset()
    assert w.vector(0) is None
    assert w.stale(0, 0, 1.0)


def test_fusion_brings_readings_to_the_reference_height() -> None:
    """With the power law, a mast reading at 20 m counts (10/20)^0.14 of itself at 10 m."""
    w = WindInputs([None, 20.0])
    fuse = {'timeout': 1.0, 'reference_height': 10.0, 'exponent': 0.14, 'profile': 'power_law'}
    fuse_with(w, 0, (8.5, 0.0, 0.0), 0, **fuse)
    got = fuse_with(w, 1, (9.0, 0.0, 0.0), 0, **fuse)
    assert_allclose(got, (8.5, 0.0, 0.0))  # 9 m/s at 20 m is 8.15 m/s at 10 m
    got = fuse_with(w, 1, (10.0, 0.0, 0.0), 0, **fuse)
    assert_allclose(got, (10.0 * 0.5 ** 0.14, 0.0, 0.0), rtol=1e-12)


def test_fusion_refuses_a_reading_absurd_at_the_reference_height() -> None:
    """A reading that the profile makes absurd is refused and not held."""
    w = WindInputs([None, 0.5])
    with pytest.raises(InputError, match='absurd'):
        fuse_with(w, 1, (120.0, 0.0, 0.0), 0, timeout=1.0, reference_height=50.0, exponent=0.14, profile='power_law')
    assert w.vector(1) is None
    assert horizontal_speed((3.0, 4.0, 12.0)) == 5.0


def test_an_empty_frame_id_on_wind_velocity_is_the_world_frame() -> None:
    """wind/velocity with header.frame_id '' reads as the world frame; another frame is refused (docs)."""
    for frame in ('', 'world'):
        assert wind_vector('velocity', vector_msg(3.0, -1.0, 0.5, frame), direction=0.0, frame_id='world') == (
            3.0, -1.0, 0.5)
    with pytest.raises(InputError, match="wind velocity in frame 'map'; expected 'world'"):
        wind_vector('velocity', vector_msg(3.0, -1.0, 0.5, 'map'), direction=0.0, frame_id='world')
