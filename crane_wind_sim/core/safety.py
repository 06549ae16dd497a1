"""Crane wind limits: the paper's levels and the EN 13000 permissible wind speed, as pure records.

The speed meant throughout is the 3-second gust (core.wind.GUST_WINDOW) at the boom tip's height.

The paper, after the Polish crane standards: under 10 m/s work goes on normally (OK); from 10 m/s
it is restricted (WARN); above 17 m/s the crane is anchored and the load halved (WARN); above
20 m/s work is not allowed (ERROR). So 10 m/s itself is restricted, 17 m/s is still restricted and
20 m/s is still anchor-and-halve, as "under" and "above" read.

EN 13000 (mobile cranes): load charts assume a load wind area of 1.2 m^2 per tonne; a load of mass
m_H (t) and wind area A_W = A_P c_W (m^2) may be lifted up to v_max = v_chart sqrt(1.2 m_H / A_W),
and not above the chart's own v_chart (a larger result leaves v_chart: Liebherr, "Influence of wind
on crane operation", section 5.2). A gust above the permissible speed is ERROR.

The load-moment indicator: a load chart gives the rated load against the working radius (linear
between its points); the working radius is the load's horizontal distance from the slew axis (the
world's z axis), so it includes the swing; the dynamic load is the rope tension over g; the
utilisation is the dynamic load over the rated load at the working radius, in percent: WARN above
90 %, ERROR above 100 % (and beyond the chart's largest radius, where nothing is rated).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..errors import ParameterError
from .checks import non_negative as _non_negative
from .checks import positive as _positive
from .wind import GUST_WINDOW, rolling_mean

NORMAL_LIMIT = 10.0
"""The paper: normal work under this 3-second gust, m/s."""
ANCHOR_LIMIT = 17.0
"""The paper: above this, anchor the crane and halve the load, m/s."""
STOP_LIMIT = 20.0
"""The paper: above this, no work, m/s."""

CHART_AREA_PER_TONNE = 1.2
"""Load wind area per tonne that EN 13000 load charts assume, m^2/t (a constant, not a c_W)."""

TONNE = 1000.0
"""kg."""


class Level(IntEnum):
    """A level, with the values of diagnostic_msgs/DiagnosticStatus."""

    OK = 0
    WARN = 1
    ERROR = 2


class Band(NamedTuple):
    """A band of the paper's limits."""

    level: Level
    action: str
    """What the paper asks for in it."""
    lower: float
    """Lowest speed of the band, m/s (included only for the first WARN band, 10 m/s)."""
    upper: float
    """Highest speed of the band, m/s (included, except the OK band's 10 m/s)."""


PAPER_BANDS: tuple[Band, Band, Band, Band] = (
    Band(Level.OK, 'normal work', 0.0, NORMAL_LIMIT),
    Band(Level.WARN, 'restricted', NORMAL_LIMIT, ANCHOR_LIMIT),
    Band(Level.WARN, 'anchor crane, halve load', ANCHOR_LIMIT, STOP_LIMIT),
    Band(Level.ERROR, 'stop work', STOP_LIMIT, math.inf),
)
"""speed < 10; 10 <= speed <= 17; 17 < speed <= 20; speed > 20 (m/s)."""


def paper_band(speed: float) -> Band:
    """Return the band of the paper's limits that a 3-second gust (m/s) falls in."""
    if speed < NORMAL_LIMIT:
        return PAPER_BANDS[0]
    if speed <= ANCHOR_LIMIT:
        return PAPER_BANDS[1]
    if speed <= STOP_LIMIT:
        return PAPER_BANDS[2]
    return PAPER_BANDS[3]


# EN 13000 -----------------------------------------------------------------------------------


def wind_area(projected_area: float, wind_coefficient: float) -> float:
    """Return A_W = A_P c_W, m^2, of a projected area A_P (m^2) and a wind (drag) coefficient c_W.

    Raises:
        ParameterError: Either is not positive.
    """
    return _positive('projected area', projected_area) * _positive('wind coefficient', wind_coefficient)


def box_projected_area(size: Sequence[float]) -> float:
    """Return the largest area a level box (a, b, c; c vertical) shows to a horizontal wind, m^2.

    Over the wind's heading psi the box shows c (a |sin psi| + b |cos psi|) (paper eq. 15), largest
    across the diagonal: c sqrt(a^2 + b^2).
    """
    a, b, c = (float(x) for x in size)
    return c * math.hypot(a, b)


