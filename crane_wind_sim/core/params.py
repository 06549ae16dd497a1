"""Parameters of the simulation: frozen dataclasses in SI units, validated at construction.

The records keep the attribute structure the core reads (params.crane.limits[j].max_velocity);
their defaults and the checks of their fields come from the parameter schema (core/schema.py),
where each parameter names its field. Only the rules between fields are written here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from ..errors import ParameterError
from . import schema
from .schema import CORE_DEFAULTS as _D
from .schema import JOINT_NAMES, AnemometerMount, RopeModel, StalePolicy, WindProfile, check_fields

__all__ = [
    'JOINT_NAMES', 'AeroParams', 'BaseParams', 'CraneParams', 'HookParams', 'InitialParams', 'InputParams',
    'IntegratorParams', 'JointLimits', 'LoadParams', 'RopeParams', 'SimParams', 'StabilityParams',
]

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

    mass: float = _D['load.mass']
    size: Vec3 = _D['load.size']
    hook_offset: Vec3 | None = _D['load.hook_offset']
    drag_coefficient: float = _D['load.drag_coefficient']
    inertia: Vec3 | None = _D['load.inertia']

    SMALLEST_MASS: ClassVar[float] = schema.SMALLEST_MASS
    """The lightest load, kg: below it the inverse mass matrix of the integrator overflows."""

    def __post_init__(self) -> None:
        check_fields(self, 'load')
        size = self.size
        if self.hook_offset is None:
            object.__setattr__(self, 'hook_offset', (0.0, 0.0, 0.5 * size[2]))
        hook: Vec3 = self.hook_offset  # type: ignore[assignment]  # set just above
        for i, (h, s) in enumerate(zip(hook, size)):
            if abs(h) > 0.5 * s * (1.0 + 1e-12):
                msg = (
                    f'load.hook_offset[{i}] = {h!r} m lies outside the box '
                    f'(half size {0.5 * s!r} m along that axis)'
                )
                raise ParameterError(msg)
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
        diameter: Diameter for the wind drag on the rope, m (0: none).
        drag_coefficient: Drag coefficient of the rope across the wind (0: none).
    """

    length: float = _D['rope.length']
    model: RopeModel = _D['rope.model']
    stiffness: float = _D['rope.stiffness']
    damping: float = _D['rope.damping']
    diameter: float = _D['rope.diameter']
    drag_coefficient: float = _D['rope.drag_coefficient']

    def __post_init__(self) -> None:
        check_fields(self, 'rope')

    @property
    def drag(self) -> bool:
        """Tell whether the wind acts on the rope."""
        return self.diameter > 0.0 and self.drag_coefficient > 0.0


@dataclass(frozen=True)
class HookParams:
    """The hook block between the rope and the sling (core/hook.py).

    Attributes:
        mass: Mass of the hook block, kg; 0: no hook block, the rope holds the load directly.
        drag_area: Its drag area C_D A, m^2.
        sling_length: The sling from the hook to the load's hook point, m.
    """

    mass: float = _D['hook.mass']
    drag_area: float = _D['hook.drag_area']
    sling_length: float = _D['hook.sling_length']

    def __post_init__(self) -> None:
        check_fields(self, 'hook')

    @property
    def enabled(self) -> bool:
        """Tell whether there is a hook block."""
        return self.mass > 0.0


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

    air_density: float = _D['aero.air_density']
    relative_velocity: bool = _D['aero.relative_velocity']
    profile: WindProfile = _D['aero.profile']
    anemometer_height: float = _D['aero.anemometer_height']
    profile_exponent: float = _D['aero.profile_exponent']
    anemometer_mount: AnemometerMount = _D['aero.anemometer_mount']

    def __post_init__(self) -> None:
        check_fields(self, 'aero')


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
        check_fields(self, f'crane.limits[{JOINT_NAMES.index(name)}]')
        lo, hi = float(self.min), float(self.max)
        if lo > hi:
            msg = f'joints.{name}.min = {lo!r} is greater than joints.{name}.max = {hi!r}'
            raise ParameterError(msg)


