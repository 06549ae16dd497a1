"""The held inputs and their rules: clamping, holding, staleness (the dead man), and what a tick applies.

The joints' commands and the wind are held from their arrival until the next one. A velocity
command older than inputs.command_timeout falls to zero (the dead man); a wind older than
inputs.wind_timeout is stale and, under wind_stale_policy 'zero', calm. Ages are in integer ns of
sim time; an input exactly timeout old is not yet stale. Inputs.held() is the one place these rules
are applied; input_status(), applied() and the planning of a block of ticks read it. The base
acceleration of a moving base (base.py) is held from its arrival until the next one, with no timeout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from .actuator import HOLD, POSITION, VELOCITY
from .params import JOINT_NAMES, SimParams

Vec3 = tuple[float, float, float]

ABSURD_WIND = 150.0
"""Wind speeds above this (m/s; the strongest gust ever measured is 113 m/s) are refused."""
ABSURD_BASE_ACCELERATION = 100.0
"""Base accelerations above this (m/s^2, about 10 g; a vessel in a storm sees under 1 g) are refused."""

STALE_MARGIN_NS = 1_000
"""How long before its timeout an input is looked at again when planning (far above the rounding of the age)."""

_MODE_NAMES = {HOLD: 'hold', VELOCITY: 'velocity', POSITION: 'position'}


class HeldInputs(NamedTuple):
    """The inputs in force over each of n ticks, as the kernel takes them."""

    modes: np.ndarray
    """(n, 4) int64: HOLD, VELOCITY or POSITION per joint (a stale velocity command is HOLD)."""
    values: np.ndarray
    """(n, 4): commanded velocity or target per joint, clamped to the limits."""
    winds: np.ndarray
    """(n, 3): the wind in force at the anemometer, world frame, m/s (after the stale policy)."""
    bases: np.ndarray | None = None
    """(n, 3): the base acceleration in force, world frame, m/s^2; None: none (a base standing still)."""


class InputStatus(NamedTuple):
    """Ages and states of the held inputs."""

    wind_age: float | None
    """Seconds since the last wind input, None if none yet."""
    wind_stale: bool
    command_modes: tuple[str, ...]
    """Per joint: 'velocity', 'position' or 'hold'."""
    command_stale: tuple[bool, ...]
    """Per joint: a velocity command timed out and fell to zero."""


class Applied(NamedTuple):
    """What a tick feeds the physics: the joints' commands and the wind, as they act.

    Per joint one of velocity and position is a number and the other NaN: a velocity command
    (after clamping; 0 for a joint never commanded or whose velocity command timed out) or a
    position target (after clamping). The wind is the held one after the stale policy, at the
    anemometer (before the height profile), world frame, m/s.
    """

    velocity: tuple[float, ...]
    position: tuple[float, ...]
    wind: Vec3
    base: Vec3 = (0.0, 0.0, 0.0)
    """The base acceleration in force, world frame, m/s^2 (a moving base, base.py)."""

    def __repr__(self) -> str:
        """Return the repr, without the base while it is (0, 0, 0) (as before there was a base)."""
        text = f'Applied(velocity={self.velocity!r}, position={self.position!r}, wind={self.wind!r}'
        return text + (f', base={self.base!r})' if any(self.base) else ')')

    def same_base(self, other: Applied | None) -> bool:
        """Tell whether other holds the same base acceleration."""
        return other is not None and _same(self.base, other.base)

    def same_commands(self, other: Applied | None) -> bool:
        """Tell whether other holds the same joint commands (NaN equal to NaN)."""
        return other is not None and _same(self.velocity, other.velocity) and _same(self.position, other.position)

    def same_wind(self, other: Applied | None) -> bool:
        """Tell whether other holds the same wind."""
        return other is not None and _same(self.wind, other.wind)

    def same_as(self, other: Applied | None) -> bool:
        """Tell whether other holds the same numbers (NaN equal to NaN)."""
        return self.same_commands(other) and self.same_wind(other) and self.same_base(other)

    def arrays(self) -> tuple[list[int], list[float]]:
        """Return the kernel's modes and values of these inputs (a velocity of 0 plans as HOLD does)."""
        modes: list[int] = []
        values: list[float] = []
        for command, target in zip(self.velocity, self.position):
            if math.isfinite(target):
                modes.append(POSITION)
                values.append(target)
            else:
                modes.append(VELOCITY)
                values.append(command)
        return modes, values


