"""Property-based tests of the message conversions and parameter checks."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from crane_wind_sim import config
from crane_wind_sim.core import JOINT_NAMES, InputError, ParameterError, SimParams, Simulation, Snapshot
from crane_wind_sim.messages.cdr import output_messages
from crane_wind_sim.messages.interface import OUTPUTS, TYPESTORE, apply_input, deserialize, serialize
from crane_wind_sim.stamps import stamp_ns

T = TYPESTORE.types
any_float = st.floats(allow_nan=True, allow_infinity=True)
finite = st.floats(-1e6, 1e6)
names = st.lists(st.sampled_from([*JOINT_NAMES, 'boom', '', 'slew ']), max_size=6)


def _joint_state(name, pos, vel):
    return T['sensor_msgs/msg/JointState'](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
        name=name, position=np.array(pos, dtype=float), velocity=np.array(vel, dtype=float), effort=np.zeros(0))


@settings(max_examples=200, deadline=None)
@given(names, st.lists(any_float, max_size=6), st.lists(any_float, max_size=6))
def test_any_joint_command_is_applied_or_refused_whole(name, pos, vel) -> None:
    """Any JointState is applied within the limits, or refused with InputError and nothing applied."""
    sim = Simulation(SimParams())
    try:
        apply_input(sim, 'joint_commands', _joint_state(name, pos, vel))
    except InputError as exc:
        assert str(exc).startswith('joint_commands')
        assert sim.input_status().command_modes == ('hold',) * 4
        return
    snap = sim.step()
    assert all(math.isfinite(v) for v in snap.joint_velocities)
    for lim, v in zip(sim.params.crane.limits, snap.joint_velocities):
        assert abs(v) <= lim.max_velocity + 1e-12


@settings(max_examples=200, deadline=None)
@given(any_float)
def test_any_wind_speed_is_applied_or_refused(speed) -> None:
    """A wind speed is applied if finite, non-negative and not absurd; otherwise refused."""
    sim = Simulation(SimParams())
    ok = math.isfinite(speed) and 0.0 <= speed <= 150.0
    try:
        apply_input(sim, 'wind_speed', T['std_msgs/msg/Float64'](data=speed))
    except InputError:
        assert not ok
    else:
        assert ok
        assert sim.step().wind[0] == speed


snapshots = st.builds(
    Snapshot,
    time_ns=st.integers(0, 2**31 * 10**9 - 1),  # builtin_interfaces/Time.sec is an int32
    position=st.tuples(finite, finite, finite),
    orientation=st.tuples(finite, finite, finite, finite).filter(lambda q: sum(x * x for x in q) > 1e-6)
    .map(lambda q: tuple(x / math.sqrt(sum(y * y for y in q)) for x in q)),
    velocity=st.tuples(finite, finite, finite),
    angular_velocity=st.tuples(finite, finite, finite),
    bryant_angles=st.tuples(finite, finite, finite),
    tension=finite,
    rope_force=st.tuples(finite, finite, finite),
    hook=st.tuples(finite, finite, finite),
    boom_tip=st.tuples(finite, finite, finite),
    wind=st.tuples(finite, finite, finite),
    wind_force=st.tuples(finite, finite, finite),
    effective_area=st.floats(0.0, 100.0),
    joint_positions=st.tuples(finite, finite, finite, finite),
    joint_velocities=st.tuples(finite, finite, finite, finite),
    constraint_error=finite,
    slack=st.booleans(),
)


@settings(max_examples=100, deadline=None)
@given(snapshots)
def test_output_messages_round_trip_cdr(snap) -> None:
    """Every output message of any snapshot survives CDR and keeps its stamp."""
    for key, msg in output_messages(snap).items():
        back = deserialize(serialize(msg), OUTPUTS[key].msgtype)
        assert serialize(back) == serialize(msg)
        header = getattr(back, 'header', None)
        if header is not None:
            assert stamp_ns(header.stamp) == snap.time_ns


values = st.one_of(st.booleans(), st.integers(-10**6, 10**6), any_float, st.text(max_size=8),
                   st.lists(any_float, max_size=4), st.lists(st.integers(-5, 5), max_size=3))


@settings(max_examples=300, deadline=None)
@given(st.sampled_from([s.name for s in config.PARAMETERS]), values)
def test_any_parameter_value_is_taken_or_refused(name, value) -> None:
    """Any value for any parameter maps onto valid core parameters or raises ParameterError."""
    try:
        params = config.to_sim_params({name: value})
    except ParameterError as exc:
        assert str(exc)
    else:
        assert isinstance(params, SimParams)
