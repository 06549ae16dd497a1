"""Outrigger reactions and the tipping margin (core/stability.py) against statics written out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_wind_sim import config
from crane_wind_sim.core import ParameterError, Simulation
from crane_wind_sim.core import stability as st
from crane_wind_sim.core.snapshot import records

G = 9.81
A, B = 2.5, 2.0
"""Half the pads' spread along x and y: pads at (+-A, +-B), counter-clockwise from (A, B)."""
MC, MS, MB = 12000.0, 6000.0, 1500.0
XS, ZS, FRACTION = -1.0, 1.5, 0.5
R0, Z0 = 1.25, 1.55


def _values(**changes: object) -> dict:
    values = config.resolve()
    values.update({
        'stability.enabled': True, 'stability.carrier.mass': MC, 'stability.carrier.centre_of_mass': [0.0, 0.0, 1.0],
        'stability.superstructure.mass': MS, 'stability.superstructure.centre_of_mass': [XS, 0.0, ZS],
        'stability.boom.mass': MB, 'stability.boom.centre_fraction': FRACTION,
        'stability.pads.x': [A, -A, -A, A], 'stability.pads.y': [B, B, -B, -B],
        'crane.pivot_radius': R0, 'crane.pivot_height': Z0, **changes,
    })
    return values


def _consts(**changes: object) -> np.ndarray:
    return st.consts(config.to_sim_params(_values(**changes)))


def _tip(q: tuple[float, ...]) -> np.ndarray:
    rho = R0 + q[1] * math.cos(q[2])
    return np.array([rho * math.cos(q[0]), rho * math.sin(q[0]), Z0 + q[1] * math.sin(q[2])])


def _solve(c: np.ndarray, q: tuple[float, ...], rope_force: np.ndarray) -> tuple[np.ndarray, bool, float]:
    out = np.empty(4)
    q_arr = np.array(q)
    stands = st.reactions(c, q_arr, rope_force, _tip(q), out)
    return out, stands, st.margin(c, q_arr, rope_force, _tip(q))


def test_reactions_balance_forces_and_moments() -> None:
    """The reactions sum to the weight plus the rope's vertical pull and balance both moments, to 1e-9."""
    rng = np.random.default_rng(4)
    pads_x, pads_y = [3.1, -2.4, -2.9, 2.6], [2.3, 2.6, -2.1, -2.5]
    c = _consts(**{'stability.pads.x': pads_x, 'stability.pads.y': pads_y,
                   'stability.carrier.centre_of_mass': [0.3, -0.2, 1.1]})
    checked = lifted = 0
    for _ in range(200):
        q = (rng.uniform(-math.pi, math.pi), rng.uniform(4.0, 12.0), rng.uniform(0.0, 1.4), 3.0)
        f = np.array([rng.uniform(-3e3, 3e3), rng.uniform(-3e3, 3e3), rng.uniform(0.0, 8e4)])
        r, stands, _ = _solve(c, q, f)
        if not stands:
            continue
        tip = _tip(q)
        ca, sa = math.cos(q[0]), math.sin(q[0])
        rb = R0 + FRACTION * q[1] * math.cos(q[2])
        weights = [(MC * G, (0.3, -0.2, 1.1)), (MS * G, (XS * ca, XS * sa, ZS)),
                   (MB * G, (rb * ca, rb * sa, Z0 + FRACTION * q[1] * math.sin(q[2])))]
        pull = -f  # the rope's pull on the crane, at the tip
        total = sum(w for w, _ in weights) - pull[2]
        # About the x axis through the origin: sum of y F_z - z F_y; about y: z F_x - x F_z.
        m_x = sum(-w * p[1] for w, p in weights) + tip[1] * pull[2] - tip[2] * pull[1]
        m_y = sum(w * p[0] for w, p in weights) + tip[2] * pull[0] - tip[0] * pull[2]
        px, py = np.array(pads_x), np.array(pads_y)
        assert (r >= 0.0).all()
        assert abs(r.sum() - total) <= 1e-9 * total
        assert abs(m_x + (r * py).sum()) <= 1e-9 * total * 3.0
        assert abs(m_y - (r * px).sum()) <= 1e-9 * total * 3.0
        checked += 1
        lifted += int((r == 0.0).any())
    assert checked > 100
    assert lifted > 5  # three pads (determinate) are covered too


def test_symmetric_crane_gives_equal_reactions() -> None:
    """Every mass on the slew axis and the rope's pull straight down on it: four equal reactions."""
    c = _consts(**{'stability.superstructure.centre_of_mass': [0.0, 0.0, 1.5], 'stability.boom.mass': 0.0})
    f = np.array([0.0, 0.0, 5000.0])
    out = np.empty(4)
    stands = st.reactions(c, np.array([0.7, 8.0, 0.3, 3.0]), f, np.array([0.0, 0.0, 9.0]), out)
    assert stands
    assert_allclose(out, (MC + MS) * G / 4.0 + 5000.0 / 4.0, rtol=1e-12)
    # Slewed to 0 over a crane symmetric about x: the pads pair up, left and right equal.
    r, _, _ = _solve(_consts(), (0.0, 8.0, 0.35, 3.0), np.array([0.0, 0.0, 1.0e4]))
    assert_allclose(r[0], r[3], rtol=1e-12)
    assert_allclose(r[1], r[2], rtol=1e-12)