def en13000_wind_speed(chart_wind_speed: float, mass: float, area: float) -> float:
    """Return v_chart sqrt(1.2 m_H / A_W), m/s, not capped at v_chart.

    Args:
        chart_wind_speed: v_max of the load chart, m/s.
        mass: m_H, the load with slings, hook block and rope share, kg.
        area: A_W = A_P c_W, m^2.

    Raises:
        ParameterError: An argument is not positive.
    """
    v = _positive('chart wind speed', chart_wind_speed)
    m = _positive('load mass', mass) / TONNE
    return v * math.sqrt(CHART_AREA_PER_TONNE * m / _positive('wind area', area))


def permissible_wind_speed(chart_wind_speed: float, mass: float, area: float) -> float:
    """Return the EN 13000 permissible 3-second gust: en13000_wind_speed, at most v_chart, m/s."""
    return min(float(chart_wind_speed), en13000_wind_speed(chart_wind_speed, mass, area))


# The load chart -----------------------------------------------------------------------------

WARN_UTILISATION = 90.0
"""Utilisation above which the load-moment indicator warns, %."""
ERROR_UTILISATION = 100.0
"""Utilisation above which the lift is over the chart, %."""

EXAMPLE_CHART_RADII: tuple[float, ...] = (2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0)
"""Radii of the example load chart, m (the default; see docs/safety.md: an example, not a real crane's)."""
EXAMPLE_CHART_LOADS: tuple[float, ...] = (
    8000.0, 7000.0, 5200.0, 4100.0, 3300.0, 2700.0, 2250.0, 1900.0, 1600.0, 1350.0, 1150.0,
)
"""Rated loads of the example load chart at EXAMPLE_CHART_RADII, kg: a small (8 t) mobile crane on
outriggers, load moment 20 t m at short radius falling to 14 t m at 12 m."""


@dataclass(frozen=True)
class LoadChart:
    """The rated load against the working radius, linear between the points.

    Below the first radius the first rated load holds; beyond the last radius nothing is rated
    (rated load 0: any load is over the chart), as a crane's chart ends where its lifts end.

    Attributes:
        radii: Working radii, m, strictly increasing, not negative (at least two).
        rated_loads: Rated load at each radius, kg, positive.
    """

    radii: tuple[float, ...]
    rated_loads: tuple[float, ...]

    def __post_init__(self) -> None:
        radii = tuple(float(r) for r in self.radii)
        loads = tuple(float(m) for m in self.rated_loads)
        if len(radii) != len(loads) or len(radii) < 2:
            msg = (
                'safety.load_chart.radii and safety.load_chart.rated_loads must have the same length, at '
                f'least 2, got {len(radii)} and {len(loads)}'
            )
            raise ParameterError(msg)
        for i, r in enumerate(radii):
            _non_negative(f'safety.load_chart.radii[{i}] (m)', r)
            if i and r <= radii[i - 1]:
                msg = f'safety.load_chart.radii must increase, got {radii[i - 1]!r} then {r!r} m'
                raise ParameterError(msg)
        for i, m in enumerate(loads):
            _positive(f'safety.load_chart.rated_loads[{i}] (kg)', m)
        object.__setattr__(self, 'radii', radii)
        object.__setattr__(self, 'rated_loads', loads)

    def rated_load(self, radius: npt.ArrayLike) -> np.ndarray:
        """Return the rated load at working radii (m), kg: linear between the points, 0 beyond the last."""
        return np.interp(np.asarray(radius, dtype=np.float64), self.radii, self.rated_loads,
                         left=self.rated_loads[0], right=0.0)


def working_radius(position: npt.ArrayLike) -> np.ndarray:
    """Return the horizontal distance from the slew axis (world z) of positions (..., 3), m."""
    p = np.asarray(position, dtype=np.float64)
    return np.hypot(p[..., 0], p[..., 1])


def utilisation(dynamic_load: npt.ArrayLike, rated_load: npt.ArrayLike) -> np.ndarray:
    """Return 100 dynamic_load / rated_load, %; inf where nothing is rated and there is a load."""
    load = np.asarray(dynamic_load, dtype=np.float64)
    rated = np.asarray(rated_load, dtype=np.float64)
    with np.errstate(divide='ignore', invalid='ignore'):
        u = 100.0 * load / rated
    return np.where(rated > 0.0, u, np.where(load > 0.0, math.inf, 0.0))


