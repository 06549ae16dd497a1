"""Tests of the working cycle and the anti-sway input shapers, on the core (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim import config
from crane_wind_sim.control import (
    PAPER_CYCLE,
    InputShaper,
    cycle_velocities,
    swing_frequency,
    zv_impulses,
    zvd_impulses,
)
from crane_wind_sim.core import Simulation
from crane_wind_sim.scenarios.builtin import SCENARIOS


def test_cycle_velocities_are_the_papers() -> None:
    """Each joint moves in its 10 s window, braking 0.5 s before the window ends."""
    assert cycle_velocities(0.0) == [0.2, 0.0, 0.0, 0.0]
    assert cycle_velocities(9.49) == [0.2, 0.0, 0.0, 0.0]
    assert cycle_velocities(9.5) == [0.0, 0.0, 0.0, 0.0]
    assert cycle_velocities(15.0) == [0.0, 0.1, 0.0, 0.0]
    assert cycle_velocities(25.0) == [0.0, 0.0, 0.025, 0.0]
    assert cycle_velocities(35.0) == [0.0, 0.0, 0.0, 0.15]
    assert cycle_velocities(40.0) == [0.0] * 4
    assert len(PAPER_CYCLE) == 4


def test_shaper_impulses() -> None:
    """ZV: two halves T/2 apart; ZVD: 1/4, 1/2, 1/4 at 0, T/2, T (undamped); amplitudes sum to 1."""
    w = 2.0
    zv = zv_impulses(w)
    assert zv == [(0.0, 0.5), (pytest.approx(math.pi / w), 0.5)]
    zvd = zvd_impulses(w)
    assert [a for _, a in zvd] == pytest.approx([0.25, 0.5, 0.25])
    assert zvd[2][0] == pytest.approx(2 * math.pi / w)
    for imp in (zv_impulses(w, 0.05), zvd_impulses(w, 0.05)):
        assert sum(a for _, a in imp) == pytest.approx(1.0)


@pytest.mark.parametrize('shape', [zv_impulses, zvd_impulses])
def test_shaper_cancels_a_linear_oscillator(shape) -> None:
    """A step through the shaper leaves an undamped oscillator at rest after the last impulse."""
    w = 1.7
    shaper = InputShaper(shape(w))
    dt = 1e-3
    x = v = 0.0
    for k in range(int(12.0 / dt)):
        u = shaper.update(k * dt, 1.0)
        # x'' = -w^2 (x - u): an oscillator driven towards the shaped command; exact step update
        c, s = math.cos(w * dt), math.sin(w * dt)
        e = x - u
        x, v = u + e * c + v / w * s, -e * w * s + v * c
    assert abs(x - 1.0) < 2e-3
    assert abs(v) < 2e-3 * w


def test_swing_frequency_of_box_matches_quartic() -> None:
    """The slow mode of the wind-tunnel box (h = 0.035 m) has period 1.1337 s (physics.md)."""
    m, a, c = 0.133, 0.1, 0.07
    k2 = (a * a + c * c) / 12
    assert 2 * math.pi / swing_frequency(0.28, 0.035, k2) == pytest.approx(1.1337, abs=5e-5)
    assert swing_frequency(2.0) == pytest.approx(math.sqrt(9.81 / 2.0))


def _residual_swing(shaped: bool) -> float:
    """Slew the paper's crane by 90 deg at 0.2 rad/s, still air; return the residual swing, m."""
    values = config.resolve([SCENARIOS['paper-crane-cycle'].param_path()], ['commands.timeout:=0.0'])
    params = config.to_sim_params(values)
    sim = Simulation(params)
    a, b, c = params.load.size
    w = swing_frequency(params.rope.length, c / 2, (b * b + c * c) / 12)
    shaper = InputShaper(zvd_impulses(w)) if shaped else None
    move = math.pi / 2 / 0.2  # s of commanded speed for 90 deg
    tip_x = []
    rows = []
    t = 0.0
    while t < move + 20.0:
        cmd = 0.2 if t < move else 0.0
        sim.command_velocity('slew', shaper.update(t, cmd) if shaper else cmd)
        snap = sim.step()
        t = snap.time_ns * 1e-9
        rows.append(np.array(snap.position) - np.array(snap.boom_tip))
        tip_x.append(snap.joint_velocities[0])
    rows = np.array(rows)
    settled = np.array(tip_x) == 0.0
    after = rows[np.argmax(settled & (np.arange(len(rows)) > 100)):]
    return float(np.max(np.hypot(after[:, 0] - after[:, 0].mean(), after[:, 1] - after[:, 1].mean())))


def test_zvd_shaping_removes_the_slew_swing() -> None:
    """ZVD-shaped slewing of the paper's crane leaves at most 20 % of the unshaped residual swing."""
    plain = _residual_swing(shaped=False)
    shaped = _residual_swing(shaped=True)
    assert plain > 0.3
    assert shaped <= 0.2 * plain


def test_two_mode_shaper_cancels_both_modes() -> None:
    """The convolved ZV and ZVD shapers leave no vibration at either mode; one-mode shapers leave the other's."""
    from crane_wind_sim.control.shaping import (
        double_pendulum_frequencies,
        residual_vibration,
        two_mode_impulses,
        zvd_impulses,
    )

    w1, w2 = double_pendulum_frequencies(300.0, 6.0, 1200.0, 2.0)
    assert w1 < w2
    for kind in ('zv', 'zvd'):
        impulses = two_mode_impulses((w1, w2), kind)
        assert abs(sum(a for _, a in impulses) - 1.0) < 1e-12
        assert residual_vibration(impulses, w1) < 1e-12
        assert residual_vibration(impulses, w2) < 1e-12
    assert residual_vibration(zvd_impulses(w2), w1) > 0.5  # tuned to the fast mode, the slow one swings
