"""The node's start says it is compiling the core only when it is: not when a loaded machine makes it slow."""

from __future__ import annotations

import threading

import pytest

from crane_wind_sim import precompile


def test_the_tick_is_found_in_the_cache_once_compiled() -> None:
    """After a compile of the live tick (or its load from the cache) numba's index holds it for this source."""
    precompile.warm()
    assert precompile.tick_cached() is True


@pytest.mark.parametrize('cached', [False, None])
def test_a_start_that_compiles_says_so(cached: bool | None, monkeypatch: pytest.MonkeyPatch) -> None:
    """Not in the cache (or not known): the notice comes once the start has taken after_s."""
    monkeypatch.setattr(precompile, 'tick_cached', lambda: cached)
    said = threading.Event()
    with precompile.noticing(lambda text: said.set(), after_s=0.05) as elapsed:
        assert said.wait(timeout=10.0), 'no notice from a start that compiles'
    assert elapsed() >= 0.05


def test_a_slow_start_from_the_cache_says_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """In the cache: no notice, however long the start takes (a window well past after_s), and no time to log."""
    monkeypatch.setattr(precompile, 'tick_cached', lambda: True)
    said = threading.Event()
    with precompile.noticing(lambda text: said.set(), after_s=0.01) as elapsed:
        assert not said.wait(timeout=0.3)
    assert elapsed() == 0.0
