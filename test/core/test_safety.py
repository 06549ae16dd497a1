"""Tests of the crane wind limits: the paper's levels and the EN 13000 permissible wind speed."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from crane_wind_sim import config
from crane_wind_sim.core import ParameterError, Simulation
from crane_wind_sim.core.aero import effective_area
from crane_wind_sim.core.safety import (
    EXAMPLE_CHART_LOADS,
    EXAMPLE_CHART_RADII,
    PAPER_BANDS,
    STOP_LIMIT,
    Level,
    LiftParams,
    LoadChart,
    assess,
    assess_series,
    box_projected_area,
    en13000_wind_speed,
    load_moment,
    paper_band,
    permissible_wind_speed,
    utilisation_level,
    utilisation_series,
    wind_area,
    working_radius,
)

EPS = 1e-9
IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


# The paper's limits ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ('speed', 'level', 'action'),
    [
        (0.0, Level.OK, 'normal work'),
        (10.0 - EPS, Level.OK, 'normal work'),
        (10.0, Level.WARN, 'restricted'),          # "under 10" is normal: 10 itself is not
        (10.0 + EPS, Level.WARN, 'restricted'),
        (17.0 - EPS, Level.WARN, 'restricted'),
        (17.0, Level.WARN, 'restricted'),          # "above 17": 17 itself is not yet
        (17.0 + EPS, Level.WARN, 'anchor crane, halve load'),
        (20.0 - EPS, Level.WARN, 'anchor crane, halve load'),
        (20.0, Level.WARN, 'anchor crane, halve load'),
        (20.0 + EPS, Level.ERROR, 'stop work'),
        (45.0, Level.ERROR, 'stop work'),
    ],
)
def test_paper_levels_at_and_around_thresholds(speed: float, level: Level, action: str) -> None:
    """Under 10 m/s normal; from 10 restricted; above 17 anchor and halve; above 20 stop."""
    band = paper_band(speed)
    assert (band.level, band.action) == (level, action)
    a = assess(speed)
    assert a.level == level and action in a.message
    assert a.limit == STOP_LIMIT and a.margin == pytest.approx(STOP_LIMIT - speed)


def test_bands_tile_the_speeds() -> None:
    """The bands follow each other without gaps, with the diagnostic_msgs level values."""
    for lower, upper in zip(PAPER_BANDS, PAPER_BANDS[1:]):
        assert lower.upper == upper.lower
    assert [int(b.level) for b in PAPER_BANDS] == [0, 1, 1, 2]


# EN 13000 -------------------------------------------------------------------------------------


def test_en13000_worked_examples() -> None:
    """Liebherr's worked examples ("Influence of wind on crane operation", 5.2), given to 0.01 m/s.

    1: 85 t, c_W 1.2, A_P 50 m^2 (A_W 60 m^2), chart 9 m/s: 11.73 m/s, so the chart's 9 m/s holds.
    2: 65 t, c_W 1.4, A_P 200 m^2 (A_W 280 m^2), chart 11.1 m/s: 5.86 m/s.
    """
    assert wind_area(50.0, 1.2) == pytest.approx(60.0)
    assert en13000_wind_speed(9.0, 85_000.0, 60.0) == pytest.approx(11.73, abs=0.005)
    assert permissible_wind_speed(9.0, 85_000.0, 60.0) == 9.0
    lift = LiftParams(mass=65_000.0, projected_area=200.0, wind_coefficient=1.4, chart_wind_speed=11.1)
    assert lift.wind_area == pytest.approx(280.0)
    assert lift.permissible_wind_speed == pytest.approx(5.86, abs=0.005)


def test_en13000_chart_assumption() -> None:
    """A load with the chart's 1.2 m^2 per tonne gets exactly the chart's speed; v scales as A_W^-1/2."""
    assert en13000_wind_speed(9.0, 1000.0, 1.2) == pytest.approx(9.0, rel=1e-15)
    assert en13000_wind_speed(9.0, 1200.0, 1.44) == pytest.approx(9.0, rel=1e-15)
    # 1.2 t on 1.2 m^2 is less area than the chart assumes (1.44 m^2): sqrt(1.2) more, capped.
    assert en13000_wind_speed(9.0, 1200.0, 1.2) == pytest.approx(9.0 * math.sqrt(1.2), rel=1e-15)
    assert permissible_wind_speed(9.0, 1200.0, 1.2) == 9.0
    assert en13000_wind_speed(9.0, 1000.0, 4.8) == pytest.approx(4.5, rel=1e-15)


def test_box_projected_area_is_the_worst_heading() -> None:
    """A level box's largest area across a horizontal wind (eq. 15 over all headings) is c sqrt(a^2 + b^2)."""
    size = (2.21, 0.85, 0.85)
    psi = np.linspace(0.0, 2.0 * math.pi, 100_001)
    areas = [effective_area(IDENTITY, size, (math.cos(p), math.sin(p), 0.0)) for p in psi]
    expected = box_projected_area(size)
    assert expected == pytest.approx(0.85 * math.hypot(2.21, 0.85))
    assert max(areas) <= expected * (1 + 1e-12)
    assert max(areas) >= expected * (1 - 1e-8)  # grid step 6e-5 rad: error ~ step^2


