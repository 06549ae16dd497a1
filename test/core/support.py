"""Builders shared by the core's tests."""

from __future__ import annotations

import numpy as np

from crane_wind_sim.core import (
    AeroParams,
    BaseParams,
    CraneParams,
    InitialParams,
    InputParams,
    IntegratorParams,
    LoadParams,
    RopeParams,
    SimParams,
    Simulation,
)

G = 9.81


def params(
    *,
    mass: float = 10.0,
    size: tuple[float, float, float] = (0.4, 0.3, 0.2),
    hook: tuple[float, float, float] | None = (0.0, 0.0, 0.0),
    length: float = 2.0,
    rope_angles: tuple[float, float] = (0.0, 0.0),
    bryant: tuple[float, float, float] = (0.0, 0.0, 0.0),
    omega: tuple[float, float, float] = (0.0, 0.0, 0.0),
    rate_hz: float = 100.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    cd: float = 0.0,
    relative: bool = False,
    luff: float = 0.0,
    model: str = 'rigid',
    damping: float = 1.0e5,
    command_timeout: float = 0.0,
    base: BaseParams | None = None,
    **crane: float,
) -> SimParams:
    """Return parameters of a small test rig: a horizontal jib whose tip holds still unless moved."""
    return SimParams(
        load=LoadParams(mass=mass, size=size, hook_offset=hook, drag_coefficient=cd),
        rope=RopeParams(length=length, model=model, damping=damping),  # type: ignore[arg-type]
        aero=AeroParams(relative_velocity=relative),
        crane=CraneParams(initial_luff=luff, **crane),
        initial=InitialParams(rope_angles=rope_angles, bryant_angles=bryant, angular_velocity=omega),
        integrator=IntegratorParams(rate_hz=rate_hz, rtol=rtol, atol=atol),
        inputs=InputParams(command_timeout=command_timeout, wind_timeout=0.0),
        gravity=G,
        base=BaseParams() if base is None else base,
    )


def record(sim: Simulation, seconds: float) -> dict[str, np.ndarray]:
    """Step sim for seconds and return arrays of time, position, velocity, tension and tip."""
    n = round(seconds * sim.params.integrator.rate_hz)
    rows = [sim.snapshot()] + [sim.step() for _ in range(n)]
    return {
        't': np.array([s.time_ns * 1e-9 for s in rows]),
        'p': np.array([s.position for s in rows]),
        'v': np.array([s.velocity for s in rows]),
        'T': np.array([s.tension for s in rows]),
        'tip': np.array([s.boom_tip for s in rows]),
        'q': np.array([s.joint_positions for s in rows]),
        'qd': np.array([s.joint_velocities for s in rows]),
        'err': np.array([s.constraint_error for s in rows]),
    }


def crossings(t: np.ndarray, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Return the times where x crosses zero upwards, refined by a Newton step with v."""
    idx = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    return np.array([t[i] - x[i] / v[i] if v[i] != 0 else t[i] for i in idx])


def swing_angle(tip: np.ndarray, p: np.ndarray, axis: int) -> np.ndarray:
    """Return the rope angle from vertical in the plane of world axis (0: x-z, 1: y-z)."""
    d = p - tip
    return np.arctan2(d[:, axis], -d[:, 2])


def period(t: np.ndarray, x: np.ndarray, v: np.ndarray) -> float:
    """Return the mean period of upward zero crossings."""
    c = crossings(t, x, v)
    return float((c[-1] - c[0]) / (len(c) - 1))


__all__ = ['G', 'crossings', 'params', 'period', 'record', 'swing_angle']
