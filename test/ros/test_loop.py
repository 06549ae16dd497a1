"""Tests of the real-time loop's thread (no ROS).

Timing bounds: a call never comes before the time asked for (asserted exactly, on the steady
clock); it comes within SLACK_S after it. This machine's vCPU can be descheduled for tens of
milliseconds, so SLACK_S is loose; waits on conditions time out after WAIT_S.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest

from crane_wind_sim.ros import loop as loop_module
from crane_wind_sim.ros.loop import ERROR_PAUSE_S, Loop

MS = 1_000_000
SLACK_S = 0.5
"""How late a call may come, s."""
WAIT_S = 5.0
"""How long a test waits for a condition before failing, s."""
LONG_NS = 10_000 * MS
"""A wait far longer than any test: a call after it would time the test out."""


class Recorder:
    """A run_due that records its calls and returns what a plan says, one entry per call."""

    def __init__(self, plan: Callable[[int, int], int | None]) -> None:
        """Return plan(call index, now_ns) from each call; record now_ns."""
        self._plan = plan
        self.calls: list[int] = []
        self.asked: list[int | None] = []
        self._cond = threading.Condition()

    def __call__(self, now_ns: int) -> int | None:
        """Record the call; return when to be called again (or raise what the plan raises)."""
        with self._cond:
            self.calls.append(now_ns)
            self._cond.notify_all()
        when = self._plan(len(self.calls) - 1, now_ns)
        self.asked.append(when)
        return when

    def wait_for(self, n: int, timeout: float = WAIT_S) -> bool:
        """Wait until run_due was called n times; return whether it was."""
        with self._cond:
            return self._cond.wait_for(lambda: len(self.calls) >= n, timeout)


def _until(condition: Callable[[], bool], timeout: float = WAIT_S) -> bool:
    """Poll condition until it holds or timeout s pass; return whether it held."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


@pytest.fixture
def started() -> Iterator[Callable[..., Loop]]:
    """Start loops for a test (start(run_due, on_error=...)); at its end stop them, and check no error was unexpected."""
    loops: list[Loop] = []
    unexpected: list[Exception] = []

    def fail(exc: Exception) -> bool:
        unexpected.append(exc)
        return False

    def start(run_due: Callable[[int], int | None], *, on_error: Callable[[Exception], bool] = fail) -> Loop:
        loop = Loop(run_due, name='test loop', on_error=on_error)
        loops.append(loop)
        loop.start()
        return loop

    yield start
    for loop in loops:
        assert loop.stop(timeout=WAIT_S)
    assert unexpected == []


def test_run_due_is_called_at_the_time_it_asked_for(started) -> None:
    """Each call comes at (never before) the steady time the previous one returned, within SLACK_S."""
    rec = Recorder(lambda i, now: now + (20 + 10 * i) * MS)
    loop = started(rec)
    assert rec.wait_for(6)
    assert loop.running
    assert loop.stop()
    for asked, now in zip(rec.asked, rec.calls[1:]):
        assert asked is not None
        assert asked <= now < asked + SLACK_S * 1e9
    t0 = rec.calls[0]
    assert all(now >= t0 for now in rec.calls)  # now_ns is time.monotonic_ns()
    assert rec.calls[-1] <= time.monotonic_ns()


def test_the_loop_runs_on_its_own_named_thread(started) -> None:
    """run_due runs on a thread of the given name, not the caller's."""
    seen: list[threading.Thread] = []
    done = threading.Event()

    def run_due(now_ns: int) -> int:
        seen.append(threading.current_thread())
        done.set()
        return now_ns + LONG_NS

    started(run_due)
    assert done.wait(WAIT_S)
    assert seen[0] is not threading.current_thread()
    assert seen[0].name == 'test loop'


def test_wake_cuts_a_long_wait_short(started) -> None:
    """After wake(), a run_due that asked for now + 10 s is called again within SLACK_S."""
    rec = Recorder(lambda i, now: now + LONG_NS)
    loop = started(rec)
    assert rec.wait_for(1)
    woken = time.monotonic_ns()
    loop.wake()
    assert rec.wait_for(2, timeout=SLACK_S)
    assert woken <= rec.calls[1] < rec.asked[0]
    assert not rec.wait_for(3, timeout=0.05)  # the wake is spent: the next wait is the long one


def test_a_wake_during_run_due_is_not_lost(started) -> None:
    """wake() while run_due runs makes the next call come at once, not at the time it returns."""
    loop_box: list[Loop] = []
    ready = threading.Event()

    def plan(i: int, now: int) -> int:
        if i == 0:
            assert ready.wait(WAIT_S)
            loop_box[0].wake()
        return now + LONG_NS

    rec = Recorder(plan)
    loop_box.append(started(rec))
    ready.set()
    assert rec.wait_for(2, timeout=SLACK_S)
    assert rec.calls[1] < rec.asked[0]


def test_none_calls_again_at_once(started) -> None:
    """A run_due returning None is called again at once, not after some wait."""
    rec = Recorder(lambda i, now: None if i < 3 else now + LONG_NS)
    started(rec)
    assert rec.wait_for(4, timeout=SLACK_S)
    assert rec.asked[:3] == [None, None, None]
    assert rec.calls[3] - rec.calls[0] < SLACK_S * 1e9