@pytest.mark.parametrize(
    ('kwargs', 'match'),
    [
        ({'mass': 0.0, 'projected_area': 1.0}, 'safety load mass must be positive'),
        ({'mass': 1.0, 'projected_area': -1.0}, 'safety.projected_area must be positive'),
        ({'mass': 1.0, 'projected_area': 1.0, 'chart_wind_speed': math.inf},
         r'safety\.chart_wind_speed must be finite, got inf'),
    ],
)
def test_lift_params_refuse_bad_values(kwargs: dict, match: str) -> None:
    """LiftParams names the bad value."""
    with pytest.raises(ParameterError, match=match):
        LiftParams(**kwargs)


def test_assessment_with_a_lift() -> None:
    """Above the EN 13000 speed is ERROR even under 10 m/s; limit and margin follow the lower limit."""
    lift = LiftParams(mass=1200.0, projected_area=box_projected_area((2.21, 0.85, 0.85)), wind_coefficient=1.05)
    v = lift.permissible_wind_speed
    assert v == pytest.approx(9.0 * math.sqrt(1.2 * 1.2 / lift.wind_area), rel=1e-15) and v < 9.0
    below, above = assess(v - EPS, lift), assess(v + EPS, lift)
    assert below.level == Level.OK and below.limit == v and below.margin == pytest.approx(EPS, abs=1e-12)
    assert above.level == Level.ERROR and 'EN 13000' in above.message and above.margin < 0.0
    big = LiftParams(mass=50_000.0, projected_area=2.0, chart_wind_speed=25.0)
    assert assess(19.0, big).limit == STOP_LIMIT  # the paper's 20 m/s is the lower one here


def test_lift_params_from_the_parameters() -> None:
    """Defaults: the load's mass, its box's worst projection and its drag coefficient; overrides win."""
    lift = config.to_lift_params({})
    assert lift.mass == 1200.0 and lift.wind_coefficient == 1.05 and lift.chart_wind_speed == 9.0
    assert lift.projected_area == pytest.approx(box_projected_area((2.21, 0.85, 0.85)))
    given = config.to_lift_params({'safety.projected_area': 3.0, 'safety.wind_coefficient': 2.4,
                                   'safety.chart_wind_speed': 12.8})
    assert (given.projected_area, given.wind_coefficient, given.chart_wind_speed) == (3.0, 2.4, 12.8)


# A series -------------------------------------------------------------------------------------


def test_series_of_a_step() -> None:
    """0 m/s until 10 s, then 18 m/s: the 3-s gust ramps up over 10-13 s, so it passes h at 10 + 3 h / 18."""
    t = np.arange(0.0, 30.0 + 1e-9, 0.05)
    s = np.where(t >= 10.0, 18.0, 0.0)
    lift = config.to_lift_params({})
    r = assess_series(t, s, lift)
    assert r.duration == pytest.approx(30.0)
    assert r.max_gust == pytest.approx(18.0) and 13.0 - 1e-9 <= r.max_gust_time <= 30.0
    assert r.worst.band.action == 'anchor crane, halve load' and r.worst.level == Level.ERROR  # EN 13000
    by_name = {x.name: x for x in r.thresholds}
    for name, h in (('restricted', 10.0), ('anchor', 17.0), ('EN 13000', lift.permissible_wind_speed)):
        first = 10.0 + 3.0 * h / 18.0
        assert by_name[name].first_above == pytest.approx(first, abs=1e-9)
        assert by_name[name].time_above == pytest.approx(30.0 - first, abs=1e-9)
    assert by_name['stop'].first_above is None and by_name['stop'].time_above == 0.0
    assert assess_series(t, s).worst.level == Level.WARN  # the paper's limits alone


