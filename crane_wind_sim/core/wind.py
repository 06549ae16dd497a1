"""Wind at the anemometer: sources, directions, the profile, the 3-second gust, and fusion.

Pure functions and records (numpy, no ROS); random sources take a seed or a
numpy.random.Generator, so that the same seed gives the same series exactly.

Wind axes. A source gives the wind in its own axes: u along the mean wind (where the air goes),
v to the left of it, w up, m/s, as arrays of shape (n, 3). `to_world` turns them into the world
frame (ENU, REP 103) given the direction the mean wind goes to.

Directions are converted here and nowhere else. Two conventions, both in rad:
- ENU "towards": where the air goes, counter-clockwise from +X (east); the simulator's convention
  (parameter wind.direction, the vectors of wind/velocity).
- meteorological "from": where the air comes from, clockwise from north (+Y), as wind vanes and
  weather reports give it. Wind from the north (0) blows towards -Y; from the west (3π/2) towards +X.
  towards = -π/2 - from, and the same formula maps back.

The 3-second gust is what crane standards mean by wind speed: the rolling mean over the last 3 s
of the speed held between samples (each sample holds until the next, as the simulator holds its
inputs). With less than 3 s of history it is the mean of the history so far.

Fusion of several anemometers (`fuse`): each reading is brought to a common reference height (the
boom tip) by the power-law profile; among the fresh readings (no older than the timeout) the one
with the highest 3-second gust is taken, wind vector and gust together, as crane practice takes the
worst case; ties go to the lowest index. If none is fresh, the most recent reading, marked stale.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt

from .. import stamps
from ..errors import InputError, ParameterError
from .aero import profile_factor
from .checks import finite as _finite
from .checks import non_negative as _non_negative
from .checks import positive as _positive

Vec3 = tuple[float, float, float]

EOG_PERIOD = 10.5
"""T of the IEC 61400-1 ed. 3 extreme operating gust, s."""

GUST_WINDOW = 3.0
"""Averaging time of the gust that crane standards mean by wind speed, s."""

TURBULENCE_CLASSES: dict[str, float] = {'A+': 0.18, 'A': 0.16, 'B': 0.14, 'C': 0.12}
"""IEC 61400-1 turbulence class -> I_ref, the expected turbulence intensity at 15 m/s (A+: ed. 4)."""

KAIMAL_SIGMA_RATIOS: tuple[float, float, float] = (1.0, 0.8, 0.5)
"""sigma_k / sigma_1 of the u, v, w components (IEC 61400-1 ed. 3, Table B.1)."""

KAIMAL_LENGTH_FACTORS: tuple[float, float, float] = (8.1, 2.7, 0.66)
"""L_k / Lambda_1 of the u, v, w components (IEC 61400-1 ed. 3, Table B.1)."""


# Checks -------------------------------------------------------------------------------------


def _times(t: npt.ArrayLike) -> np.ndarray:
    return np.atleast_1d(np.asarray(t, dtype=np.float64))


def _along_u(u: np.ndarray) -> np.ndarray:
    out = np.zeros((u.size, 3))
    out[:, 0] = u
    return out


# Directions ---------------------------------------------------------------------------------


def _wrap_pi(angle: float) -> float:
    """Return angle in (-pi, pi]."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a + 0.0  # + 0.0: no -0.0


def _wrap_2pi(angle: float) -> float:
    """Return angle in [0, 2 pi)."""
    a = math.fmod(angle, 2.0 * math.pi)
    if a < 0.0:
        a += 2.0 * math.pi
    return 0.0 if a >= 2.0 * math.pi else a


def meteorological_to_enu(direction_from: float) -> float:
    """Return where the air goes (ENU, rad from +X counter-clockwise, in (-pi, pi]).

    Args:
        direction_from: Where the air comes from, rad clockwise from north.
    """
    return _wrap_pi(-0.5 * math.pi - direction_from)


def enu_to_meteorological(towards: float) -> float:
    """Return where the air comes from (rad clockwise from north, in [0, 2 pi)).

    Args:
        towards: Where the air goes, ENU, rad from +X counter-clockwise.
    """
    return _wrap_2pi(-0.5 * math.pi - towards)


