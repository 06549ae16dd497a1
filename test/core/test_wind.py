"""Tests of the wind sources, directions, profile, 3-second gust and fusion against their definitions."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import welch

from crane_wind_sim import config
from crane_wind_sim.core import AeroParams, InputError, ParameterError, SimParams, Simulation
from crane_wind_sim.core.wind import (
    EOG_PERIOD,
    AnemometerReading,
    Constant,
    ExtremeOperatingGust,
    GustMeter,
    Kaimal,
    Ramp,
    Recorded,
    align_with_mean,
    at_height,
    enu_to_meteorological,
    eog_speed,
    fuse,
    kaimal_length_scale,
    kaimal_series,
    kaimal_spectrum,
    meteorological_to_enu,
    meteorological_vector,
    ntm_sigma,
    rolling_mean,
    to_meteorological,
    to_world,
    turbulence_intensity,
)
from crane_wind_sim.scenarios.builtin import wind_tunnel_inputs
from crane_wind_sim.stamps import NS_PER_S as S

# Extreme operating gust ----------------------------------------------------------------------

# Stationary points of f(x) = sin(3 pi x)(1 - cos(2 pi x)), x = t/T: with s = pi x,
# f' = 0 <=> 3 cos 3s sin s + 2 sin 3s cos s = 0 <=> 5 sin 4s = sin 2s <=> cos 2s = 1/10 (or sin 2s = 0).
# There sin^2 s = 0.45 and sin 3s = 1.2 sin s, so f = 1.08 sqrt(0.45); at x = 1/2, f = -2.
T_DIP = EOG_PERIOD * math.acos(0.1) / (2.0 * math.pi)
F_DIP = 1.08 * math.sqrt(0.45)


def test_eog_extremes_and_their_times() -> None:
    """The gust peaks at V + 0.74 V_gust at T/2 and dips to V - 0.37 * 1.08 sqrt(0.45) V_gust twice."""
    mean, gust = 10.0, 6.0
    peak, dip = mean + 0.74 * gust, mean - 0.37 * F_DIP * gust
    assert eog_speed(EOG_PERIOD / 2, mean, gust)[0] == pytest.approx(peak, rel=1e-15)
    for t in (T_DIP, EOG_PERIOD - T_DIP):
        assert eog_speed(t, mean, gust)[0] == pytest.approx(dip, rel=1e-14)
    # On a fine grid nothing goes beyond the analytic extremes (to rounding), and the extremes
    # sit within one grid step of the analytic times.
    dt = 1e-4
    t = np.arange(0.0, EOG_PERIOD + dt / 2, dt)
    v = eog_speed(t, mean, gust)
    assert v.max() <= peak + 1e-12 and v.min() >= dip - 1e-12
    assert abs(t[np.argmax(v)] - EOG_PERIOD / 2) <= dt
    first, second = t < EOG_PERIOD / 2, t > EOG_PERIOD / 2
    assert abs(t[first][np.argmin(v[first])] - T_DIP) <= dt
    assert abs(t[second][np.argmin(v[second])] - (EOG_PERIOD - T_DIP)) <= dt


def test_eog_is_the_mean_outside_the_gust_and_continuous() -> None:
    """Before the start and after start + T the gust source gives V; V(0) = V(T) = V."""
    src = ExtremeOperatingGust(mean=12.0, gust=5.0, start=5.0)
    w = src.sample([0.0, 4.999, 5.0, 5.0 + EOG_PERIOD, 20.0, 100.0])
    np.testing.assert_allclose(w[:, 0], 12.0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(w[:, 1:], 0.0)
    assert src.sample(5.0 + EOG_PERIOD / 2)[0, 0] == pytest.approx(12.0 + 0.74 * 5.0, rel=1e-15)


# Ramp and constant ----------------------------------------------------------------------------


def test_ramp_is_the_wind_tunnel() -> None:
    """Ramp(0 -> 5.3 m/s in 12 s) gives the scenario's wind-tunnel wind at every one of its samples."""
    ramp = Ramp(initial=0.0, final=5.3, start=0.0, duration=12.0)
    msgs = wind_tunnel_inputs(20.0)
    t = np.array([m.time_ns for m in msgs]) * 1e-9
    np.testing.assert_allclose(ramp.sample(t)[:, 0], [m.msg.data for m in msgs], rtol=1e-15, atol=1e-15)