def test_series_refuses_mismatched_arrays() -> None:
    """Times and speeds must pair up."""
    with pytest.raises(ParameterError, match='as many times as speeds'):
        assess_series([0.0, 1.0], [1.0])


# The load-moment indicator --------------------------------------------------------------------

CHART = LoadChart((3.0, 5.0, 9.0), (6000.0, 4000.0, 2000.0))
G = 9.81


def test_chart_is_linear_between_its_points_and_ends_at_its_last_radius() -> None:
    """Rated loads: the points, linear between them, the first held below, 0 beyond the last."""
    radii = [0.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.5, 9.0, 9.0 + EPS, 20.0]
    expected = [6000.0, 6000.0, 6000.0, 5000.0, 4000.0, 3500.0, 2750.0, 2000.0, 0.0, 0.0]
    assert CHART.rated_load(radii).tolist() == pytest.approx(expected, rel=1e-12)
    assert float(CHART.rated_load(4.25)) == pytest.approx(6000.0 - 0.625 * 2000.0, rel=1e-15)


@pytest.mark.parametrize(
    ('radii', 'loads', 'match'),
    [
        ((3.0,), (1000.0,), 'same length, at least 2, got 1 and 1'),
        ((3.0, 5.0), (1000.0,), 'same length, at least 2, got 2 and 1'),
        ((3.0, 3.0), (2000.0, 1000.0), r'radii must increase, got 3\.0 then 3\.0'),
        ((-1.0, 3.0), (2000.0, 1000.0), r'radii\[0\] \(m\) must not be negative'),
        ((1.0, 3.0), (2000.0, 0.0), r'rated_loads\[1\] \(kg\) must be positive'),
        ((1.0, math.nan), (2000.0, 1000.0), r'radii\[1\] \(m\) must be finite'),
    ],
)
def test_chart_refuses_bad_points(radii: tuple, loads: tuple, match: str) -> None:
    """A chart names what is wrong with it."""
    with pytest.raises(ParameterError, match=match):
        LoadChart(radii, loads)


def test_working_radius_is_the_load_distance_from_the_slew_axis_swing_included() -> None:
    """A point load released at rope angles (theta_x, theta_y) hangs off the tip: its radius, not the tip's.

    The slew at 90 deg puts the tip at (0, rho, z) with rho = R0 + l cos(beta); the rope turned by
    theta_x about world x, then theta_y about world y, reaches d = L (-cos tx sin ty, sin tx,
    -cos tx cos ty) from it. Released from rest at theta0 from the vertical, T = m g cos(theta0).
    """
    tx, ty = 0.2, -0.15
    values = config.resolve([], [f'initial.rope_angles:=[{tx}, {ty}]', 'load.hook_offset:=[0.0, 0.0, 0.0]'])
    params = config.to_sim_params(values)
    snap = Simulation(params).snapshot()
    c = params.crane
    rho = c.pivot_radius + c.initial_telescope * math.cos(c.initial_luff)
    length = params.rope.length
    expected = math.hypot(-length * math.cos(tx) * math.sin(ty), rho + length * math.sin(tx))
    assert snap.boom_tip[0] == pytest.approx(0.0, abs=1e-12) and snap.boom_tip[1] == pytest.approx(rho, rel=1e-12)
    assert float(working_radius(snap.position)) == pytest.approx(expected, rel=1e-12)
    assert expected - rho > 0.5  # the swing counts: 0.6 m beyond the tip's radius
    cos_theta0 = math.cos(tx) * math.cos(ty)
    lift = config.to_lift_params(values)
    lm = load_moment(snap.position, snap.tension, lift.chart, gravity=lift.gravity)
    assert lm.radius == pytest.approx(expected, rel=1e-12)
    assert lm.dynamic_load == pytest.approx(params.load.mass * cos_theta0, rel=1e-9)
    assert lm.rated_load == pytest.approx(float(np.interp(expected, EXAMPLE_CHART_RADII, EXAMPLE_CHART_LOADS)))
    assert lm.utilisation == pytest.approx(100.0 * lm.dynamic_load / lm.rated_load, rel=1e-12)
    assert lm.moment == pytest.approx(snap.tension * expected, rel=1e-12)


