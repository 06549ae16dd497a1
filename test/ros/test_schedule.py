"""Tests for the real-time tick schedule."""

from __future__ import annotations

from crane_wind_sim.ros.schedule import Schedule, percentiles

MS = 1_000_000


def test_on_time_calls_take_one_tick_each() -> None:
    """Calls on the period, a little early or late, take one tick each."""
    s = Schedule(10 * MS)
    assert [s.take(t) for t in (0, 10 * MS, 19 * MS + 600_000, 30 * MS + 400_000)] == [1, 1, 1, 1]
    assert (s.overruns, s.late) == (0, 0)
    assert s.period_error() == (400_000, 800_000)  # intervals 10, 9.6 and 10.8 ms


def test_a_late_call_makes_up_the_ticks_due() -> None:
    """A call 3.4 periods late runs the four ticks due; the next call is back to one."""
    s = Schedule(10 * MS)
    assert s.take(0) == 1
    assert s.take(44 * MS) == 4
    assert s.late == 3
    assert s.take(50 * MS) == 1
    assert s.overruns == 0


def test_ticks_beyond_catch_up_are_given_up() -> None:
    """A stall longer than catch_up periods gives the rest up as overruns."""
    s = Schedule(10 * MS, catch_up=3)
    s.take(0)
    assert s.take(100 * MS) == 3  # ticks due at 10..100 ms: 10 of them
    assert s.overruns == 7
    assert s.take(110 * MS) == 1
    assert s.lateness_percentiles() is not None


def test_catch_up_time_makes_up_a_stall_of_that_length_at_any_rate() -> None:
    """catch_up_ns: at 1 kHz a 60 ms stall is made up whole (60 ticks > catch_up), a 150 ms one in part."""
    s = Schedule(1 * MS, catch_up=10, catch_up_ns=100 * MS)
    s.take(0)
    assert s.take(60 * MS) == 60  # due at 1..60 ms
    assert s.overruns == 0
    assert s.take(210 * MS) == 100  # due at 61..210 ms: 150, of which 100 are made up
    assert s.overruns == 50
    assert s.take(211 * MS) == 1
    slow = Schedule(10 * MS, catch_up=10, catch_up_ns=50 * MS)  # the tick count is the larger here
    slow.take(0)
    assert slow.take(100 * MS) == 10


def test_restart_forgets_the_schedule() -> None:
    """After a pause the schedule starts again at the next call, with no overruns."""
    s = Schedule(10 * MS)
    s.take(0)
    s.restart(5 * MS)
    assert s.take(500 * MS) == 1
    assert s.take(505 * MS) == 1
    assert s.overruns == 0
    assert percentiles([3.0, 1.0, 2.0]) == (2.0, 3.0)