def wind_vector(speed: float, towards: float) -> Vec3:
    """Return the horizontal wind vector, world frame, of a speed (m/s) going towards (ENU, rad)."""
    return (speed * math.cos(towards), speed * math.sin(towards), 0.0)


def meteorological_vector(speed: float, direction_from: float) -> Vec3:
    """Return the horizontal wind vector, world frame, of a speed (m/s) from a meteorological direction."""
    return wind_vector(speed, meteorological_to_enu(direction_from))


def to_meteorological(vector: Sequence[float]) -> tuple[float, float]:
    """Return (horizontal speed m/s, meteorological direction rad) of a world-frame wind vector.

    Calm air (zero horizontal speed) has direction 0.
    """
    speed = math.hypot(vector[0], vector[1])
    if speed == 0.0:
        return 0.0, 0.0
    return speed, enu_to_meteorological(math.atan2(vector[1], vector[0]))


def to_world(wind: npt.ArrayLike, towards: float) -> np.ndarray:
    """Return wind-axes samples (n, 3: u, v, w) in the world frame, the mean wind going towards (rad).

    u points towards `towards` (ENU), v to its left, w up.
    """
    w = np.atleast_2d(np.asarray(wind, dtype=np.float64))
    c, s = math.cos(towards), math.sin(towards)
    out = np.empty_like(w)
    out[:, 0] = c * w[:, 0] - s * w[:, 1]
    out[:, 1] = s * w[:, 0] + c * w[:, 1]
    out[:, 2] = w[:, 2]
    return out


def align_with_mean(velocity: npt.ArrayLike) -> np.ndarray:
    """Return a recorded (n, 3) velocity turned about the vertical so that its mean horizontal wind is +u.

    This takes a sonic anemometer's own axes to wind axes, keeping the fluctuations of direction.
    """
    v = np.atleast_2d(np.asarray(velocity, dtype=np.float64))
    angle = math.atan2(float(np.mean(v[:, 1])), float(np.mean(v[:, 0])))
    return to_world(v, -angle)


# Profile ------------------------------------------------------------------------------------


def at_height(
    vector: Sequence[float], from_height: float, to_height: float, exponent: float = 0.14
) -> Vec3:
    """Return a wind measured at from_height (m) as the power law W(z) = W(z_a) (z/z_a)^exponent gives it at to_height.

    Raises:
        InputError: from_height is not positive.
    """
    k = profile_scale(from_height, to_height, exponent)
    return (k * vector[0], k * vector[1], k * vector[2])


def profile_scale(from_height: float, to_height: float, exponent: float = 0.14) -> float:
    """Return W(to_height) / W(from_height) of the power law (z / z_a)^exponent; 0 at or below ground.

    Raises:
        InputError: from_height is not positive.
    """
    if not from_height > 0.0:
        msg = f'anemometer height must be positive, got {from_height!r} m'
        raise InputError(msg)
    return profile_factor(to_height, from_height, exponent)


# Sources ------------------------------------------------------------------------------------


class WindSource(Protocol):
    """A wind as a function of time."""

    def sample(self, t: npt.ArrayLike) -> np.ndarray:
        """Return the wind (n, 3) in wind axes (u, v, w), m/s, at times t (s)."""
        ...


@dataclass(frozen=True)
class Constant:
    """A steady wind.

    Attributes:
        speed: u, m/s.
    """

    speed: float = 0.0

    def __post_init__(self) -> None:
        _non_negative('constant speed', self.speed)

    def sample(self, t: npt.ArrayLike) -> np.ndarray:
        """Return the wind (n, 3) in wind axes at times t (s)."""
        return _along_u(np.full(_times(t).size, float(self.speed)))


