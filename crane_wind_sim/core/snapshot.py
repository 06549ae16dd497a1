"""What the simulation shows after a tick: one record of NumPy structured dtype TICK, and Snapshot.

A TICK record holds the state the kernel carries from tick to tick (the load's state vector, the
joints, the integrator's next step), the inputs that acted over the tick, and what follows from
them (tension, rope force, hook, boom tip, wind and its force, Bryant angles, ...; the outrigger
reactions and the tipping margin, NaN unless stability.enabled). The load's
position, velocity, orientation and angular velocity are named views into its state vector, so the
state is held once. With a hook block (core/hook.py) its position and velocity follow the load's
state vector (hook_state, zero without one), so that the two are one state of 19 floats; the sling's
tension is sling_tension and its force on the load sling_force (zero without one). All fields are
float64: a block of records is also a plain (n, TICK_FLOATS) float array, which the compiled
kernel fills by the offsets FLOAT_OFFSET gives (kernel.py) and the CDR packers read by field name
(cdr.py). Outside the kernel, fields are read by name:
``records['tension']``, or as a Snapshot.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .load import STATE_SIZE

Vec3 = tuple[float, float, float]

_STORED: tuple[tuple[str, int], ...] = (
    ('state', STATE_SIZE),
    ('hook_state', 6),
    ('joint_positions', 4),
    ('joint_velocities', 4),
    ('joint_accelerations', 4),
    ('step', 1),
    ('applied_wind', 3),
    ('bryant_angles', 3),
    ('tension', 1),
    ('rope_force', 3),
    ('hook', 3),
    ('boom_tip', 3),
    ('wind', 3),
    ('wind_force', 3),
    ('effective_area', 1),
    ('constraint_error', 1),
    ('slack', 1),
    ('body_velocity', 3),
    ('sling_tension', 1),
    ('sling_force', 3),
    ('base_position', 3),
    ('base_velocity', 3),
    ('base_acceleration', 3),
    ('base_time', 1),
    ('outrigger_reactions', 4),
    ('tipping_margin', 1),
)
"""The record's fields in memory order, with their number of floats."""

_STATE_VIEWS: tuple[tuple[str, int, int], ...] = (
    ('position', 0, 3), ('velocity', 3, 3), ('orientation', 6, 4), ('angular_velocity', 10, 3),
    ('hook_position', 13, 3), ('hook_velocity', 16, 3),
)
"""Named views into the state vector (load.py's layout, then hook.py's): name, first float, floats."""


def _dtype() -> tuple[np.dtype, dict[str, tuple[int, int]]]:
    names, formats, offsets = [], [], []
    floats: dict[str, tuple[int, int]] = {}
    at = 0
    for name, n in _STORED:
        floats[name] = (at, n)
        at += n
    for name, first, n in _STATE_VIEWS:
        floats[name] = (floats['state'][0] + first, n)
    for name, (first, n) in floats.items():
        names.append(name)
        formats.append(np.float64 if n == 1 else (np.float64, (n,)))
        offsets.append(8 * first)
    dtype = np.dtype({'names': names, 'formats': formats, 'offsets': offsets, 'itemsize': 8 * at})
    return dtype, floats


TICK, FLOAT_OFFSET = _dtype()
"""The record's dtype, and per field its first float and number of floats."""
TICK_FLOATS = TICK.itemsize // 8
"""Floats in a record."""


def empty_records(n: int) -> np.ndarray:
    """Return n records as an (n, TICK_FLOATS) float array, NaN (what the kernel has not filled)."""
    return np.full((n, TICK_FLOATS), np.nan)


def records(rows: np.ndarray) -> np.ndarray:
    """Return float rows (n, TICK_FLOATS) or one row (TICK_FLOATS,) as records of dtype TICK (a view)."""
    return np.ascontiguousarray(rows).view(TICK).reshape(rows.shape[:-1])


def columns(field: str) -> tuple[int, ...]:
    """Return the float columns of a field in a float row (the layout CDR packers read)."""
    first, n = FLOAT_OFFSET[field]
    return tuple(range(first, first + n))


class Snapshot(NamedTuple):
    """Everything the simulation shows at one instant (SI units, world frame unless stated)."""

    time_ns: int
    position: Vec3
    """Centre of mass, m."""
    orientation: tuple[float, float, float, float]
    """Unit quaternion (w, x, y, z), body to world."""
    velocity: Vec3
    """Centre-of-mass velocity, m/s."""
    angular_velocity: Vec3
    """Body frame, rad/s."""
    bryant_angles: Vec3
    """(Psi, theta, Phi), rad."""
    tension: float
    """Rope tension, N (negative: a rigid rope would go slack)."""
    rope_force: Vec3
    """The rope's force on the load, N."""
    hook: Vec3
    """Hook point, m."""
    boom_tip: Vec3
    """The rope's upper end, m."""
    wind: Vec3
    """Air velocity at the load, m/s."""
    wind_force: Vec3
    """Wind force on the load, N."""
    effective_area: float
    """Area projected across the relative wind, m^2."""
    joint_positions: tuple[float, float, float, float]
    joint_velocities: tuple[float, float, float, float]
    constraint_error: float
    """|d| - chi, m (the rope's stretch for the elastic model)."""
    slack: bool
    """The rope is slack (elastic) or would have to push (rigid)."""

    @classmethod
    def of(cls, time_ns: int, row: np.ndarray) -> Snapshot:
        """Return the Snapshot of a float row (TICK_FLOATS,) at time_ns, field by field by name."""
        values = row.tolist()
        fields: list[Any] = [time_ns]
        for name in _SNAPSHOT_FIELDS:
            first, n = FLOAT_OFFSET[name]
            fields.append(tuple(values[first:first + n]) if n > 1 else values[first])
        fields[-1] = fields[-1] != 0.0  # slack
        return cls(*fields)


_SNAPSHOT_FIELDS = Snapshot._fields[1:]
