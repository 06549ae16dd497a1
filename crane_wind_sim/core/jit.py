"""Compilation of the hot numerical functions with numba, when it is installed.

The functions decorated here are plain Python; numba compiles them to machine code on first use
and caches the result beside the module. Without numba, or with CRANE_WIND_SIM_NO_JIT=1 in the
environment, they run as Python: the same results, about fifty times slower.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar('F', bound=Callable[..., Any])

try:
    if os.environ.get('CRANE_WIND_SIM_NO_JIT'):
        raise ImportError
    from numba import njit as _njit
    from numba.core.registry import CPUDispatcher as _Dispatcher
except ImportError:  # pragma: no cover - exercised with CRANE_WIND_SIM_NO_JIT=1
    _njit = None  # type: ignore[assignment]
    _Dispatcher = ()  # type: ignore[assignment,misc]

ENABLED = _njit is not None
"""Whether numba compiles the decorated functions."""


def jit(fn: F) -> F:
    """Return fn compiled by numba (cached on disk), or fn itself without numba."""
    if _njit is None:
        return fn
    return _njit(cache=True, nogil=True)(fn)  # type: ignore[return-value]


def is_compiled(fn: object) -> bool:
    """Return whether fn is a numba-compiled function."""
    return ENABLED and isinstance(fn, _Dispatcher)