@dataclass(frozen=True)
class Ramp:
    """A wind rising (or falling) linearly, held before and after (the paper's wind tunnel: 0 to 5.3 m/s in 12 s).

    Attributes:
        initial: u before start, m/s.
        final: u from start + duration on, m/s.
        start: When the ramp begins, s.
        duration: Its length, s (0: a step at start).
    """

    initial: float = 0.0
    final: float = 0.0
    start: float = 0.0
    duration: float = 0.0

    def __post_init__(self) -> None:
        _non_negative('ramp initial speed', self.initial)
        _non_negative('ramp final speed', self.final)
        _finite('ramp start', self.start)
        _non_negative('ramp duration', self.duration)

    def sample(self, t: npt.ArrayLike) -> np.ndarray:
        """Return the wind (n, 3) in wind axes at times t (s)."""
        tau = _times(t) - self.start
        if self.duration == 0.0:
            x = (tau >= 0.0).astype(np.float64)
        else:
            x = np.clip(tau / self.duration, 0.0, 1.0)
        return _along_u(self.initial + (self.final - self.initial) * x)


def eog_speed(t: npt.ArrayLike, mean: float, gust: float, period: float = EOG_PERIOD) -> np.ndarray:
    """Return the IEC 61400-1 ed. 3 extreme operating gust, m/s, at times t (s) from its start.

    V(t) = V - 0.37 V_gust sin(3 pi t / T) (1 - cos(2 pi t / T)) for 0 <= t <= T, V otherwise.
    Its maximum, V + 0.74 V_gust, is at T/2; its two dips, V - 0.37 * 1.08 sqrt(0.45) V_gust, at
    T arccos(0.1) / (2 pi) and T minus that.
    """
    tau = _times(t)
    x = tau / period
    dip = 0.37 * gust * np.sin(3.0 * math.pi * x) * (1.0 - np.cos(2.0 * math.pi * x))
    return np.where((tau >= 0.0) & (tau <= period), mean - dip, mean)


@dataclass(frozen=True)
class ExtremeOperatingGust:
    """The IEC 61400-1 ed. 3 extreme operating gust (see eog_speed).

    Attributes:
        mean: V, m/s.
        gust: V_gust, m/s (the gust rises to V + 0.74 V_gust).
        start: When the gust begins, s.
        period: T, s.
    """

    mean: float = 10.0
    gust: float = 5.0
    start: float = 0.0
    period: float = EOG_PERIOD

    def __post_init__(self) -> None:
        _non_negative('gust mean speed', self.mean)
        _non_negative('gust amplitude', self.gust)
        _finite('gust start', self.start)
        _positive('gust period', self.period)

    def sample(self, t: npt.ArrayLike) -> np.ndarray:
        """Return the wind (n, 3) in wind axes at times t (s)."""
        return _along_u(eog_speed(_times(t) - self.start, self.mean, self.gust, self.period))


def turbulence_intensity(turbulence_class: str) -> float:
    """Return I_ref of an IEC 61400-1 turbulence class ('A+', 'A', 'B', 'C').

    Raises:
        ParameterError: Unknown class.
    """
    try:
        return TURBULENCE_CLASSES[turbulence_class.upper()]
    except KeyError:
        msg = f'turbulence class must be one of {", ".join(TURBULENCE_CLASSES)}, got {turbulence_class!r}'
        raise ParameterError(msg) from None


def ntm_sigma(mean: float, intensity: float) -> float:
    """Return sigma_1 = I_ref (0.75 V + 5.6) of the normal turbulence model, m/s."""
    return intensity * (0.75 * mean + 5.6)


def kaimal_length_scale(height: float, component: int = 0) -> float:
    """Return the Kaimal integral length L_k of component 0 (u), 1 (v) or 2 (w) at a height, m.

    L_k = KAIMAL_LENGTH_FACTORS[k] Lambda_1, Lambda_1 = 0.7 min(z, 60 m).
    """
    return KAIMAL_LENGTH_FACTORS[component] * 0.7 * min(height, 60.0)


def kaimal_spectrum(
    f: npt.ArrayLike, sigma: float, length_scale: float, mean: float
) -> np.ndarray:
    """Return the one-sided Kaimal spectrum S(f) = 4 sigma^2 (L/V) / (1 + 6 f L/V)^(5/3), m^2/s^2/Hz.

    Its integral over f from 0 to infinity is sigma^2.
    """
    f = np.asarray(f, dtype=np.float64)
    r = length_scale / mean
    return 4.0 * sigma * sigma * r / (1.0 + 6.0 * f * r) ** (5.0 / 3.0)