def _same(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b))


def check_wind(velocity: Vec3, *, what: str, speed_of: str) -> Vec3:
    """Return velocity if it is finite and not absurd.

    Raises:
        InputError: A component is not finite (the message names what), or the speed is above
            ABSURD_WIND (the message names speed_of).
    """
    check_finite(what, velocity)
    speed = math.hypot(*velocity)
    if speed > ABSURD_WIND:
        msg = f'{speed_of} speed {speed:.6g} m/s is absurd (limit {ABSURD_WIND:g} m/s)'
        raise InputError(msg)
    return velocity


def check_applied(applied: Applied) -> Applied:
    """Return applied if the physics can take it.

    Raises:
        InputError: A joint has not exactly one of a finite velocity and a finite position,
            or the wind is not finite or absurd; the message names which.
    """
    if len(applied.velocity) != len(JOINT_NAMES) or len(applied.position) != len(JOINT_NAMES):
        msg = (
            f'applied inputs need {len(JOINT_NAMES)} velocities and positions'
            f' ({", ".join(JOINT_NAMES)}), got {len(applied.velocity)} and {len(applied.position)}'
        )
        raise InputError(msg)
    for name, v, x in zip(JOINT_NAMES, applied.velocity, applied.position):
        if math.isfinite(v) == math.isfinite(x) or math.isinf(v) or math.isinf(x):
            msg = f'applied {name}: velocity {v!r} and position {x!r}; exactly one must be finite'
            raise InputError(msg)
    check_wind(applied.wind, what='applied wind', speed_of='applied wind')
    check_base_acceleration(applied.base, what='applied base acceleration')
    return applied


def check_base_acceleration(acceleration: Vec3, *, what: str) -> Vec3:
    """Return acceleration if it is finite and not absurd.

    Raises:
        InputError: A component is not finite, or the magnitude is above ABSURD_BASE_ACCELERATION.
    """
    check_finite(what, acceleration)
    size = math.hypot(*acceleration)
    if size > ABSURD_BASE_ACCELERATION:
        msg = f'{what} {size:.6g} m/s^2 is absurd (limit {ABSURD_BASE_ACCELERATION:g} m/s^2)'
        raise InputError(msg)
    return acceleration


def check_finite(what: str, values: tuple[float, ...]) -> None:
    """Raise InputError naming what if a value is not finite."""
    for v in values:
        if not math.isfinite(v):
            msg = f'{what} is not finite: {list(values)!r}'
            raise InputError(msg)


_JOINT_INDEX = {name: j for j, name in enumerate(JOINT_NAMES)}


def joint_index(joint: int | str) -> int:
    """Return the index of a joint given by name or index.

    Raises:
        InputError: The joint is unknown.
    """
    if isinstance(joint, str):
        j = _JOINT_INDEX.get(joint)
        if j is None:
            msg = f'unknown joint {joint!r} (known: {", ".join(JOINT_NAMES)})'
            raise InputError(msg)
        return j
    if not 0 <= joint < len(JOINT_NAMES):
        msg = f'joint index {joint} out of range 0..{len(JOINT_NAMES) - 1}'
        raise InputError(msg)
    return joint


def _stale(now_ns: int, since_ns: int, timeout: float) -> bool:
    """Tell whether an input held since since_ns is stale at now_ns (timeout 0: never).

    Ages are compared in integer ns: an input exactly timeout old is not yet stale.
    """
    return timeout > 0.0 and now_ns - since_ns > round(timeout * 1e9)


@dataclass
class _Command:
    mode: int = HOLD
    value: float = 0.0
    time_ns: int = 0


class Held(NamedTuple):
    """What Inputs.held() finds in force at one instant."""

    modes: list[int]
    """Per joint HOLD, VELOCITY or POSITION as the kernel takes them (a stale velocity command HOLD)."""
    values: list[float]
    wind: Vec3
    """After the stale policy."""
    wind_stale: bool
    command_stale: list[bool]
    recheck: int | None
    """A time (ns) before which no held input goes stale; None: not before a new input."""
    base: Vec3 = (0.0, 0.0, 0.0)
    """The base acceleration, m/s^2."""