def _default_limits() -> tuple[JointLimits, JointLimits, JointLimits, JointLimits]:
    def limits(i: int) -> JointLimits:
        at: dict[str, Any] = {f.name: _D[f'crane.limits[{i}].{f.name}'] for f in fields(JointLimits)}
        return JointLimits(**at)

    return (limits(0), limits(1), limits(2), limits(3))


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

    pivot_radius: float = _D['crane.pivot_radius']
    pivot_height: float = _D['crane.pivot_height']
    initial_slew: float = _D['crane.initial_slew']
    initial_telescope: float = _D['crane.initial_telescope']
    initial_luff: float = _D['crane.initial_luff']
    limits: tuple[JointLimits, JointLimits, JointLimits, JointLimits] = field(
        default_factory=_default_limits
    )

    def __post_init__(self) -> None:
        check_fields(self, 'crane')
        if len(self.limits) != len(JOINT_NAMES):
            msg = f'crane limits must name {len(JOINT_NAMES)} joints, got {len(self.limits)}'
            raise ParameterError(msg)
        for name, lim in zip(JOINT_NAMES, self.limits):
            lim.check(name)


@dataclass(frozen=True)
class InitialParams:
    """The load's initial state relative to the hanging equilibrium.

    Attributes:
        rope_angles: Rope from vertical, (theta_x, theta_y), rad: the rope is straight down turned
            by theta_x about world x, then by theta_y about world y.
        bryant_angles: (Psi, theta, Phi) of the load, rad (R = Rx Ry Rz).
        angular_velocity: omega in the body frame, rad/s.
    """

    rope_angles: tuple[float, float] = _D['initial.rope_angles']
    bryant_angles: Vec3 = _D['initial.bryant_angles']
    angular_velocity: Vec3 = _D['initial.angular_velocity']

    def __post_init__(self) -> None:
        check_fields(self, 'initial')
        for i, v in enumerate(self.rope_angles):
            if abs(v) >= 0.5 * math.pi:
                msg = f'initial.rope_angles[{i}] = {v!r} rad must be below pi/2 in magnitude'
                raise ParameterError(msg)


@dataclass(frozen=True)
class IntegratorParams:
    """The fixed-rate stepper.

    Attributes:
        rate_hz: Tick rate; every tick advances 1/rate_hz s of sim time.
        rtol: Relative tolerance of the Dormand-Prince 5(4) error control.
        atol: Absolute tolerance of the error control.
        max_steps_per_tick: Step budget of one tick before it is declared failed.
    """

    rate_hz: float = _D['integrator.rate_hz']
    rtol: float = _D['integrator.rtol']
    atol: float = _D['integrator.atol']
    max_steps_per_tick: int = _D['integrator.max_steps_per_tick']

    SMALLEST_RATE_HZ: ClassVar[float] = schema.SMALLEST_RATE_HZ
    """The lowest tick rate, Hz: a tick of 1000 s (smaller ones overflow the tick length in ns)."""
    SMALLEST_TOLERANCE: ClassVar[float] = schema.SMALLEST_TOLERANCE
    """The smallest rtol and atol: below it the error norm divides by zero at a zero state."""

    def __post_init__(self) -> None:
        check_fields(self, 'integrator')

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

    wind_direction: float = _D['inputs.wind_direction']
    wind_timeout: float = _D['inputs.wind_timeout']
    wind_stale_policy: StalePolicy = _D['inputs.wind_stale_policy']
    command_timeout: float = _D['inputs.command_timeout']

    def __post_init__(self) -> None:
        check_fields(self, 'inputs')