def test_ramp_holds_before_and_after_and_steps() -> None:
    """A ramp holds its ends; duration 0 is a step at start."""
    ramp = Ramp(initial=2.0, final=8.0, start=1.0, duration=3.0)
    np.testing.assert_allclose(ramp.sample([0.0, 1.0, 2.5, 4.0, 9.0])[:, 0], [2.0, 2.0, 5.0, 8.0, 8.0])
    step = Ramp(initial=1.0, final=4.0, start=2.0)
    np.testing.assert_array_equal(step.sample([1.999, 2.0, 3.0])[:, 0], [1.0, 4.0, 4.0])


def test_constant() -> None:
    """A constant source is its speed along u at every time."""
    np.testing.assert_array_equal(Constant(7.5).sample([0.0, 1.0, 1e6]), [[7.5, 0, 0]] * 3)


@pytest.mark.parametrize(
    ('make', 'match'),
    [
        (lambda: Constant(-1.0), 'constant speed must not be negative'),
        (lambda: Ramp(final=math.nan), 'ramp final speed must be finite'),
        (lambda: ExtremeOperatingGust(period=0.0), 'gust period must be positive'),
        (lambda: Kaimal(mean=0.0), 'turbulence mean speed must be positive'),
        (lambda: Kaimal(components=2), 'components must be 1 or 3'),
        (lambda: Recorded(np.array([0.0, 0.0]), np.zeros((2, 3))), 'times must increase'),
    ],
)
def test_sources_refuse_bad_values(make, match: str) -> None:
    """A source with a bad value says which."""
    with pytest.raises(ParameterError, match=match):
        make()


# Kaimal turbulence ----------------------------------------------------------------------------

# Long enough for the statistics, short enough to take milliseconds: 2^16 samples at 20 Hz (55 min).
N, DT = 2**16, 0.05
MEAN, Z = 10.0, 10.0


def _band_integral(f0: float, f1: float, sigma: float, length: float) -> float:
    """Return the integral of the Kaimal spectrum from f0 to f1: sigma^2 [(1+6 f0 L/V)^(-2/3) - (1+6 f1 L/V)^(-2/3)]."""
    r = 6.0 * length / MEAN
    return sigma**2 * ((1.0 + r * f0) ** (-2.0 / 3.0) - (1.0 + r * f1) ** (-2.0 / 3.0))


def test_kaimal_parameters_follow_iec() -> None:
    """sigma_1 = I_ref (0.75 V + 5.6); L_1 = 8.1 * 0.7 z up to 60 m, 8.1 * 42 m above; S integrates to sigma^2."""
    assert turbulence_intensity('a') == 0.16 and turbulence_intensity('B') == 0.14
    assert ntm_sigma(15.0, 0.16) == pytest.approx(0.16 * (0.75 * 15.0 + 5.6))
    assert kaimal_length_scale(10.0) == pytest.approx(8.1 * 7.0)
    assert kaimal_length_scale(90.0) == pytest.approx(8.1 * 42.0)
    assert kaimal_length_scale(10.0, 2) == pytest.approx(0.66 * 7.0)
    # The closed form of the integral, checked against quadrature of the spectrum itself.
    f = np.geomspace(1e-6, 1e4, 200_001)
    quad = np.trapezoid(kaimal_spectrum(f, 2.0, 56.7, MEAN), f)
    assert quad == pytest.approx(_band_integral(1e-6, 1e4, 2.0, 56.7), rel=1e-6)


@pytest.mark.parametrize(('component', 'lost'), [(0, 0.04), (1, 0.06), (2, 0.12)])
def test_kaimal_variance(component: int, lost: float) -> None:
    """Over its period the series' variance is the spectrum's integral from df to the Nyquist frequency.

    The synthesis puts sqrt(2 S(f_k) df) on f_k = k df, 0 < k < n/2, so the variance is the Riemann
    sum of the decreasing S: between the integrals over [df, n/2 df] and [0, (n/2 - 1) df]. Those
    bounds lie below sigma_k^2 by what lies under df and above 10 Hz: (1 + 60 L/V)^(-2/3) is 2 %
    of sigma^2 for u (L = 56.7 m), 4 % for v (18.9 m), 11 % for w (4.6 m): within `lost`.
    """
    src = Kaimal(mean=MEAN, intensity=0.16, height=Z, seed=7, duration=N * DT, dt=DT, components=3)
    sigma = src.sigma * (1.0, 0.8, 0.5)[component]
    length = kaimal_length_scale(Z, component)
    series = src.series[:, component]
    df, k_max = 1.0 / (N * DT), N // 2 - 1
    lower = _band_integral(df, (k_max + 1) * df, sigma, length)
    upper = _band_integral(0.0, k_max * df, sigma, length)
    assert lower * (1 - 1e-9) <= np.var(series) <= upper * (1 + 1e-9)
    assert (1.0 - lost) * sigma**2 < lower < upper < sigma**2
    assert np.mean(series) == pytest.approx(MEAN if component == 0 else 0.0, abs=1e-9)