class Inputs:
    """The joints' commands and the wind, held from their arrival, with their times."""

    def __init__(self, params: SimParams) -> None:
        """Hold nothing yet: every joint holds, no wind (calm)."""
        self.params = params
        self._commands = [_Command() for _ in JOINT_NAMES]
        self._wind: Vec3 = (0.0, 0.0, 0.0)
        self._wind_time_ns: int | None = None
        self._base: Vec3 = (0.0, 0.0, 0.0)
        self.count = 0
        """Inputs set so far (what tells a plan or a cache that something changed)."""

    def set_wind(self, velocity: Vec3, now_ns: int) -> None:
        """Hold a wind vector measured at the anemometer (see Simulation.set_wind)."""
        vel = (float(velocity[0]), float(velocity[1]), float(velocity[2]))
        self._wind = check_wind(vel, what='wind velocity', speed_of='wind')
        self._wind_time_ns = now_ns
        self.count += 1

    def set_base_acceleration(self, acceleration: Vec3) -> None:
        """Hold a base acceleration, world frame, m/s^2 (see Simulation.set_base_acceleration)."""
        acc = (float(acceleration[0]), float(acceleration[1]), float(acceleration[2]))
        self._base = check_base_acceleration(acc, what='base acceleration')
        self.count += 1

    def command(self, j: int, mode: int, value: float, now_ns: int) -> float:
        """Hold joint j's velocity command or position target, clamped; return it as held."""
        value = float(value)
        if not math.isfinite(value):  # the text only when it is needed: this runs for every command
            check_finite(f'{JOINT_NAMES[j]} {_MODE_NAMES[mode]} command', (value,))
        lim = self.params.crane.limits[j]
        if mode == VELOCITY:
            clamped = min(lim.max_velocity, max(-lim.max_velocity, value))
        else:
            clamped = min(lim.max, max(lim.min, value))
        self._commands[j] = _Command(mode, clamped, now_ns)
        self.count += 1
        return clamped

    def held(self, now_ns: int) -> Held:
        """Return what is in force at now_ns: the rules of holding, staleness and the stale policy."""
        inputs = self.params.inputs
        timeout = inputs.command_timeout
        recheck: int | None = None
        modes: list[int] = []
        values: list[float] = []
        stale: list[bool] = []
        for cmd in self._commands:
            mode = cmd.mode
            old = False
            if mode == VELOCITY:
                old = _stale(now_ns, cmd.time_ns, timeout)
                if old:
                    mode = HOLD
                elif timeout > 0.0:
                    at = cmd.time_ns + math.floor(timeout * 1e9) - STALE_MARGIN_NS
                    recheck = at if recheck is None else min(recheck, at)
            modes.append(mode)
            values.append(cmd.value)
            stale.append(old)
        wind = self._wind
        timeout = inputs.wind_timeout
        if self._wind_time_ns is None:
            wind_stale = timeout > 0.0
        else:
            wind_stale = _stale(now_ns, self._wind_time_ns, timeout)
            if timeout > 0.0 and not wind_stale:
                at = self._wind_time_ns + math.floor(timeout * 1e9) - STALE_MARGIN_NS
                recheck = at if recheck is None else min(recheck, at)
        if wind_stale and inputs.wind_stale_policy == 'zero':
            wind = (0.0, 0.0, 0.0)
        return Held(modes, values, wind, wind_stale, stale, recheck, self._base)

    def status(self, now_ns: int) -> InputStatus:
        """Return the ages and states of the held inputs at now_ns."""
        held = self.held(now_ns)
        age = None if self._wind_time_ns is None else (now_ns - self._wind_time_ns) * 1e-9
        return InputStatus(age, held.wind_stale, tuple(_MODE_NAMES[c.mode] for c in self._commands),
                           tuple(held.command_stale))

    @staticmethod
    def applied_of(held: Held) -> Applied:
        """Return the Applied of what is held."""
        velocity = tuple(math.nan if m == POSITION else v if m == VELOCITY else 0.0
                         for m, v in zip(held.modes, held.values))
        position = tuple(v if m == POSITION else math.nan for m, v in zip(held.modes, held.values))
        return Applied(velocity, position, held.wind, held.base)