def utilisation_level(percent: float) -> Level:
    """Return the load-moment level of a utilisation: WARN above 90 %, ERROR above 100 %."""
    if percent > ERROR_UTILISATION:
        return Level.ERROR
    if percent > WARN_UTILISATION:
        return Level.WARN
    return Level.OK


@dataclass(frozen=True)
class LiftParams:
    """What the safety monitor needs of a lift: EN 13000's wind limit and the load chart.

    Attributes:
        mass: m_H, kg (the load with slings, hook block and rope share).
        projected_area: A_P, the load's area across the wind, m^2.
        wind_coefficient: c_W (drag coefficient) of the load.
        chart_wind_speed: v_max of the load chart for the crane's configuration, m/s.
        chart: The load chart (None: no load-moment indicator).
        gravity: g, m/s^2, to turn the rope tension into a load.
    """

    mass: float
    projected_area: float
    wind_coefficient: float = 1.2
    chart_wind_speed: float = 9.0
    chart: LoadChart | None = None
    gravity: float = 9.81

    def __post_init__(self) -> None:
        _positive('safety load mass', self.mass)
        _positive('safety.projected_area', self.projected_area)
        _positive('safety.wind_coefficient', self.wind_coefficient)
        _positive('safety.chart_wind_speed', self.chart_wind_speed)
        _positive('gravity', self.gravity)

    @property
    def wind_area(self) -> float:
        """Return A_W = A_P c_W, m^2."""
        return wind_area(self.projected_area, self.wind_coefficient)

    @property
    def permissible_wind_speed(self) -> float:
        """Return the EN 13000 permissible 3-second gust, m/s."""
        return permissible_wind_speed(self.chart_wind_speed, self.mass, self.wind_area)


# Assessment ---------------------------------------------------------------------------------


class Assessment(NamedTuple):
    """A 3-second gust against the limits."""

    level: Level
    """The worse of the paper's band and EN 13000."""
    message: str
    speed: float
    """The 3-second gust at the boom tip, m/s."""
    band: Band
    """The paper's band."""
    permissible: float | None
    """EN 13000 permissible speed, m/s (None without a lift)."""
    limit: float
    """The speed above which work must stop: min(20 m/s, permissible), m/s."""
    margin: float
    """limit - speed, m/s (negative: exceeded)."""


def assess(speed: float, lift: LiftParams | None = None) -> Assessment:
    """Return a 3-second gust at the boom tip (m/s) against the paper's limits and, given a lift, EN 13000."""
    speed = float(speed)
    band = paper_band(speed)
    level = band.level
    parts = [f'{speed:.3g} m/s: {band.action}']
    permissible = None if lift is None else lift.permissible_wind_speed
    limit = STOP_LIMIT
    if permissible is not None:
        limit = min(limit, permissible)
        if speed > permissible:
            level = Level.ERROR
            parts.append(f'above the EN 13000 permissible {permissible:.3g} m/s for this load')
    return Assessment(level, '; '.join(parts), speed, band, permissible, limit, limit - speed)


class Threshold(NamedTuple):
    """How a gust series met one threshold."""

    name: str
    speed: float
    """m/s."""
    first_above: float | None
    """First time the gust was above it, s (None: never)."""
    time_above: float
    """Total time the gust was above it, s."""


class SeriesAssessment(NamedTuple):
    """A speed series against the limits (the `validate` report of a bag's wind)."""

    duration: float
    """s, from the first sample to the last."""
    max_gust: float
    """Highest 3-second gust, m/s."""
    max_gust_time: float
    """When it occurred, s."""
    worst: Assessment
    """The assessment of the highest gust (the worst level of the series)."""
    thresholds: tuple[Threshold, ...]
    """10, 17, 20 m/s and, given a lift, the EN 13000 permissible speed."""


