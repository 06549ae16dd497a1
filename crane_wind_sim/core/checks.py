"""Checks of parameter values, shared by the core's parameter records: each names the value it refuses."""

from __future__ import annotations

import math

from ..errors import ParameterError


def finite(name: str, value: float) -> float:
    """Return value as a float; refuse NaN and infinities."""
    value = float(value)
    if not math.isfinite(value):
        msg = f'{name} must be finite, got {value!r}'
        raise ParameterError(msg)
    return value


def positive(name: str, value: float) -> float:
    """Return value if finite and > 0."""
    value = finite(name, value)
    if value <= 0.0:
        msg = f'{name} must be positive, got {value!r}'
        raise ParameterError(msg)
    return value


def non_negative(name: str, value: float) -> float:
    """Return value if finite and >= 0."""
    value = finite(name, value)
    if value < 0.0:
        msg = f'{name} must not be negative, got {value!r}'
        raise ParameterError(msg)
    return value


def vector(name: str, value: object, length: int) -> tuple[float, ...]:
    """Return value as a tuple of length finite floats."""
    try:
        items = tuple(float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        msg = f'{name} must be a list of {length} numbers, got {value!r}'
        raise ParameterError(msg) from None
    if len(items) != length:
        msg = f'{name} must have {length} elements, got {len(items)}: {list(items)!r}'
        raise ParameterError(msg)
    for i, v in enumerate(items):
        finite(f'{name}[{i}]', v)
    return items


def choice(name: str, value: str, choices: tuple[str, ...]) -> str:
    """Return value if it is one of choices."""
    if value not in choices:
        msg = f'{name} must be one of {", ".join(choices)}, got {value!r}'
        raise ParameterError(msg)
    return value


LARGEST = 1.0e9
"""The largest magnitude number() takes when no bound is given (past it nothing here is physical)."""


class NumberError(ParameterError):
    """A number from outside is not finite or out of range; problem is the message without the name."""

    def __init__(self, name: str, problem: str) -> None:
        super().__init__(f'{name} {problem}' if name else problem)
        self.name = name
        self.problem = problem


def _bound(x: float) -> str:
    """Return x as a range bound reads: 0, 20, 3600, 0.001, 1e4, 1e6, 1e-30."""
    text = f'{x:g}'
    if abs(x) >= 1.0e4 and float(f'{x:.0e}') == x:
        text = f'{x:.0e}'
    return text.replace('e+0', 'e').replace('e+', 'e').replace('e-0', 'e-')


def number(
    name: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    smallest: float | None = None,
    integer: bool = False,
    unit: str = '',
) -> float:
    """Return value as a float (an int if integer) if it is a finite number within its range.

    The one check of the numbers that come from outside: command-line options, options records,
    sweep specs. A missing bound is +-LARGEST, so 1e300 is refused everywhere.

    Args:
        name: What the number is, as its user wrote it (--flush-interval, load.mass).
        value: The number (bools are refused).
        low: Lowest value (-LARGEST if None); excluded with low_open.
        high: Highest value (LARGEST if None).
        low_open: The range is (low, high] instead of [low, high].
        smallest: The smallest magnitude but 0: 0 stays allowed, 1e-300 is refused.
        integer: The number must be a whole number; an int is returned.
        unit: Appended to the range in the message (' s', ' Hz').

    Raises:
        NumberError: Not a number, not finite, out of range or too small; the message names it.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise NumberError(name, f'must be a number, got {value!r}')
    if integer and isinstance(value, float) and not value.is_integer():
        raise NumberError(name, f'must be a whole number, got {value!r}')
    x = float(value) if not integer else value
    if not math.isfinite(x):
        raise NumberError(name, f'must be finite, got {float(value)!r}')
    lo = -LARGEST if low is None else low
    hi = LARGEST if high is None else high
    if x < lo or x > hi or (low_open and x == lo):
        interval = f'{"(" if low_open else "["}{_bound(lo)}, {_bound(hi)}]{unit}'
        raise NumberError(name, f'must be in {interval}, got {value!r}')
    if smallest is not None and x != 0 and abs(x) < smallest:
        zero = lo <= 0.0 <= hi and not (low_open and lo == 0.0)
        size = ' in magnitude' if lo < 0.0 else ''
        least = f'{"0 or " if zero else ""}at least {_bound(smallest)}{unit}{size}'
        raise NumberError(name, f'must be {least}, got {value!r}')
    return int(x) if integer else float(x)