def test_working_radius_of_arrays() -> None:
    """The horizontal distance from the z axis, of one position or many; height does not count."""
    assert float(working_radius((3.0, -4.0, 100.0))) == 5.0
    assert working_radius([[3.0, 4.0, 0.0], [0.0, -2.0, -7.0]]).tolist() == [5.0, 2.0]


@pytest.mark.parametrize(
    ('percent', 'level'),
    [(0.0, Level.OK), (90.0, Level.OK), (90.0 + 1e-9, Level.WARN), (100.0, Level.WARN),
     (100.0 + 1e-9, Level.ERROR), (math.inf, Level.ERROR), (-5.0, Level.OK)],
)
def test_utilisation_levels(percent: float, level: Level) -> None:
    """WARN above 90 %, ERROR above 100 %: 90 and 100 themselves are not above."""
    assert utilisation_level(percent) == level


@pytest.mark.parametrize(('percent', 'level', 'text'), [
    (50.0, Level.OK, '50 % of the rated 3.5 t at 6 m'),
    (95.0, Level.WARN, 'above 90 %'),
    (101.0, Level.ERROR, 'over the load chart'),
])
def test_load_moment_at_a_radius(percent: float, level: Level, text: str) -> None:
    """The tension that gives a utilisation at 6 m (rated 3500 kg) gives that utilisation and level."""
    rated = 3500.0
    tension = percent / 100.0 * rated * G
    lm = load_moment((6.0 * math.cos(0.3), 6.0 * math.sin(0.3), 4.0), tension, CHART, gravity=G)
    assert lm.radius == pytest.approx(6.0, rel=1e-15)
    assert lm.rated_load == pytest.approx(rated, rel=1e-15)
    assert lm.dynamic_load == pytest.approx(tension / G, rel=1e-15)
    assert lm.utilisation == pytest.approx(percent, rel=1e-12)
    assert lm.level == level
    assert text in lm.message


def test_load_moment_beyond_the_chart_is_an_error() -> None:
    """Past the chart's last radius nothing is rated: any load is ERROR, utilisation inf."""
    lm = load_moment((9.5, 0.0, 0.0), 100.0, CHART, gravity=G)
    assert lm.level == Level.ERROR and lm.rated_load == 0.0 and lm.utilisation == math.inf
    assert 'beyond the load chart (largest 9 m)' in lm.message


def test_utilisation_series_matches_one_at_a_time() -> None:
    """The vectorised series gives what load_moment gives at each sample."""
    rng = np.random.default_rng(4)
    p = rng.uniform(-7.0, 7.0, size=(50, 3))
    t = rng.uniform(0.0, 60_000.0, size=50)
    series = utilisation_series(p, t, CHART, gravity=G)
    one = [load_moment(p[i], t[i], CHART, gravity=G).utilisation for i in range(50)]
    assert series.tolist() == one


def test_load_chart_from_the_parameters() -> None:
    """The default chart is the example; empty lists turn it off; one list alone is refused."""
    lift = config.to_lift_params({})
    assert lift.chart == LoadChart(EXAMPLE_CHART_RADII, EXAMPLE_CHART_LOADS) and lift.gravity == 9.81
    off = config.to_lift_params({'safety.load_chart.radii': [], 'safety.load_chart.rated_loads': []})
    assert off.chart is None
    with pytest.raises(ParameterError, match='got 0 and 11'):
        config.to_lift_params({'safety.load_chart.radii': []})
    tunnel = config.to_lift_params(config.resolve([Path(config.__file__).parents[1] / 'msg_config'
                                                   / 'paper_wind_tunnel.yaml']))
    assert tunnel.chart is None


def test_example_chart_suits_the_paper_crane() -> None:
    """The paper's 1.2 t at its 8.2-9 m of radius uses 55-65 % of the example chart at rest."""
    crane = config.to_sim_params(config.resolve([Path(config.__file__).parents[1] / 'msg_config' / 'paper_crane.yaml']))
    chart = config.to_lift_params({}).chart
    rho = crane.crane.pivot_radius + crane.crane.initial_telescope * math.cos(crane.crane.initial_luff)
    for radius in (rho, 8.2, 9.0):
        u = 100.0 * crane.load.mass / float(chart.rated_load(radius))
        assert 50.0 < u < 65.0, (radius, u)
