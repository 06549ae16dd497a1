"""Tests of the hook block and the sling (core/hook.py): statics, modes, invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_wind_sim.core.batch import Batch
from crane_wind_sim.core.hook import HOOKED_STATE_SIZE, hook_energy
from crane_wind_sim.core.params import HookParams, InitialParams, LoadParams, RopeParams, SimParams
from crane_wind_sim.core.rotation import quat_to_matrix
from crane_wind_sim.core.simulation import Simulation
from crane_wind_sim.core.snapshot import records
from crane_wind_sim.core.stepper import integrate
from crane_wind_sim.design.linear import linearize
from crane_wind_sim.errors import ParameterError

G = 9.81


def _params(**hook: float) -> SimParams:
    return SimParams(hook=HookParams(**{'mass': 150.0, 'sling_length': 2.0, **hook}))


def test_static_tensions() -> None:
    """At rest the rope carries (m_hook + m_load) g and the sling m_load g."""
    params = _params()
    sim = Simulation(params)
    rec = sim.advance(100).records()
    m = params.load.mass
    assert_allclose(rec['tension'][-1], (150.0 + m) * G, rtol=1e-12)
    assert_allclose(rec['sling_tension'][-1], m * G, rtol=1e-12)
    assert_allclose(rec['hook'][-1], rec['hook_position'][-1], atol=1e-12)
    assert_allclose(rec['hook_position'][-1] - rec['boom_tip'][-1], (0.0, 0.0, -params.rope.length), atol=1e-12)
    assert not rec['slack'].any()


def test_double_pendulum_modes() -> None:
    """A load of negligible size gives the two-mass double pendulum's planar modes (linearize)."""
    m1, m2, l1, l2 = 150.0, 1200.0, 3.0, 2.0
    params = SimParams(hook=HookParams(mass=m1, sling_length=l2),
                       load=LoadParams(mass=m2, size=(0.01, 0.01, 0.01), hook_offset=(0.0, 0.0, 0.0)))
    m, length = m1 + m2, l1 + l2
    root = math.sqrt(m * (m * length**2 - 4.0 * m1 * l1 * l2))
    expected = [math.sqrt(G * (m * length + s * root) / (2.0 * m1 * l1 * l2)) for s in (-1.0, 1.0)]
    got = np.sort(np.abs(np.linalg.eigvals(linearize(params).A).imag))
    got = got[got > 1e-6]
    assert got.size == 8  # two modes, two planes, +-i w
    assert_allclose(got[::4], expected, rtol=1e-6)
    assert_allclose(got, np.repeat(expected, 4), rtol=1e-6)


def _planar_modes(m1: float, l1: float, m2: float, l2: float, h: float, inertia: float) -> np.ndarray:
    """Return the planar small-angle modes of hook, sling and box (Lagrange, written out), rad/s.

    Coordinates: rope angle, sling angle, box tilt. The centre of mass lies h below the sling's end:
    x_hook = l1 a, x_com = l1 a + l2 b + h c; T = (m1 x_hook'^2 + m2 x_com'^2 + I c'^2) / 2,
    V = g ((m1 + m2) l1 a^2 + m2 l2 b^2 + m2 h c^2) / 2.
    """
    arm = np.array((l1, l2, h))
    mass = m1 * np.outer((l1, 0.0, 0.0), (l1, 0.0, 0.0)) + m2 * np.outer(arm, arm) + np.diag((0.0, 0.0, inertia))
    stiff = G * np.diag(((m1 + m2) * l1, m2 * l2, m2 * h))
    return np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(mass, stiff)).real))


def test_rigid_body_modes() -> None:
    """A real box below the hook: linearize gives the three planar modes of each plane."""
    params = _params()
    load = params.load
    a, b, c = load.size
    jx, jy, _ = load.principal_inertia
    h = load.hook_offset[2]  # type: ignore[index]
    got = np.sort(np.abs(np.linalg.eigvals(linearize(params).A).imag))
    got = np.unique(np.round(got[got > 1e-6], 6))
    xz = _planar_modes(150.0, params.rope.length, load.mass, 2.0, h, jy)
    yz = _planar_modes(150.0, params.rope.length, load.mass, 2.0, h, jx)
    assert_allclose(got, np.sort(np.concatenate((xz, yz))), rtol=1e-6)
    assert a != b  # the planes differ


def test_energy_and_constraints() -> None:
    """Fixed tip, no wind: the energy of hook and load is conserved and the rope and sling keep their lengths."""
    params = SimParams(hook=HookParams(mass=150.0, sling_length=2.0), rope=RopeParams(length=3.0),
                       initial=InitialParams(rope_angles=(0.2, -0.15), bryant_angles=(0.1, 0.05, 0.3)))
    sim = Simulation(params)
    model = sim.model

    def energy(row: np.ndarray) -> float:
        rec = records(row)
        y = np.concatenate((rec['state'], rec['hook_state']))
        return model.energy(y[:13]) + hook_energy(y, 150.0, G)

    e0 = energy(sim.snapshot_row())
    rows = sim.advance(2000).rows
    drift = max(abs(energy(r) - e0) for r in rows[::50])
    assert drift < 1e-6 * 1350.0 * G  # J
    rec = sim.advance(1).records()
    tip, hook = rec['boom_tip'][0], rec['hook_position'][0]
    assert abs(np.linalg.norm(hook - tip) - 3.0) < 1e-9
    r = rec['orientation'][0]
    point = rec['position'][0] + np.array(quat_to_matrix(tuple(r))) @ np.array(params.load.hook_offset)
    assert abs(np.linalg.norm(point - hook) - 2.0) < 1e-9


def test_off_by_default() -> None:
    """Without a hook block the record's hook state and sling tension are zero."""
    rec = Simulation(SimParams()).advance(3).records()
    assert not rec['hook_state'].any()
    assert not rec['sling_tension'].any()
    assert HOOKED_STATE_SIZE == 19


def test_refused_where_not_carried() -> None:
    """The batch and the reference integrators refuse a hook block."""
    with pytest.raises(ParameterError, match='hook.mass'):
        Batch(_params(), 2)
    with pytest.raises(ParameterError, match='hook.mass'):
        Simulation(_params(), integrator=lambda *args: integrate(*args))
