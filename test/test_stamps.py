"""crane_wind_sim.stamps: integer ns to ROS stamps and back unchanged, and seconds to ns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from crane_wind_sim import stamps
from crane_wind_sim.messages.interface import TYPESTORE

TIME = TYPESTORE.types['builtin_interfaces/msg/Time']


@dataclass
class _Stamp:
    sec: int
    nanosec: int


@given(st.integers(-2**31 * 10**9, 2**31 * 10**9 - 1))
def test_a_time_goes_to_a_stamp_and_back_unchanged(time_ns: int) -> None:
    """split() and stamp() are divmod by 10**9 (nanosec in [0, 10**9)); stamp_ns() takes them back."""
    sec, nanosec = stamps.split(time_ns)
    assert (sec, nanosec) == (time_ns // 10**9, time_ns % 10**9)
    assert 0 <= nanosec < stamps.NS_PER_S
    msg = stamps.stamp(time_ns, TIME)
    assert (msg.sec, msg.nanosec) == (sec, nanosec)
    assert stamps.stamp_ns(msg) == time_ns
    assert stamps.stamp_ns(_Stamp(sec, nanosec)) == time_ns


def test_stamp_ns_is_a_python_int_whatever_the_fields() -> None:
    """Fields of numpy's int32/uint32 (as a bag's arrays have) give the exact int: no int32 overflow."""
    got = stamps.stamp_ns(_Stamp(np.int32(2**31 - 1), np.uint32(999_999_999)))  # type: ignore[arg-type]
    assert type(got) is int
    assert got == (2**31 - 1) * 10**9 + 999_999_999


@given(st.floats(-1e7, 1e7, allow_nan=False))
def test_seconds_to_ns_is_round_of_the_product(seconds: float) -> None:
    """from_seconds() is round(s * 1e9) (the float product, then the nearest int); to_seconds() divides."""
    assert stamps.from_seconds(seconds) == round(seconds * 1e9)
    assert stamps.to_seconds(stamps.from_seconds(2.5)) == 2.5
    assert stamps.to_seconds(123) == 123 / 1_000_000_000