def kaimal_series(
    n: int, dt: float, *, mean: float, sigma: float, length_scale: float, rng: np.random.Generator
) -> np.ndarray:
    """Return n samples, dt apart, of a zero-mean fluctuation with the Kaimal spectrum.

    Spectral synthesis with random phases: the sum over f_k = k / (n dt), 0 < k < n/2, of
    sqrt(2 S(f_k) df) cos(2 pi f_k t + phi_k), phi_k uniform on [0, 2 pi), by one inverse FFT. The
    series is periodic with period n dt; its variance over a period is sum S(f_k) df, sigma^2 less
    what lies below df and above the Nyquist frequency 1 / (2 dt).

    Args:
        n: Number of samples (at least 4).
        dt: Sample spacing, s.
        mean: V, m/s (sets the spectrum's time scale L/V).
        sigma: Standard deviation of the spectrum, m/s.
        length_scale: L, m.
        rng: The random generator (phases are drawn from it).
    """
    f = np.fft.rfftfreq(n, dt)
    amplitude = np.sqrt(2.0 * kaimal_spectrum(f, sigma, length_scale, mean) / (n * dt))
    amplitude[0] = 0.0
    if n % 2 == 0:
        amplitude[-1] = 0.0  # the Nyquist term would be real-only: left out
    phase = rng.uniform(0.0, 2.0 * math.pi, size=f.size)
    return np.fft.irfft(0.5 * n * amplitude * np.exp(1j * phase), n)


@dataclass(frozen=True)
class Kaimal:
    """Turbulence about a mean wind with the Kaimal spectrum of IEC 61400-1 ed. 3 (normal turbulence model).

    sigma_1 = I_ref (0.75 V + 5.6), L_1 = 8.1 * 0.7 min(z, 60 m); with three components the lateral
    and vertical ones have sigma 0.8 and 0.5 sigma_1 and lengths 2.7 and 0.66 Lambda_1, independent.
    The series is made once, on a grid of dt over `duration`, from numpy.random.default_rng(seed)
    (components u, v, w in turn); it repeats after `duration` (the synthesis is periodic, so
    seamlessly) and is interpolated linearly between grid points.

    Attributes:
        mean: V, m/s (positive).
        intensity: I_ref (turbulence_intensity gives it for a class).
        height: z of the anemometer, m (sets the length scale).
        seed: Seed of the random phases.
        duration: Period of the series, s.
        dt: Grid spacing, s.
        components: 1 (u only) or 3 (u, v, w).
    """

    mean: float = 10.0
    intensity: float = TURBULENCE_CLASSES['B']
    height: float = 10.0
    seed: int = 0
    duration: float = 3600.0
    dt: float = 0.05
    components: int = 1
    _series: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _positive('turbulence mean speed', self.mean)
        _non_negative('turbulence intensity', self.intensity)
        _positive('turbulence height', self.height)
        _positive('turbulence dt', self.dt)
        _positive('turbulence duration', self.duration)
        if self.components not in (1, 3):
            msg = f'turbulence components must be 1 or 3, got {self.components!r}'
            raise ParameterError(msg)
        n = round(self.duration / self.dt)
        if n < 4 or n > 100_000_000:
            msg = f'turbulence duration / dt must be in [4, 1e8] samples, got {n}'
            raise ParameterError(msg)
        rng = np.random.default_rng(self.seed)
        sigma = ntm_sigma(self.mean, self.intensity)
        series = np.zeros((n, 3))
        for k in range(self.components):
            series[:, k] = kaimal_series(
                n, self.dt, mean=self.mean, sigma=KAIMAL_SIGMA_RATIOS[k] * sigma,
                length_scale=kaimal_length_scale(self.height, k), rng=rng,
            )
        series[:, 0] += self.mean
        series.setflags(write=False)
        object.__setattr__(self, '_series', series)

    @property
    def sigma(self) -> float:
        """Return sigma_1 of the u component's spectrum, m/s."""
        return ntm_sigma(self.mean, self.intensity)

    @property
    def series(self) -> np.ndarray:
        """Return the grid series (n, 3) in wind axes, sample k at k dt (read-only)."""
        return self._series

    def sample(self, t: npt.ArrayLike) -> np.ndarray:
        """Return the wind (n, 3) in wind axes at times t (s)."""
        n = self._series.shape[0]
        p = _times(t) / self.dt
        k = np.rint(p)
        p = np.where(np.abs(p - k) < 1e-9, k, p)
        i = np.floor(p)
        frac = (p - i)[:, None]
        i0 = np.mod(i, n).astype(np.int64)
        i1 = np.mod(i0 + 1, n)
        return self._series[i0] * (1.0 - frac) + self._series[i1] * frac


