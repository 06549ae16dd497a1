"""Parameters of the simulation: frozen dataclasses in SI units, validated at construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar, Literal

from .checks import choice as _choice
from .checks import finite as _finite
from .checks import non_negative as _non_negative
from .checks import positive as _positive
from .checks import vector as _vector
from .errors import ParameterError

JOINT_NAMES: tuple[str, ...] = ('slew', 'telescope', 'luff', 'winch')
"""The crane's joints, in the order used everywhere (positions, velocities, commands)."""

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class LoadParams:
    """The rigid box hanging from the rope.

    Attributes:
        mass: Mass m, kg.
        size: Box edges (a, b, c) along body x, y, z, m.
        hook_offset: Hook point h_B in the body frame from the centre of mass, m;
            None means the top-face centre (0, 0, c/2).
        drag_coefficient: C_D, dimensionless.
        inertia: Principal moments (Jx, Jy, Jz) about the centre of mass, kg m^2;
            None means a homogeneous box m/12 (b^2+c^2, a^2+c^2, a^2+b^2).
    """

    mass: float = 1200.0
    size: Vec3 = (2.21, 0.85, 0.85)
    hook_offset: Vec3 | None = None
    drag_coefficient: float = 1.05
    inertia: Vec3 | None = None

    SMALLEST_MASS: ClassVar[float] = 1.0e-3
    """The lightest load, kg: below it the inverse mass matrix of the integrator overflows."""

    def __post_init__(self) -> None:
        _positive('load.mass', self.mass)
        if self.mass < self.SMALLEST_MASS:
            msg = f'load.mass must be at least {self.SMALLEST_MASS:g} kg, got {self.mass!r}'
            raise ParameterError(msg)
        size = _vector('load.size', self.size, 3)
        for i, v in enumerate(size):
            _positive(f'load.size[{i}]', v)
        object.__setattr__(self, 'size', size)
        if self.hook_offset is None:
            object.__setattr__(self, 'hook_offset', (0.0, 0.0, 0.5 * size[2]))
        hook = _vector('load.hook_offset', self.hook_offset, 3)
        for i, (h, s) in enumerate(zip(hook, size)):
            if abs(h) > 0.5 * s * (1.0 + 1e-12):
                msg = (
                    f'load.hook_offset[{i}] = {h!r} m lies outside the box '
                    f'(half size {0.5 * s!r} m along that axis)'
                )
                raise ParameterError(msg)
        object.__setattr__(self, 'hook_offset', hook)
        _non_negative('load.drag_coefficient', self.drag_coefficient)
        if self.inertia is not None:
            inertia = _vector('load.inertia', self.inertia, 3)
            for i, v in enumerate(inertia):
                _positive(f'load.inertia[{i}]', v)
            object.__setattr__(self, 'inertia', inertia)
        moments = self.principal_inertia
        if not all(math.isfinite(j) and j > 0.0 for j in moments):
            msg = (
                f'load.mass = {self.mass!r} kg with load.size = {list(size)!r} m gives the moments '
                f'of inertia {list(moments)!r}: out of range'
            )
            raise ParameterError(msg)

    @property
    def principal_inertia(self) -> Vec3:
        """Return (Jx, Jy, Jz), kg m^2."""
        if self.inertia is not None:
            return self.inertia  # type: ignore[return-value]
        a, b, c = self.size
        k = self.mass / 12.0
        return (k * (b * b + c * c), k * (a * a + c * c), k * (a * a + b * b))


@dataclass(frozen=True)
class RopeParams:
    """The rope from the boom tip to the hook.

    Attributes:
        length: Initial paid-out length chi(0), m (the winch joint's initial position).
        model: 'rigid' (inextensible, tension solved as a constraint force) or 'elastic'.
        stiffness: Axial stiffness EA of the elastic rope, N.
        damping: Axial damping of the elastic rope, N s/m (acts only while taut).
    """

    length: float = 3.0
    model: Literal['rigid', 'elastic'] = 'rigid'
    stiffness: float = 5.0e7
    damping: float = 1.0e5

    def __post_init__(self) -> None:
        _positive('rope.length', self.length)
        _choice('rope.model', self.model, ('rigid', 'elastic'))
        _positive('rope.stiffness', self.stiffness)
        _non_negative('rope.damping', self.damping)