def _radii(q: tuple[float, ...]) -> tuple[float, float]:
    """Return the boom's centre-of-mass radius and the tip's radius, m."""
    return R0 + FRACTION * q[1] * math.cos(q[2]), R0 + q[1] * math.cos(q[2])


def test_lift_off_at_the_predicted_load() -> None:
    """The pad opposite the boom lifts at the load the linear distribution predicts.

    Every weight and the rope's pull lie on the slew line, so the resultant V sits on it at
    d = (m_s g x_s + m_b g r_b + P rho) / (W0 + P), W0 = (m_c + m_s + m_b) g. On the pads
    (+-a, +-b) the plane gives R_i = V/4 (1 + X x_i / a^2 + Y y_i / b^2): pad (-a, -b) lifts when
    d (cos(alpha)/a + sin(alpha)/b) = 1, i.e. at d* = 1 / (cos(alpha)/a + sin(alpha)/b), the load
    P* = (d* W0 - m_s g x_s - m_b g r_b) / (rho - d*).
    """
    q = (0.3, 8.0, 0.2, 3.0)
    r_b, rho = _radii(q)
    w0 = (MC + MS + MB) * G
    d_star = 1.0 / (math.cos(q[0]) / A + math.sin(q[0]) / B)
    p_star = (d_star * w0 - MS * G * XS - MB * G * r_b) / (rho - d_star)
    c = _consts()
    below, _, _ = _solve(c, q, np.array([0.0, 0.0, p_star * (1.0 - 1e-9)]))
    at, _, _ = _solve(c, q, np.array([0.0, 0.0, p_star]))
    above, stands, _ = _solve(c, q, np.array([0.0, 0.0, p_star * (1.0 + 1e-6)]))
    assert (below > 0.0).all()
    assert abs(at[2]) <= 1e-9 * w0
    assert above[2] == 0.0 and (above[[0, 1, 3]] > 0.0).all() and stands
    # The whole simulation: a load of that mass hanging at rest from the boom at that pose.
    for factor, lifted in ((0.999, False), (1.001, True)):
        values = _values(**{'crane.initial.slew': q[0], 'crane.initial.telescope': q[1], 'crane.initial.luff': q[2],
                            'load.mass': factor * p_star / G})
        rec = records(Simulation(config.to_sim_params(values)).snapshot_row())
        assert bool(rec['outrigger_reactions'][2] == 0.0) is lifted


def test_margin_is_one_at_the_tipping_load() -> None:
    """The margin is min over the front edges of W0 (e - g) / (P (rho_e - e)), 1 where the crane tips.

    About the edge x = a: the own weight holds with W0 (a - g_x), g_x = (m_s x_s + m_b r_b) g cos(alpha) / W0,
    the rope overturns with P (rho cos(alpha) - a); about y = b the same with sines.
    """
    q = (0.3, 8.0, 0.2, 3.0)
    r_b, rho = _radii(q)
    w0 = (MC + MS + MB) * G
    moment = (MS * XS + MB * r_b) * G

    def expected(p: float) -> float:
        edges = [(A, math.cos(q[0])), (B, math.sin(q[0]))]
        return min(w0 * (e - moment * k / w0) / (p * (rho * k - e)) for e, k in edges if rho * k > e)

    c = _consts()
    for p in (5.0e3, 2.0e4, 4.0e4):
        _, _, m = _solve(c, q, np.array([0.0, 0.0, p]))
        assert_allclose(m, expected(p), rtol=1e-12)
    d_t = min(A / math.cos(q[0]), B / math.sin(q[0]))
    p_tip = (d_t * w0 - moment) / (rho - d_t)
    _, stands, m = _solve(c, q, np.array([0.0, 0.0, p_tip]))
    assert_allclose(m, 1.0, rtol=1e-12)
    _, stands, m = _solve(c, q, np.array([0.0, 0.0, 1.01 * p_tip]))
    assert m < 1.0 and not stands


def test_tipped_reactions_carry_the_load_on_two_pads() -> None:
    """Past tipping the two pads of the tipping line carry the whole vertical load."""
    r, stands, _ = _solve(_consts(), (0.0, 12.0, 0.1, 3.0), np.array([0.0, 0.0, 2.0e5]))
    assert not stands
    assert r[1] == r[2] == 0.0
    assert_allclose(r.sum(), (MC + MS + MB) * G + 2.0e5, rtol=1e-12)


def test_off_by_default_leaves_nan() -> None:
    """Without stability.enabled the record's reactions and margin are NaN, and the ticks are finite."""
    sim = Simulation(config.to_sim_params(config.resolve()))
    ticks = sim.advance(3)
    rec = ticks.records()
    assert np.isnan(rec['outrigger_reactions']).all() and np.isnan(rec['tipping_margin']).all()
    assert ticks.first_not_finite == -1


def test_pads_must_be_convex_and_counter_clockwise() -> None:
    """Clockwise or crossed pads are refused, naming the parameters."""
    with pytest.raises(ParameterError, match='convex quadrilateral'):
        config.to_sim_params(_values(**{'stability.pads.y': [-B, -B, B, B]}))
    with pytest.raises(ParameterError, match='convex quadrilateral'):
        config.to_sim_params(_values(**{'stability.pads.x': [A, -A, A, -A]}))