def test_kaimal_psd_slope_and_level() -> None:
    """Welch's PSD of the series has the -5/3 slope at high frequency and the spectrum's level below.

    Over 2-8 Hz (6 f L/V from 68 to 272) the log-log slope of S itself is within 0.02 of -5/3;
    Welch with 63 segments estimates it to about +-0.015 (1 sigma): tolerance 0.05. Over 0.05-1 Hz
    the mean ratio of estimate to S is 1 within 10 % (relative error per bin ~ 0.13 / sqrt(bins)).
    """
    src = Kaimal(mean=MEAN, intensity=0.16, height=Z, seed=11, duration=N * DT, dt=DT)
    f, p = welch(src.series[:, 0], fs=1.0 / DT, nperseg=2048)
    true = kaimal_spectrum(f, src.sigma, kaimal_length_scale(Z), MEAN)
    high = (f >= 2.0) & (f <= 8.0)
    slope_true = np.polyfit(np.log(f[high]), np.log(true[high]), 1)[0]
    slope = np.polyfit(np.log(f[high]), np.log(p[high]), 1)[0]
    assert abs(slope_true + 5.0 / 3.0) < 0.02
    assert abs(slope - slope_true) < 0.05
    mid = (f >= 0.05) & (f <= 1.0)
    assert np.mean(p[mid] / true[mid]) == pytest.approx(1.0, abs=0.1)


def test_kaimal_same_seed_same_series() -> None:
    """The same seed gives the same series exactly; another seed another series."""
    a = Kaimal(mean=12.0, seed=3, duration=600.0, components=3)
    b = Kaimal(mean=12.0, seed=3, duration=600.0, components=3)
    c = Kaimal(mean=12.0, seed=4, duration=600.0, components=3)
    np.testing.assert_array_equal(a.series, b.series)
    assert np.max(np.abs(a.series - c.series)) > a.sigma
    rng1, rng2 = np.random.default_rng(5), np.random.default_rng(5)
    x1 = kaimal_series(1000, 0.05, mean=10.0, sigma=2.0, length_scale=56.7, rng=rng1)
    x2 = kaimal_series(1000, 0.05, mean=10.0, sigma=2.0, length_scale=56.7, rng=rng2)
    np.testing.assert_array_equal(x1, x2)


def test_kaimal_sampling_is_linear_and_periodic() -> None:
    """Sampling gives the grid values on the grid, the midpoint between, and repeats after the period."""
    src = Kaimal(mean=10.0, seed=1, duration=60.0, dt=0.05)
    k = np.arange(0, 1200, 37)
    np.testing.assert_array_equal(src.sample(k * 0.05), src.series[k])
    mid = src.sample((k + 0.5) * 0.05)
    np.testing.assert_allclose(mid, 0.5 * (src.series[k] + src.series[(k + 1) % 1200]), rtol=1e-12)
    np.testing.assert_allclose(src.sample(k * 0.05 + 60.0), src.series[k], rtol=1e-12)


# Recorded series -------------------------------------------------------------------------------


def test_recorded_interpolates_and_holds() -> None:
    """A recorded series is linear between samples and holds its ends."""
    rec = Recorded(np.array([0.0, 1.0, 3.0]), np.array([[1.0, 0, 0], [3.0, 1.0, 0], [7.0, 0, 2.0]]))
    w = rec.sample([-1.0, 0.0, 0.5, 2.0, 3.0, 10.0])
    np.testing.assert_allclose(w, [[1, 0, 0], [1, 0, 0], [2, 0.5, 0], [5, 0.5, 1], [7, 0, 2], [7, 0, 2]])