@dataclass(frozen=True, eq=False)
class Recorded:
    """A recorded series, interpolated linearly between samples and held before the first and after the last.

    Attributes:
        time: Sample times, s, strictly increasing.
        velocity: (n, 3) wind axes, m/s.
    """

    time: np.ndarray
    velocity: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=np.float64).ravel()
        v = np.atleast_2d(np.asarray(self.velocity, dtype=np.float64))
        if t.size == 0 or v.shape != (t.size, 3):
            msg = f'recorded wind needs n times and (n, 3) velocities, got {t.shape} and {v.shape}'
            raise ParameterError(msg)
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            msg = 'recorded wind has non-finite samples'
            raise ParameterError(msg)
        if np.any(np.diff(t) <= 0.0):
            k = int(np.argmax(np.diff(t) <= 0.0))
            msg = f'recorded wind times must increase, got {t[k]!r} then {t[k + 1]!r} s'
            raise ParameterError(msg)
        t.setflags(write=False)
        v.setflags(write=False)
        object.__setattr__(self, 'time', t)
        object.__setattr__(self, 'velocity', v)

    def sample(self, t: npt.ArrayLike) -> np.ndarray:
        """Return the wind (n, 3) in wind axes at times t (s)."""
        tt = _times(t)
        return np.column_stack([np.interp(tt, self.time, self.velocity[:, k]) for k in range(3)])


# The 3-second gust ----------------------------------------------------------------------------


