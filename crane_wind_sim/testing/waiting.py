"""What the kit's waits raise: KitError when something failed, AssertionError when it took too long."""

from __future__ import annotations

from collections.abc import Callable

from ..ros import launch
from ..ros.launch import LaunchError, LaunchTimeout

KitError = LaunchError
"""The simulator or a process of a test did not start or behave (the message says how)."""


def wait_for(condition: Callable[[], bool], spin: Callable[[], None], *, timeout: float, what: str) -> None:
    """Call spin until condition() holds.

    Raises:
        AssertionError: Not within timeout seconds (wall time), a test failure; the message names what.
    """
    try:
        launch.wait_for(condition, spin, timeout=timeout, what=what)
    except LaunchTimeout as exc:
        raise AssertionError(str(exc)) from None