def test_align_with_mean() -> None:
    """A record turned into wind axes has its mean horizontal wind along +u, speeds unchanged."""
    rng = np.random.default_rng(0)
    v = rng.normal(size=(500, 3)) + [3.0, -4.0, 0.0]
    w = align_with_mean(v)
    assert np.mean(w[:, 1]) == pytest.approx(0.0, abs=1e-12)
    assert np.mean(w[:, 0]) == pytest.approx(math.hypot(*np.mean(v[:, :2], axis=0)), rel=1e-12)
    np.testing.assert_allclose(np.hypot(w[:, 0], w[:, 1]), np.hypot(v[:, 0], v[:, 1]), rtol=1e-12)
    np.testing.assert_array_equal(w[:, 2], v[:, 2])


# Directions -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ('from_deg', 'vector'),
    [(0.0, (0.0, -1.0)), (90.0, (-1.0, 0.0)), (180.0, (0.0, 1.0)), (270.0, (1.0, 0.0)), (45.0, (-0.5**0.5, -0.5**0.5))],
)
def test_meteorological_known_cases(from_deg: float, vector: tuple[float, float]) -> None:
    """Wind from the north blows towards -Y, from the east towards -X, from the west towards +X."""
    v = meteorological_vector(2.0, math.radians(from_deg))
    np.testing.assert_allclose(v, (2.0 * vector[0], 2.0 * vector[1], 0.0), atol=1e-15)
    speed, direction = to_meteorological(v)
    assert speed == pytest.approx(2.0, rel=1e-15)
    assert math.degrees(direction) == pytest.approx(from_deg, abs=1e-12)