def rolling_mean(
    times: npt.ArrayLike,
    values: npt.ArrayLike,
    at: npt.ArrayLike | None = None,
    *,
    window: float = GUST_WINDOW,
) -> np.ndarray:
    """Return the rolling mean over the last `window` s of a signal held from each sample to the next.

    The 3-second gust of a speed series (see the module doc). At a time before the first sample
    the result is NaN; with less than `window` of history it is the mean of the history so far.

    Args:
        times: Sample times, s, increasing.
        values: Samples.
        at: Times to evaluate at, s (default: the sample times).
        window: Averaging time, s.
    """
    t = np.asarray(times, dtype=np.float64).ravel()
    v = np.asarray(values, dtype=np.float64).ravel()
    x = t if at is None else _times(at)
    integral = np.concatenate(([0.0], np.cumsum(v[:-1] * np.diff(t))))

    def held_integral(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        i = np.clip(np.searchsorted(t, y, side='right') - 1, 0, t.size - 1)
        return integral[i] + v[i] * (y - t[i]), v[i]

    lo = np.maximum(x - window, t[0])
    span = x - lo
    upper, now = held_integral(x)
    lower, _ = held_integral(lo)
    with np.errstate(invalid='ignore', divide='ignore'):
        mean = np.where(span > 0.0, (upper - lower) / np.where(span > 0.0, span, 1.0), now)
    return np.where(x < t[0], np.nan, mean)


class GustMeter:
    """The 3-second gust of a stream of speeds, as rolling_mean defines it, kept as samples arrive."""

    def __init__(self, window: float = GUST_WINDOW) -> None:
        """Average over window s."""
        self._window_ns = stamps.from_seconds(_positive('gust window', window))
        self._samples: deque[tuple[int, float]] = deque()
        self._first_ns: int | None = None

    @property
    def window(self) -> float:
        """Return the averaging time, s."""
        return self._window_ns * 1e-9

    def reset(self) -> None:
        """Forget every sample."""
        self._samples.clear()
        self._first_ns = None

    def add(self, time_ns: int, speed: float) -> None:
        """Take a sample at time_ns (a sample at the time of the last one replaces it).

        Raises:
            InputError: The time is before the last sample, or the speed is not finite.
        """
        speed = float(speed)
        if not math.isfinite(speed):
            msg = f'gust sample is not finite: {speed!r}'
            raise InputError(msg)
        s = self._samples
        if s and time_ns < s[-1][0]:
            msg = f'gust sample at {time_ns} ns is before the last one at {s[-1][0]} ns'
            raise InputError(msg)
        if s and time_ns == s[-1][0]:
            s.pop()
        s.append((time_ns, speed))
        if self._first_ns is None:
            self._first_ns = time_ns
        # Keep the sample that holds at the start of any window still to come.
        while len(s) > 1 and s[1][0] <= time_ns - self._window_ns:
            s.popleft()

    def value(self, now_ns: int) -> float | None:
        """Return the gust at now_ns, m/s; None before any sample.

        Raises:
            InputError: now_ns is before the last sample.
        """
        s = self._samples
        if not s or self._first_ns is None:
            return None
        if now_ns < s[-1][0]:
            msg = f'gust asked at {now_ns} ns, before the last sample at {s[-1][0]} ns'
            raise InputError(msg)
        lo = max(now_ns - self._window_ns, self._first_ns)
        span = now_ns - lo
        if span == 0:
            return s[-1][1]
        total = 0.0
        for k, (t, v) in enumerate(s):
            end = s[k + 1][0] if k + 1 < len(s) else now_ns
            a = max(t, lo)
            if end > a:
                total += v * (end - a)
        return total / span


# Fusion -------------------------------------------------------------------------------------


class AnemometerReading(NamedTuple):
    """An anemometer's latest reading."""

    vector: Vec3
    """Wind vector, world frame, m/s, at the anemometer."""
    gust: float
    """Its 3-second gust, m/s, at the anemometer."""
    height: float
    """Mounting height, m."""
    time_ns: int
    """When it was taken, ns."""


class FusedWind(NamedTuple):
    """The wind that fusion takes (see the module doc)."""

    source: int
    """Index of the reading taken."""
    vector: Vec3
    """Its wind vector at the reference height, m/s."""
    gust: float
    """Its 3-second gust at the reference height, m/s."""
    fresh: bool
    """False if no reading was fresh (the most recent one was taken)."""


def fuse(
    readings: Sequence[AnemometerReading | None],
    *,
    now_ns: int,
    timeout: float,
    reference_height: float,
    exponent: float = 0.14,
    profile: str = 'power_law',
) -> FusedWind | None:
    """Return the fused wind of several anemometers: the highest fresh 3-second gust (see the module doc).

    Args:
        readings: Each anemometer's latest reading, None if it has sent none.
        now_ns: The time now, ns.
        timeout: Age beyond which a reading is stale, s (0: never stale).
        reference_height: Height the readings are brought to (the boom tip), m.
        exponent: Of the power-law profile.
        profile: 'power_law', or 'none' to take readings as they are.

    Returns:
        The fused wind, None if no anemometer has sent anything.
    """
    scaled: list[tuple[int, Vec3, float, int]] = []
    for i, r in enumerate(readings):
        if r is None:
            continue
        k = profile_scale(r.height, reference_height, exponent) if profile == 'power_law' else 1.0
        vector = (k * r.vector[0], k * r.vector[1], k * r.vector[2])
        scaled.append((i, vector, k * r.gust, r.time_ns))
    if not scaled:
        return None
    limit_ns = stamps.from_seconds(timeout)
    fresh = [x for x in scaled if timeout <= 0.0 or now_ns - x[3] <= limit_ns]
    if fresh:
        best = max(fresh, key=lambda x: (x[2], -x[0]))
        return FusedWind(best[0], best[1], best[2], True)
    last = max(scaled, key=lambda x: (x[3], -x[0]))
    return FusedWind(last[0], last[1], last[2], False)