def _crossings(t: np.ndarray, g: np.ndarray, h: float) -> tuple[float | None, float]:
    """Return (first time above h, time above h) of g, linear between the points t."""
    first: float | None = None
    total = 0.0
    for a, b, ga, gb in zip(t[:-1], t[1:], g[:-1], g[1:]):
        if ga <= h and gb <= h:
            continue
        if ga > h and gb > h:
            start, end = a, b
        elif ga > h:
            start, end = a, a + (b - a) * (ga - h) / (ga - gb)
        else:
            start, end = a + (b - a) * (h - ga) / (gb - ga), b
        total += end - start
        if first is None:
            first = start
    if first is None and g.size and g[0] > h:
        first = float(t[0])
    return first, total


def assess_series(
    times: npt.ArrayLike,
    speeds: npt.ArrayLike,
    lift: LiftParams | None = None,
    *,
    window: float = GUST_WINDOW,
) -> SeriesAssessment:
    """Return a series of boom-tip wind speeds against the limits, through its 3-second gust.

    The gust is core.wind.rolling_mean of the speeds held between samples; it is piecewise linear
    with corners at the sample times and a window after them (exactly so once a full window of
    history exists), so its maximum and its crossings are found exactly there.

    Args:
        times: Sample times, s, increasing (at least one).
        speeds: Horizontal wind speed at the boom tip, m/s.
        lift: The lift, for EN 13000 (None: the paper's limits only).
        window: Averaging time, s.

    Raises:
        ParameterError: No samples, or times and speeds differ in length.
    """
    t = np.asarray(times, dtype=np.float64).ravel()
    s = np.asarray(speeds, dtype=np.float64).ravel()
    if t.size == 0 or t.size != s.size:
        msg = f'a speed series needs as many times as speeds (at least one), got {t.size} and {s.size}'
        raise ParameterError(msg)
    corners = np.concatenate((t, t + window))
    corners = np.unique(corners[corners <= t[-1]])
    g = rolling_mean(t, s, corners, window=window)
    k = int(np.argmax(g))
    worst = assess(float(g[k]), lift)
    levels = [('restricted', NORMAL_LIMIT), ('anchor', ANCHOR_LIMIT), ('stop', STOP_LIMIT)]
    if lift is not None:
        levels.append(('EN 13000', lift.permissible_wind_speed))
    thresholds = []
    for name, h in levels:
        first, total = _crossings(corners, g, h)
        thresholds.append(Threshold(name, h, first, total))
    return SeriesAssessment(
        float(t[-1] - t[0]), float(g[k]), float(corners[k]), worst, tuple(thresholds)
    )


# The load-moment indicator ------------------------------------------------------------------


class LoadMoment(NamedTuple):
    """The load on the rope against the load chart, at one instant."""

    level: Level
    message: str
    radius: float
    """Working radius: the load's horizontal distance from the slew axis, m."""
    dynamic_load: float
    """Rope tension / g, kg."""
    rated_load: float
    """The chart's rated load at the radius, kg (0 beyond the chart)."""
    utilisation: float
    """100 dynamic_load / rated_load, % (inf beyond the chart)."""
    moment: float
    """dynamic_load g radius, the load moment about the slew axis, N m."""


def load_moment(position: npt.ArrayLike, tension: float, chart: LoadChart, *, gravity: float = 9.81) -> LoadMoment:
    """Return the load at a position (centre of mass, m) on a rope of tension (N) against a load chart."""
    radius = float(working_radius(position))
    load = float(tension) / gravity
    rated = float(chart.rated_load(radius))
    u = float(utilisation(load, rated))
    level = utilisation_level(u)
    if rated == 0.0:
        text = f'radius {radius:.3g} m is beyond the load chart (largest {chart.radii[-1]:.3g} m)'
    else:
        text = f'{u:.3g} % of the rated {rated / TONNE:.3g} t at {radius:.3g} m'
        if level == Level.ERROR:
            text += ': over the load chart'
        elif level == Level.WARN:
            text += f': above {WARN_UTILISATION:g} %'
    return LoadMoment(level, text, radius, load, rated, u, float(tension) * radius)


def utilisation_series(
    positions: npt.ArrayLike, tensions: npt.ArrayLike, chart: LoadChart, *, gravity: float = 9.81
) -> np.ndarray:
    """Return the utilisation (%) of centre-of-mass positions (n, 3), m, and rope tensions (n,), N."""
    radius = working_radius(positions)
    return utilisation(np.asarray(tensions, dtype=np.float64) / gravity, chart.rated_load(radius))
