"""What a sweep keeps of one run: swing, tension, residual swing, wind limits, load chart and slack.

Pure functions of sampled arrays (SI units). The rope's direction is taken from d = hook - tip:
the deflection is its angle from the downward vertical; its angles about world x and y are those of
the parameter initial.rope_angles (the rope turned from straight down by theta_x about x, then by
theta_y about y). The residual swing is the largest distance, in those two angles, of the rope
from the centre of the range they cover after the moves: for a swing in a plane about any mean
deflection, or a circular one, its amplitude. The load chart's utilisation is core.safety's: the
rope tension over g against the rated load at the load's horizontal distance from the slew axis.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..core.safety import LiftParams, assess_series, utilisation_series, working_radius
from ..core.wind import GUST_WINDOW, rolling_mean


class Metric(NamedTuple):
    """A column of the results table."""

    name: str
    description: str


METRICS: tuple[Metric, ...] = (
    Metric('max_deflection_rad', 'largest rope angle from the vertical, rad'),
    Metric('max_deflection_time_s', 'when it occurred, s after the warm-up'),
    Metric('max_tension_n', 'highest rope tension, N'),
    Metric('dynamic_factor', 'highest tension over the static m g'),
    Metric('min_tension_n', 'lowest rope tension, N (negative: a rigid rope would have to push)'),
    Metric('residual_swing_rad', 'swing amplitude after the moves (crane at rest), rad; nan if never at rest'),
    Metric('slack', 'the rope went slack at a sample (True/False)'),
    Metric('max_gust_mps', 'highest 3-second gust at the boom tip, m/s'),
    Metric('time_above_10_s', "time the 3-s gust was above the paper's 10 m/s (restricted work), s"),
    Metric('time_above_17_s', "time above the paper's 17 m/s (anchor the crane, halve the load), s"),
    Metric('time_above_20_s', "time above the paper's 20 m/s (stop work), s"),
    Metric('en13000_limit_mps', 'EN 13000 permissible 3-second gust for the load, m/s'),
    Metric('time_above_en13000_s', 'time the 3-s gust was above it, s'),
    Metric('max_utilisation_pct', 'largest load-chart utilisation: tension / g over the rated load at the '
           "load's working radius, %; nan without a load chart"),
    Metric('max_utilisation_radius_m', "the working radius (the load's distance from the slew axis) then, m"),
)
"""The metrics of a run, in table order."""

STABILITY_METRICS: tuple[Metric, ...] = (
    Metric('min_tipping_margin', 'smallest tipping margin over the samples (core/stability.py: stabilising over '
           'overturning moment about the critical tipping line; 1 tips); only with stability.enabled'),
)
"""The metrics after METRICS of a sweep in which stability.enabled is set or swept."""


def metrics_of(stability: bool) -> tuple[Metric, ...]:
    """Return the metrics of a sweep's table: METRICS, then STABILITY_METRICS if stability is on in it."""
    return (*METRICS, *STABILITY_METRICS) if stability else METRICS

_THRESHOLD_COLUMNS = {
    'restricted': 'time_above_10_s', 'anchor': 'time_above_17_s', 'stop': 'time_above_20_s',
    'EN 13000': 'time_above_en13000_s',
}


def rope_angles(d: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (deflection from vertical, theta_x, theta_y), rad, of rope vectors d (n, 3) from tip to hook."""
    d = np.atleast_2d(np.asarray(d, dtype=np.float64))
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    horizontal = np.hypot(x, y)
    deflection = np.arctan2(horizontal, -z)
    theta_x = np.arctan2(y, np.hypot(x, z))
    theta_y = np.arctan2(-x, -z)
    return deflection, theta_x, theta_y


def residual_swing(theta_x: npt.ArrayLike, theta_y: npt.ArrayLike) -> float:
    """Return the swing amplitude of rope angles (rad): the largest distance from the centre of their range.

    nan without samples.
    """
    ax = np.asarray(theta_x, dtype=np.float64)
    ay = np.asarray(theta_y, dtype=np.float64)
    if ax.size == 0:
        return math.nan
    cx = 0.5 * (ax.max() + ax.min())
    cy = 0.5 * (ay.max() + ay.min())
    return float(np.max(np.hypot(ax - cx, ay - cy)))


class WindLimits(NamedTuple):
    """A run's boom-tip wind against the limits of core.safety, over the measured window."""

    max_gust: float
    """m/s."""
    time_above: dict[str, float]
    """Table column -> s."""
    permissible: float
    """EN 13000 permissible speed, m/s."""


def wind_limits(times: npt.ArrayLike, speeds: npt.ArrayLike, lift: LiftParams, *, start: float) -> WindLimits:
    """Return the 3-second gust of held boom-tip speeds against the limits, counted from start on.

    The gust at a time takes the whole history before it, warm-up included (core.wind.rolling_mean);
    the times above each limit are core.safety.assess_series over the whole series less that over
    the part up to start (a sample time), exact because the gust up to start depends on nothing later.

    Args:
        times: Sample times, s, increasing; the last one ends the series (its speed is not used).
        speeds: Horizontal wind speed at the boom tip held from each sample to the next, m/s.
        lift: The lift, for EN 13000.
        start: Start of the measured window, s (one of the times).
    """
    t = np.asarray(times, dtype=np.float64)
    s = np.asarray(speeds, dtype=np.float64)
    whole = assess_series(t, s, lift)
    k = int(np.searchsorted(t, start, side='right'))
    before = assess_series(t[:k], s[:k], lift) if k > 1 else None
    time_above = {}
    for i, th in enumerate(whole.thresholds):
        earlier = before.thresholds[i].time_above if before is not None else 0.0
        time_above[_THRESHOLD_COLUMNS[th.name]] = max(0.0, th.time_above - earlier)
    corners = np.concatenate((t, t + GUST_WINDOW, [start]))
    corners = np.unique(corners[(corners >= start) & (corners <= t[-1])])
    gust = rolling_mean(t, s, corners)
    return WindLimits(float(np.max(gust)), time_above, lift.permissible_wind_speed)


class ChartUse(NamedTuple):
    """A run's largest load-chart utilisation."""

    utilisation: float
    """%, nan without a chart."""
    radius: float
    """Working radius at that sample, m (nan without a chart)."""


def chart_use(positions: npt.ArrayLike, tensions: npt.ArrayLike, lift: LiftParams) -> ChartUse:
    """Return the largest load-chart utilisation of samples of the centre of mass (n, 3), m, and tension (n,), N."""
    if lift.chart is None or np.size(tensions) == 0:
        return ChartUse(math.nan, math.nan)
    p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    u = utilisation_series(p, tensions, lift.chart, gravity=lift.gravity)
    k = int(np.argmax(u))
    return ChartUse(float(u[k]), float(working_radius(p[k])))
