"""Processes seen through Linux's /proc, for the tests of what outlives what; waiting with deadlines."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import pytest


def living(pids: set[int]) -> set[int]:
    """Return those of pids that still run (not gone, not zombies)."""
    alive = set()
    for pid in pids:
        try:
            state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state != 'Z':
            alive.add(pid)
    return alive


def alive(pid: int) -> bool:
    """Tell whether pid runs (exists and is no zombie)."""
    return bool(living({pid}))


def descendants(pid: int) -> set[int]:
    """Return the pids of pid's living children, their children and so on."""
    parent_of = {}
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                parent_of[int(entry.name)] = int((entry / 'stat').read_text().rsplit(')', 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    found: set[int] = set()
    frontier = {pid}
    while frontier:
        frontier = {p for p, parent in parent_of.items() if parent in frontier} - found
        found |= frontier
    return living(found)


def wait_until(condition: Callable[[], object], *, timeout: float, what: str,
               why: Callable[[], str] | None = None) -> None:
    """Wait until condition() is true; fail naming what (and why(), if given) after timeout s."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f'not within {timeout:g} s: {what}' + (f'\n{why()}' if why else ''))
        time.sleep(0.02)