@dataclass(frozen=True)
class AeroParams:
    """The air and how the wind acts on the load.

    Attributes:
        air_density: rho, kg/m^3.
        relative_velocity: Use v_r = W - v (aerodynamic damping) instead of the paper's v_r = W.
        profile: 'none' (the paper: the anemometer's wind acts at the load) or 'power_law'.
        anemometer_mount: 'boom_tip' (z_a is the boom tip's height, moving with the crane) or
            'fixed' (z_a is anemometer_height).
        anemometer_height: z_a of the power-law profile with a fixed mount, m above ground.
        profile_exponent: Exponent of the power law, dimensionless.
    """

    air_density: float = 1.225
    relative_velocity: bool = False
    profile: Literal['none', 'power_law'] = 'none'
    anemometer_height: float = 10.0
    profile_exponent: float = 0.14
    anemometer_mount: Literal['boom_tip', 'fixed'] = 'boom_tip'

    def __post_init__(self) -> None:
        _non_negative('air.density', self.air_density)
        object.__setattr__(self, 'relative_velocity', bool(self.relative_velocity))
        _choice('wind.profile', self.profile, ('none', 'power_law'))
        _choice('wind.anemometer_mount', self.anemometer_mount, ('boom_tip', 'fixed'))
        _positive('wind.anemometer_height', self.anemometer_height)
        _non_negative('wind.profile_exponent', self.profile_exponent)


@dataclass(frozen=True)
class JointLimits:
    """An actuator's limits, in the joint's units (rad or m).

    Attributes:
        min: Lowest position.
        max: Highest position.
        max_velocity: Speed limit (> 0).
        max_acceleration: Acceleration limit (> 0); the ramp time to full speed is v/a.
    """

    min: float
    max: float
    max_velocity: float
    max_acceleration: float

    def check(self, name: str) -> None:
        """Validate the limits of the joint called name.

        Raises:
            ParameterError: A limit is not finite, not positive, or min > max.
        """
        lo = _finite(f'joints.{name}.min', self.min)
        hi = _finite(f'joints.{name}.max', self.max)
        if lo > hi:
            msg = f'joints.{name}.min = {lo!r} is greater than joints.{name}.max = {hi!r}'
            raise ParameterError(msg)
        _positive(f'joints.{name}.max_velocity', self.max_velocity)
        _positive(f'joints.{name}.max_acceleration', self.max_acceleration)


def _default_limits() -> tuple[JointLimits, JointLimits, JointLimits, JointLimits]:
    return (
        JointLimits(-1.0e6, 1.0e6, 0.3, 0.4),
        JointLimits(4.0, 20.0, 0.2, 0.2),
        JointLimits(0.0, 1.4, 0.05, 0.05),
        JointLimits(0.1, 40.0, 0.3, 0.3),
    )


@dataclass(frozen=True)
class CraneParams:
    """The rotary crane that moves the rope's upper end (paper Fig. 13).

    Attributes:
        pivot_radius: R0, radius of the jib pivot from the slew axis, m.
        pivot_height: Z0, height of the jib pivot, m.
        initial_slew: alpha(0), rad.
        initial_telescope: l(0), m.
        initial_luff: beta(0), rad.
        limits: Limits of slew, telescope, luff, winch, in JOINT_NAMES order.
    """

    pivot_radius: float = 1.25
    pivot_height: float = 1.55
    initial_slew: float = 0.5 * math.pi
    initial_telescope: float = 8.0
    initial_luff: float = math.radians(20.0)
    limits: tuple[JointLimits, JointLimits, JointLimits, JointLimits] = field(
        default_factory=_default_limits
    )

    def __post_init__(self) -> None:
        _non_negative('crane.pivot_radius', self.pivot_radius)
        _finite('crane.pivot_height', self.pivot_height)
        _finite('crane.initial.slew', self.initial_slew)
        _finite('crane.initial.telescope', self.initial_telescope)
        _finite('crane.initial.luff', self.initial_luff)
        if len(self.limits) != len(JOINT_NAMES):
            msg = f'crane limits must name {len(JOINT_NAMES)} joints, got {len(self.limits)}'
            raise ParameterError(msg)
        for name, lim in zip(JOINT_NAMES, self.limits):
            lim.check(name)


@dataclass(frozen=True)
class InitialParams:
    """The load's initial state relative to the hanging equilibrium.

    Attributes:
        rope_angles: Rope from vertical, (about world x, about world y), rad.
        bryant_angles: (Psi, theta, Phi) of the load, rad (R = Rx Ry Rz).
        angular_velocity: omega in the body frame, rad/s.
    """

    rope_angles: tuple[float, float] = (0.0, 0.0)
    bryant_angles: Vec3 = (0.0, 0.0, 0.0)
    angular_velocity: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        angles = _vector('initial.rope_angles', self.rope_angles, 2)
        for i, v in enumerate(angles):
            if abs(v) >= 0.5 * math.pi:
                msg = f'initial.rope_angles[{i}] = {v!r} rad must be below pi/2 in magnitude'
                raise ParameterError(msg)
        object.__setattr__(self, 'rope_angles', angles)
        object.__setattr__(
            self, 'bryant_angles', _vector('initial.bryant_angles', self.bryant_angles, 3)
        )
        object.__setattr__(
            self,
            'angular_velocity',
            _vector('initial.angular_velocity', self.angular_velocity, 3),
        )