def test_direction_round_trips() -> None:
    """meteorological <-> ENU round-trips over the whole circle, into [0, 2 pi) and (-pi, pi]."""
    for a in np.linspace(-7.0, 7.0, 401):
        towards = meteorological_to_enu(a)
        assert -math.pi < towards <= math.pi
        back = enu_to_meteorological(towards)
        assert 0.0 <= back < 2.0 * math.pi
        assert math.remainder(back - a, 2.0 * math.pi) == pytest.approx(0.0, abs=1e-12)
        again = meteorological_to_enu(enu_to_meteorological(a))
        assert math.remainder(again - a, 2.0 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert to_meteorological((0.0, 0.0, 3.0)) == (0.0, 0.0)


def test_to_world_axes() -> None:
    """u goes towards the direction, v to its left, w up."""
    np.testing.assert_allclose(to_world([[1.0, 0.0, 0.0]], math.pi / 2), [[0.0, 1.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(to_world([[0.0, 1.0, 0.0]], 0.0), [[0.0, 1.0, 0.0]])
    np.testing.assert_allclose(to_world([[3.0, 4.0, 5.0]], math.pi), [[-3.0, -4.0, 5.0]], atol=1e-15)


def test_meteorological_parameter_is_converted_once() -> None:
    """wind.direction_convention met_from: a wind/speed from the north (0) blows the load towards -Y."""
    values = config.resolve([], ['wind.direction_convention:=met_from', 'wind.direction:=0.0'])
    params = config.to_sim_params(values)
    assert params.inputs.wind_direction == pytest.approx(-math.pi / 2)
    sim = Simulation(params)
    sim.set_wind_speed(5.0)
    np.testing.assert_allclose(sim.step().wind, (0.0, -5.0, 0.0), atol=1e-14)


# Profile --------------------------------------------------------------------------------------


def test_power_law_at_height() -> None:
    """W(z) = W(z_a) (z / z_a)^0.14: twice as high, 2^0.14 times the wind; 0 below ground."""
    np.testing.assert_allclose(at_height((10.0, -2.0, 0.0), 10.0, 20.0), (10.0 * 2**0.14, -2.0 * 2**0.14, 0.0))
    assert at_height((5.0, 0.0, 0.0), 10.0, -1.0) == (0.0, 0.0, 0.0)
    with pytest.raises(InputError, match='anemometer height must be positive'):
        at_height((5.0, 0.0, 0.0), 0.0, 10.0)


def _sim(mount: str, height: float = 10.0) -> Simulation:
    aero = AeroParams(profile='power_law', anemometer_mount=mount, anemometer_height=height)  # type: ignore[arg-type]
    return Simulation(SimParams(aero=aero))


def test_boom_tip_anemometer_moves_with_the_crane() -> None:
    """With the anemometer on the boom tip the load sees W (z / z_tip)^0.14 as the jib luffs up."""
    sim = _sim('boom_tip')
    sim.set_wind((12.0, 0.0, 0.0))
    sim.command_velocity('luff', 0.05)
    tips = []
    for _ in range(100):
        snap = sim.step()
        tips.append(snap.boom_tip[2])
        k = (snap.position[2] / snap.boom_tip[2]) ** 0.14
        np.testing.assert_allclose(snap.wind, (12.0 * k, 0.0, 0.0), rtol=1e-12)
        assert sim.boom_tip_wind() == (12.0, 0.0, 0.0)
    assert tips[-1] - tips[0] > 0.05  # it did move


def test_boom_tip_and_fixed_anemometer_at_the_same_height_agree() -> None:
    """A still crane's tip anemometer acts as a fixed one at the tip's height: the same trajectory."""
    tip = _sim('fixed').snapshot().boom_tip[2]
    a, b = _sim('boom_tip'), _sim('fixed', tip)
    for sim in (a, b):
        sim.set_wind((15.0, 5.0, 0.0))
    calm = _sim('boom_tip')
    for _ in range(50):
        sa, sb, sc = a.step(), b.step(), calm.step()
    np.testing.assert_allclose(a.state, b.state, rtol=1e-12, atol=1e-12)
    assert np.linalg.norm(np.subtract(sa.position, sc.position)) > 1e-3  # the wind did act


def test_fixed_anemometer_profile_and_tip_wind() -> None:
    """A fixed anemometer at z_a: the load sees W (z / z_a)^0.14, the boom tip W (z_tip / z_a)^0.14."""
    sim = _sim('fixed', 10.0)
    sim.set_wind((8.0, 0.0, 0.0))
    snap = sim.step()
    np.testing.assert_allclose(snap.wind[0], 8.0 * (snap.position[2] / 10.0) ** 0.14, rtol=1e-12)
    np.testing.assert_allclose(sim.boom_tip_wind()[0], 8.0 * (snap.boom_tip[2] / 10.0) ** 0.14, rtol=1e-12)
    none = Simulation(SimParams())
    none.set_wind((8.0, 0.0, 0.0))
    assert none.step().wind == (8.0, 0.0, 0.0)  # the paper: no profile


# The 3-second gust ------------------------------------------------------------------------------


def test_gust_of_a_step() -> None:
    """A step from 0 to 10 m/s at t = 5 s: the gust rises linearly over 3 s, 10 x / 3 at 5 + x."""
    meter = GustMeter()
    t = np.arange(0.0, 12.0, 0.5)
    v = np.where(t >= 5.0, 10.0, 0.0)
    for ti, vi in zip(t, v):
        meter.add(round(ti * S), vi)
    assert meter.value(round(11.5 * S)) == 10.0
    for x in (0.0, 0.25, 1.0, 2.9, 3.0):
        assert rolling_mean(t, v, 5.0 + x)[0] == pytest.approx(10.0 * x / 3.0, abs=1e-12)


def test_gust_of_a_sine() -> None:
    """The gust of 5 + sin(2 pi t / P) sampled at 20 Hz is the sine's 3-s mean within (2 pi / P) dt.

    Holding each sample for dt moves the signal by at most max|s'| dt = (2 pi / P) dt.
    """
    p, dt = 7.0, 0.05
    t = np.arange(0.0, 30.0, dt)
    v = 5.0 + np.sin(2 * math.pi * t / p)
    at = np.linspace(3.0, 29.0, 500)
    exact = 5.0 + p / (2 * math.pi * 3.0) * (np.cos(2 * math.pi * (at - 3.0) / p) - np.cos(2 * math.pi * at / p))
    np.testing.assert_allclose(rolling_mean(t, v, at), exact, rtol=0, atol=2 * math.pi / p * dt)


def test_gust_is_the_wmo_mean_of_the_last_samples() -> None:
    """Uniform samples at 4 Hz: at each sample time the gust is the mean of the 12 samples before it."""
    rng = np.random.default_rng(2)
    t = np.arange(200) * 0.25
    v = rng.uniform(0.0, 20.0, size=200)
    g = rolling_mean(t, v, t[12:])
    expected = np.convolve(v, np.ones(12) / 12, mode='valid')[:-1]
    np.testing.assert_allclose(g, expected, rtol=1e-12)


def test_gust_meter_matches_rolling_mean_on_irregular_samples() -> None:
    """The streaming meter gives rolling_mean's value at every query, with irregular samples."""
    rng = np.random.default_rng(3)
    t_ns = np.cumsum(rng.integers(1, 400_000_000, size=300))
    v = rng.uniform(0.0, 25.0, size=300)
    meter = GustMeter()
    for k, (ti, vi) in enumerate(zip(t_ns, v)):
        meter.add(int(ti), float(vi))
        now = int(ti) + int(rng.integers(0, 300_000_000))
        # What the meter has seen so far, held to now.
        expected = rolling_mean(t_ns[: k + 1] * 1e-9, v[: k + 1], now * 1e-9)[0]
        assert meter.value(now) == pytest.approx(expected, rel=1e-9), k
    assert len(meter._samples) < 40  # old samples are dropped


def test_gust_edges() -> None:
    """No sample: None and NaN; one sample: its value; asking before the last sample is refused."""
    meter = GustMeter()
    assert meter.value(0) is None
    meter.add(S, 4.0)
    assert meter.value(S) == 4.0 and meter.value(10 * S) == 4.0
    assert math.isnan(rolling_mean([1.0, 2.0], [1.0, 2.0], 0.5)[0])
    with pytest.raises(InputError, match='before the last sample'):
        meter.value(S - 1)
    with pytest.raises(InputError, match='before the last one'):
        meter.add(0, 1.0)


# Fusion ---------------------------------------------------------------------------------------


def _reading(speed: float, gust: float, height: float, time_s: float) -> AnemometerReading:
    return AnemometerReading((speed, 0.0, 0.0), gust, height, round(time_s * S))


def test_fusion_takes_the_highest_fresh_gust_at_the_reference_height() -> None:
    """Readings go to the tip's height by the power law; the highest fresh gust wins, vector and gust."""
    readings = [
        _reading(10.0, 11.0, 20.0, 9.9),   # at the tip: 11
        _reading(9.0, 10.0, 5.0, 9.8),     # from 5 m to 20 m: 10 * 4^0.14 = 12.14: the worst
        None,                              # silent
        _reading(20.0, 30.0, 20.0, 5.0),   # stale
    ]
    fused = fuse(readings, now_ns=10 * S, timeout=2.0, reference_height=20.0)
    k = 4.0**0.14
    assert fused is not None and fused.source == 1 and fused.fresh
    assert fused.gust == pytest.approx(10.0 * k) and fused.vector[0] == pytest.approx(9.0 * k)
    # Without a profile heights do not count: 11 wins.
    plain = fuse(readings, now_ns=10 * S, timeout=2.0, reference_height=20.0, profile='none')
    assert plain is not None and plain.source == 0 and plain.gust == 11.0


def test_fusion_without_fresh_readings() -> None:
    """No fresh reading: the most recent one, marked stale; nothing at all: None; ties: lowest index."""
    readings = [_reading(5.0, 6.0, 10.0, 1.0), _reading(4.0, 5.0, 10.0, 2.0)]
    fused = fuse(readings, now_ns=10 * S, timeout=2.0, reference_height=10.0)
    assert fused is not None and fused.source == 1 and not fused.fresh
    assert fuse([None, None], now_ns=0, timeout=2.0, reference_height=10.0) is None
    tie = [_reading(5.0, 6.0, 10.0, 1.0), _reading(4.0, 6.0, 10.0, 1.0)]
    assert fuse(tie, now_ns=S, timeout=0.0, reference_height=10.0).source == 0  # type: ignore[union-attr]


def test_params_default_mount_is_the_boom_tip() -> None:
    """The anemometer defaults to the boom tip; a bad mount is refused."""
    assert AeroParams().anemometer_mount == 'boom_tip'
    assert config.to_sim_params({'wind.anemometer_mount': 'fixed'}).aero.anemometer_mount == 'fixed'
    with pytest.raises(ParameterError, match='wind.anemometer_mount must be one of'):
        replace(AeroParams(), anemometer_mount='mast')