def test_a_time_in_the_past_calls_again_at_once(started) -> None:
    """A run_due returning a steady time already past is called again at once."""
    rec = Recorder(lambda i, now: now - LONG_NS if i == 0 else now + LONG_NS)
    started(rec)
    assert rec.wait_for(2, timeout=SLACK_S)


def test_stop_ends_the_thread_and_no_call_follows(started) -> None:
    """stop() returns True with the thread ended; run_due is not called after it returns."""
    rec = Recorder(lambda i, now: now + 5 * MS)
    loop = started(rec)
    assert rec.wait_for(3)
    assert loop.stop()
    assert not loop.running
    n = len(rec.calls)
    assert not rec.wait_for(n + 1, timeout=0.1)
    assert loop.stop()  # again: still stopped


def test_stop_cuts_a_long_wait_short(started) -> None:
    """stop() during a 10 s wait ends the thread within SLACK_S."""
    rec = Recorder(lambda i, now: now + LONG_NS)
    loop = started(rec)
    assert rec.wait_for(1)
    t0 = time.monotonic()
    assert loop.stop(timeout=WAIT_S)
    assert time.monotonic() - t0 < SLACK_S
    assert len(rec.calls) == 1


def test_stop_waits_for_the_call_in_progress(started) -> None:
    """stop() lets the call in progress finish: False while it runs past the timeout, True after."""
    entered, release = threading.Event(), threading.Event()

    def plan(i: int, now: int) -> None:
        entered.set()
        assert release.wait(WAIT_S)

    rec = Recorder(plan)
    loop = started(rec)
    assert entered.wait(WAIT_S)
    assert loop.stop(timeout=0.05) is False
    assert loop.running
    release.set()
    assert loop.stop(timeout=WAIT_S)
    assert len(rec.calls) == 1  # it returned None (call again at once), yet the stop came first


def test_stop_from_run_due_ends_the_loop_after_that_call(started) -> None:
    """A stop() from within run_due (its own thread) cannot join; the loop ends after the call."""
    loop_box: list[Loop] = []
    ready = threading.Event()
    returned: list[bool] = []

    def plan(i: int, now: int) -> None:
        assert ready.wait(WAIT_S)
        returned.append(loop_box[0].stop())
        return

    rec = Recorder(plan)
    loop_box.append(started(rec))
    ready.set()
    assert rec.wait_for(1)
    assert loop_box[0].stop(timeout=WAIT_S)
    assert returned == [False]  # the thread was still running when it asked
    assert len(rec.calls) == 1


def test_an_error_goes_to_on_error_and_the_loop_goes_on(started) -> None:
    """An exception from run_due goes to on_error; True: run_due is called again after ERROR_PAUSE_S."""
    boom = RuntimeError('tick failed')
    errors: list[tuple[Exception, int]] = []

    def plan(i: int, now: int) -> int:
        if i == 0:
            raise boom
        return now + LONG_NS

    def on_error(exc: Exception) -> bool:
        errors.append((exc, time.monotonic_ns()))
        return True

    rec = Recorder(plan)
    loop = started(rec, on_error=on_error)
    assert rec.wait_for(2)
    assert [e for e, _ in errors] == [boom]
    pause = rec.calls[1] - errors[0][1]
    assert ERROR_PAUSE_S * 1e9 <= pause < (ERROR_PAUSE_S + SLACK_S) * 1e9
    assert loop.running


def test_the_pause_after_an_error_is_error_pause_s(started, monkeypatch: pytest.MonkeyPatch) -> None:
    """The wait after an error is ERROR_PAUSE_S as it is when the error happens (here 0.4 s)."""
    monkeypatch.setattr(loop_module, 'ERROR_PAUSE_S', 0.4)
    errors: list[int] = []

    def plan(i: int, now: int) -> int:
        if i == 0:
            raise ValueError('once')
        return now + LONG_NS

    def on_error(exc: Exception) -> bool:
        errors.append(time.monotonic_ns())
        return True

    rec = Recorder(plan)
    started(rec, on_error=on_error)
    assert rec.wait_for(2)
    assert 0.4e9 <= rec.calls[1] - errors[0] < (0.4 + SLACK_S) * 1e9


def test_an_error_ends_the_loop_when_on_error_says_so(started) -> None:
    """When on_error returns False the thread ends after that call; run_due is not called again."""
    boom = KeyError('bad')
    errors: list[Exception] = []

    def plan(i: int, now: int) -> int:
        raise boom

    def on_error(exc: Exception) -> bool:
        errors.append(exc)
        return False

    rec = Recorder(plan)
    loop = started(rec, on_error=on_error)
    assert rec.wait_for(1)
    assert _until(lambda: not loop.running)
    assert errors == [boom]
    assert len(rec.calls) == 1
    assert loop.stop()


def test_stop_before_start_returns_true() -> None:
    """stop() on a loop never started returns True at once and run_due is never called."""
    calls: list[int] = []
    loop = Loop(lambda now: calls.append(now), name='never started', on_error=lambda exc: False)
    t0 = time.monotonic()
    assert loop.stop()
    assert time.monotonic() - t0 < SLACK_S
    assert not loop.running
    assert calls == []