@dataclass(frozen=True)
class IntegratorParams:
    """The fixed-rate stepper.

    Attributes:
        rate_hz: Tick rate; every tick advances 1/rate_hz s of sim time.
        rtol: Relative tolerance of the Dormand-Prince 5(4) error control.
        atol: Absolute tolerance of the error control.
        max_steps_per_tick: Step budget of one tick before it is declared failed.
    """

    rate_hz: float = 100.0
    rtol: float = 1.0e-8
    atol: float = 1.0e-10
    max_steps_per_tick: int = 10000

    SMALLEST_RATE_HZ: ClassVar[float] = 1.0e-3
    """The lowest tick rate, Hz: a tick of 1000 s (smaller ones overflow the tick length in ns)."""
    SMALLEST_TOLERANCE: ClassVar[float] = 1.0e-30
    """The smallest rtol and atol: below it the error norm divides by zero at a zero state."""

    def __post_init__(self) -> None:
        _positive('rate_hz', self.rate_hz)
        if self.rate_hz > 1.0e6:
            msg = f'rate_hz must be at most 1e6, got {self.rate_hz!r}'
            raise ParameterError(msg)
        if self.rate_hz < self.SMALLEST_RATE_HZ:
            msg = f'rate_hz must be at least {self.SMALLEST_RATE_HZ:g} Hz, got {self.rate_hz!r}'
            raise ParameterError(msg)
        _positive('integrator.rtol', self.rtol)
        _positive('integrator.atol', self.atol)
        for name, value in (('integrator.rtol', self.rtol), ('integrator.atol', self.atol)):
            if value < self.SMALLEST_TOLERANCE:
                msg = f'{name} must be at least {self.SMALLEST_TOLERANCE:g}, got {value!r}'
                raise ParameterError(msg)
        if int(self.max_steps_per_tick) < 1:
            msg = f'integrator.max_steps_per_tick must be at least 1, got {self.max_steps_per_tick!r}'
            raise ParameterError(msg)

    @property
    def dt_ns(self) -> int:
        """Return the tick length in integer nanoseconds."""
        return round(1.0e9 / self.rate_hz)


@dataclass(frozen=True)
class InputParams:
    """How held inputs age.

    Attributes:
        wind_direction: Direction the air moves to of a wind-speed message, rad, ENU
            (0 = +X, pi/2 = +Y).
        wind_timeout: Age after which a wind input is stale, s (0: never).
        wind_stale_policy: 'hold' keeps the last wind, 'zero' drops to calm.
        command_timeout: Age after which a velocity command falls to zero (dead man), s (0: never).
    """

    wind_direction: float = 0.0
    wind_timeout: float = 2.0
    wind_stale_policy: Literal['hold', 'zero'] = 'hold'
    command_timeout: float = 0.5

    def __post_init__(self) -> None:
        _finite('wind.direction', self.wind_direction)
        _non_negative('wind.timeout', self.wind_timeout)
        _choice('wind.stale_policy', self.wind_stale_policy, ('hold', 'zero'))
        _non_negative('commands.timeout', self.command_timeout)


@dataclass(frozen=True)
class SimParams:
    """Everything the simulation needs."""

    load: LoadParams = field(default_factory=LoadParams)
    rope: RopeParams = field(default_factory=RopeParams)
    aero: AeroParams = field(default_factory=AeroParams)
    crane: CraneParams = field(default_factory=CraneParams)
    initial: InitialParams = field(default_factory=InitialParams)
    integrator: IntegratorParams = field(default_factory=IntegratorParams)
    inputs: InputParams = field(default_factory=InputParams)
    gravity: float = 9.81

    def __post_init__(self) -> None:
        _positive('gravity', self.gravity)
        winch = self.crane.limits[3]
        if not winch.min <= self.rope.length <= winch.max:
            msg = (
                f'rope.length = {self.rope.length!r} m lies outside the winch limits '
                f'[{winch.min!r}, {winch.max!r}]'
            )
            raise ParameterError(msg)
        for name, lim, value in zip(
            JOINT_NAMES[:3],
            self.crane.limits[:3],
            (self.crane.initial_slew, self.crane.initial_telescope, self.crane.initial_luff),
        ):
            if not lim.min <= value <= lim.max:
                msg = (
                    f'crane.initial.{name} = {value!r} lies outside '
                    f'[joints.{name}.min, joints.{name}.max] = [{lim.min!r}, {lim.max!r}]'
                )
                raise ParameterError(msg)