@dataclass(frozen=True)
class BaseParams:
    """The crane base's own motion from the parameters: a sea state and a tilt (core/base.py).

    Attributes:
        heave_amplitude, heave_period, heave_phase: Heave A sin(2 pi t / T + phase), m, s, rad.
        roll_amplitude, roll_period, roll_phase: Roll about the base's x axis, rad, s, rad.
        pitch_amplitude, pitch_period, pitch_phase: Pitch about its y axis, rad, s, rad.
        tilt: Static (roll, pitch), rad.

    A harmonic with amplitude 0 or period 0 is off.
    """

    heave_amplitude: float = _D['base.heave_amplitude']
    heave_period: float = _D['base.heave_period']
    heave_phase: float = _D['base.heave_phase']
    roll_amplitude: float = _D['base.roll_amplitude']
    roll_period: float = _D['base.roll_period']
    roll_phase: float = _D['base.roll_phase']
    pitch_amplitude: float = _D['base.pitch_amplitude']
    pitch_period: float = _D['base.pitch_period']
    pitch_phase: float = _D['base.pitch_phase']
    tilt: tuple[float, float] = _D['base.tilt']

    def __post_init__(self) -> None:
        check_fields(self, 'base')

    @property
    def heave(self) -> Vec3:
        """Return (amplitude, period, phase) of the heave."""
        return (self.heave_amplitude, self.heave_period, self.heave_phase)

    @property
    def roll(self) -> Vec3:
        """Return (amplitude, period, phase) of the roll."""
        return (self.roll_amplitude, self.roll_period, self.roll_phase)

    @property
    def pitch(self) -> Vec3:
        """Return (amplitude, period, phase) of the pitch."""
        return (self.pitch_amplitude, self.pitch_period, self.pitch_phase)

    @property
    def moves(self) -> bool:
        """Tell whether the parameters move the base (a harmonic on, or a tilt)."""
        return any(a != 0.0 and t > 0.0 for a, t, _ in (self.heave, self.roll, self.pitch)) or any(self.tilt)


@dataclass(frozen=True)
class StabilityParams:
    """The crane's masses and outrigger pads, for the reactions and the tipping margin (core/stability.py).

    Attributes:
        enabled: Compute them (False: not modelled; the records hold NaN).
        carrier_mass: The carrier's mass, kg.
        carrier_centre_of_mass: Its centre of mass in the carrier (world) frame, m.
        superstructure_mass: The superstructure with its counterweight, kg.
        superstructure_centre_of_mass: Its centre of mass in the slewing frame (x along the boom), m.
        boom_mass: The boom's mass, kg.
        boom_centre_fraction: Its centre of mass along the jib, as a fraction of the jib length.
        pads_x, pads_y: The four pads in the carrier frame, m, counter-clockwise, a convex quadrilateral.
    """

    enabled: bool = _D['stability.enabled']
    carrier_mass: float = _D['stability.carrier_mass']
    carrier_centre_of_mass: Vec3 = _D['stability.carrier_centre_of_mass']
    superstructure_mass: float = _D['stability.superstructure_mass']
    superstructure_centre_of_mass: Vec3 = _D['stability.superstructure_centre_of_mass']
    boom_mass: float = _D['stability.boom_mass']
    boom_centre_fraction: float = _D['stability.boom_centre_fraction']
    pads_x: tuple[float, float, float, float] = _D['stability.pads_x']
    pads_y: tuple[float, float, float, float] = _D['stability.pads_y']

    def __post_init__(self) -> None:
        check_fields(self, 'stability')
        x, y = self.pads_x, self.pads_y
        for i in range(4):
            j, k = (i + 1) % 4, (i + 2) % 4
            turn = (x[j] - x[i]) * (y[k] - y[j]) - (y[j] - y[i]) * (x[k] - x[j])
            if not turn > 0.0:
                msg = (
                    f'stability.pads.x = {list(x)!r}, stability.pads.y = {list(y)!r} m: the pads must form a '
                    f'convex quadrilateral, counter-clockwise (pads {i}, {j}, {k} turn clockwise or lie on a line)'
                )
                raise ParameterError(msg)


@dataclass(frozen=True)
class SimParams:
    """Everything the simulation needs."""

    load: LoadParams = field(default_factory=LoadParams)
    rope: RopeParams = field(default_factory=RopeParams)
    hook: HookParams = field(default_factory=HookParams)
    aero: AeroParams = field(default_factory=AeroParams)
    crane: CraneParams = field(default_factory=CraneParams)
    initial: InitialParams = field(default_factory=InitialParams)
    integrator: IntegratorParams = field(default_factory=IntegratorParams)
    inputs: InputParams = field(default_factory=InputParams)
    base: BaseParams = field(default_factory=BaseParams)
    stability: StabilityParams = field(default_factory=StabilityParams)
    gravity: float = _D['gravity']

    def __post_init__(self) -> None:
        check_fields(self, '')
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
