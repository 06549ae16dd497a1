"""Tests of the wind on the rope (core/rope_drag.py): the lumped end forces and the steady angle they give."""

from __future__ import annotations

import math

import numpy as np
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from crane_wind_sim.core.params import HookParams, InitialParams, LoadParams, RopeParams, SimParams
from crane_wind_sim.core.rope_drag import rope_drag
from crane_wind_sim.core.simulation import Simulation
from crane_wind_sim.core.snapshot import records

G = 9.81
RHO = 1.225
WIND = 15.0
LENGTH = 20.0
CD_D = 1.2 * 0.05  # C_D,rope D, m


def test_uniform_wind_on_a_still_rope_splits_in_halves() -> None:
    """A uniform wind across a still rope: each end carries w L / 2, w = rho C_D D W^2 / 2."""
    low, top = rope_drag((0.0, 0.0, 10.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                         np.array((WIND, 0.0, 0.0)), 0.5 * RHO * CD_D, False, False, 10.0, 0.14)
    half = 0.5 * 10.0 * 0.5 * RHO * CD_D * WIND**2
    assert_allclose(low, (half, 0.0, 0.0), rtol=1e-14)
    assert_allclose(top, (half, 0.0, 0.0), rtol=1e-14)


def _lower_share(theta: float) -> tuple[float, float]:
    """The lower end's share of the rope's drag at rope angle theta (towards +x): (F_x, F_z), by hand.

    Across the rope u = (sin t, 0, -cos t) the wind W e_x leaves v_n = W cos t (cos t, 0, sin t), so
    w = rho C_D D W^2 cos^2 t (cos t, 0, sin t) / 2, uniform; the lower end takes w L / 2.
    """
    k = 0.25 * LENGTH * RHO * CD_D * (WIND * math.cos(theta)) ** 2
    return k * math.cos(theta), k * math.sin(theta)


def _steady_angle(params: SimParams, theta: float) -> float:
    """Start at the rope angle theta in the steady wind; return the rope's angle after 3 s."""
    params = SimParams(load=params.load, rope=params.rope, hook=params.hook,
                       initial=InitialParams(rope_angles=(0.0, -theta)))
    sim = Simulation(params)
    rec = sim.advance(300, lambda _k: sim.set_wind((WIND, 0.0, 0.0))).records()
    d = rec['hook'] - rec['boom_tip']
    angles = np.arctan2(d[:, 0], -d[:, 2])
    assert np.ptp(angles) < 1e-7  # it stays there: a balance
    return float(angles[-1])


def test_steady_angle_of_the_rope_holding_the_load() -> None:
    """No hook block: tan(theta) = (F_w + F_Ex) / (m g - F_Ez), the load's drag and the rope's share."""
    load = LoadParams(hook_offset=(0.0, 0.0, 0.0))  # no torque: the load stays level
    params = SimParams(load=load, rope=RopeParams(length=LENGTH, diameter=0.05, drag_coefficient=1.2))
    a, b, c = load.size
    f_w = 0.5 * RHO * load.drag_coefficient * b * c * WIND**2
    mg = load.mass * G

    def balance(t: float) -> float:
        fx, fz = _lower_share(t)
        return math.tan(t) - (f_w + fx) / (mg - fz)

    theta = brentq(balance, 0.0, 1.0, xtol=1e-15)
    assert theta > math.atan(f_w / mg) * 1.02  # the rope's wind matters here
    assert_allclose(_steady_angle(params, theta), theta, rtol=1e-9)


def test_steady_angles_with_the_hook_block() -> None:
    """Hook block: the sling at atan(F_w / m g); the rope at the balance of both bodies with the hook's drag."""
    load = LoadParams(hook_offset=(0.0, 0.0, 0.0))
    m_h, area_h = 300.0, 0.8
    params = SimParams(load=load, rope=RopeParams(length=LENGTH, diameter=0.05, drag_coefficient=1.2),
                       hook=HookParams(mass=m_h, drag_area=area_h, sling_length=2.0))
    a, b, c = load.size
    f_w = 0.5 * RHO * load.drag_coefficient * b * c * WIND**2
    f_h = 0.5 * RHO * area_h * WIND**2

    def balance(t: float) -> float:
        fx, fz = _lower_share(t)
        return math.tan(t) - (f_w + f_h + fx) / ((load.mass + m_h) * G - fz)

    theta = brentq(balance, 0.0, 1.0, xtol=1e-15)
    phi = math.atan(f_w / (load.mass * G))  # the sling leaves the hook at this angle
    rows = _hung(params, theta, phi)
    d1 = rows['hook_position'] - rows['boom_tip']
    d2 = rows['position'] - rows['hook_position']
    assert_allclose(np.arctan2(d1[:, 0], -d1[:, 2]), theta, rtol=1e-9)
    assert_allclose(np.arctan2(d2[:, 0], -d2[:, 2]), phi, rtol=1e-9)


def _hung(params: SimParams, theta: float, phi: float) -> np.ndarray:
    """Run 3 s from the rope at theta and the sling at phi, in the steady wind; return the records."""
    sim = Simulation(SimParams(load=params.load, rope=params.rope, hook=params.hook,
                               initial=InitialParams(rope_angles=(0.0, -theta))))
    rec = records(sim._rec)  # the state placed by hand
    hook = rec['hook_position'].copy()
    rec['position'] = hook + params.hook.sling_length * np.array((math.sin(phi), 0.0, -math.cos(phi)))
    rec['velocity'] = 0.0
    return sim.advance(300, lambda _k: sim.set_wind((WIND, 0.0, 0.0))).records()
