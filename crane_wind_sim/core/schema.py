"""The parameter schema: every parameter of the node and the offline simulator, declared once.

Each ParamSpec names a parameter as ROS sees it (flat dotted name, ROS type, default, unit,
bounds, choices, read-only flag, description) and, for the parameters the core takes, where it
lands in SimParams (its attribute path, e.g. 'aero.air_density' or 'crane.limits[3].max').
Everything else is derived from this one table:

- the ROS parameter descriptors (ros/parameters.py) and the node's declarations;
- the checks of parameter files, overrides and runtime sets (config.check_value);
- config.to_sim_params, by the targets (from_values below);
- the core's checks: each SimParams record checks its fields by their specs (check_fields);
- the defaults of the SimParams records (core_default);
- the parameter tables of docs/interface.md (test/docs_tables.py).

Bounds are read in two ways. A parameter file, an override or a runtime set is refused outside
the closed range [low, high] (what a ROS descriptor can state), and array elements only outside
+-LARGEST. The core refuses more: low itself where low_open (a rate or a mass of 0), array
elements out of range and arrays of the wrong length. Its messages name the parameter.

The module is pure Python (no rclpy): the core's records read it, so it lives in the core.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

from ..errors import ParameterError
from . import safety
from .checks import _bound, choice, finite, non_negative, positive, vector
from .wind import meteorological_to_enu

ROS_TYPES: dict[str, int] = {
    'bool': 1, 'integer': 2, 'double': 3, 'string': 4, 'byte_array': 5, 'bool_array': 6,
    'integer_array': 7, 'double_array': 8, 'string_array': 9,
}
"""The ROS parameter types by name (a ParamSpec's kind) -> rcl_interfaces/msg/ParameterType code."""

JOINT_NAMES: tuple[str, ...] = ('slew', 'telescope', 'luff', 'winch')
"""The crane's joints, in the order used everywhere (positions, velocities, commands)."""

RopeModel = Literal['rigid', 'elastic']
WindProfile = Literal['none', 'power_law']
AnemometerMount = Literal['boom_tip', 'fixed']
StalePolicy = Literal['hold', 'zero']
CommandInterface = Literal['velocity', 'position']
DirectionConvention = Literal['enu_towards', 'met_from']

SMALLEST_RATE_HZ = 1.0e-3
"""The lowest non-zero rate of a tick, a timer or a real-time factor, Hz (smaller ones overflow)."""
SMALLEST_TOLERANCE = 1.0e-30
"""The smallest rtol and atol: below it the error norm divides by zero at a zero state."""
SMALLEST_MASS = 1.0e-3
"""The lightest load, kg: below it the inverse mass matrix of the integrator overflows."""


def choices_of(literal: Any) -> tuple[str, ...]:
    """Return the choices of a Literal type, in order (the one place they are written)."""
    return tuple(typing.get_args(literal))


@dataclass(frozen=True, kw_only=True)
class ParamSpec:
    """One parameter: its name, type, default, unit, rules, description and where the core takes it."""

    name: str
    """Flat dotted ROS name: rope.model."""
    kind: str
    """ROS type, a key of ROS_TYPES: 'double', 'integer', 'bool', 'string', 'double_array', 'string_array'."""
    default: Any
    description: str
    unit: str = ''
    """SI unit of the value (of each element of an array); '' when dimensionless or not a number."""
    read_only: bool = False
    """Structural: fixed for the node's lifetime."""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    """The core refuses low itself (ROS ranges are closed: a file's 0 reaches the core's message)."""
    smallest: float | None = None
    """The smallest magnitude but 0 (a double): a rate of 1e-300 Hz is refused, 0 (off) is not."""
    choices: tuple[str, ...] | None = None
    length: int | None = None
    """The number of elements of an array the core takes."""
    optional: bool = False
    """An empty array is None to the core (its default is derived from other parameters)."""
    target: str | None = None
    """Where the core takes it: an attribute path of SimParams ('aero.air_density'); None: not the core's."""
    convert: Callable[[Mapping[str, Any]], Any] | None = None
    """The core's value from all parameter values, where it is not the parameter's own value."""
    quiet: bool = False
    """Left out of the records of a run's parameters (a bag's dump, ~/applied/parameters) while at its
    default: a feature that is off by default leaves the record of a run without it as it was."""

    def unrecorded(self, value: Any) -> bool:
        """Tell whether value is left out of the records of a run's parameters (quiet and the default)."""
        if not self.quiet:
            return False
        if self.kind.endswith('_array'):
            return list(value) == list(self.default)
        return bool(value == self.default)

    def core_value(self, values: Mapping[str, Any]) -> Any:
        """Return what the core takes of values (flat parameter values): arrays as tuples, [] as None if optional."""
        if self.convert is not None:
            return self.convert(values)
        value = values[self.name]
        if self.kind.endswith('_array'):
            return None if self.optional and not value else tuple(value)
        return value

    def check(self, value: Any, name: str | None = None) -> Any:
        """Return value as the core keeps it if it keeps the rules; the core's check.

        Raises:
            ParameterError: Not finite, out of range, not one of the choices or of the wrong
                length; the message names the parameter (name, else the spec's name).
        """
        name = self.name if name is None else name
        if self.kind == 'bool':
            return bool(value)
        if self.kind == 'string':
            return value if self.choices is None else choice(name, value, self.choices)
        if self.kind == 'double_array':
            if value is None and self.optional:
                return None
            items = vector(name, value, self.length) if self.length is not None else tuple(map(float, value))
            for i, x in enumerate(items):
                self._check_number(f'{name}[{i}]', x)
            return items
        self._check_number(name, value)
        return value

    def _check_number(self, name: str, value: float) -> None:
        unit = f' {self.unit}' if self.unit else ''
        low, high = self.low, self.high
        if low == 0.0:  # the messages of the sign: must be positive, must not be negative
            (positive if self.low_open else non_negative)(name, value)
        else:
            finite(name, value)
        x = float(value)
        if low is not None and low != 0.0 and (x < low or (self.low_open and x == low)):
            msg = f'{name} must be {"above" if self.low_open else "at least"} {_bound(low)}{unit}, got {value!r}'
            raise ParameterError(msg)
        if high is not None and x > high:
            msg = f'{name} must be at most {_bound(high)}{unit}, got {value!r}'
            raise ParameterError(msg)
        if self.smallest is not None and x != 0.0 and abs(x) < self.smallest:
            msg = f'{name} must be at least {self.smallest:g}{unit}, got {value!r}'
            raise ParameterError(msg)


def wind_direction(values: Mapping[str, Any]) -> float:
    """Return where wind/speed messages blow to (ENU, rad) from wind.direction and its convention."""
    direction = values['wind.direction']
    if values.get('wind.direction_convention', 'enu_towards') == 'met_from':
        return meteorological_to_enu(direction)
    return typing.cast(float, direction)


_JOINT_UNITS = {'slew': 'rad', 'telescope': 'm', 'luff': 'rad', 'winch': 'm'}
_JOINT_LIMITS = {  # min, max, max_velocity, max_acceleration
    'slew': (-1.0e6, 1.0e6, 0.3, 0.4),
    'telescope': (4.0, 20.0, 0.2, 0.2),
    'luff': (0.0, 1.4, 0.05, 0.05),
    'winch': (0.1, 40.0, 0.3, 0.3),
}


def _joint_specs() -> list[ParamSpec]:
    specs = []
    for i, name in enumerate(JOINT_NAMES):
        u = _JOINT_UNITS[name]
        lo, hi, velocity, acceleration = _JOINT_LIMITS[name]
        at = f'crane.limits[{i}]'
        specs += [
            ParamSpec(name=f'joints.{name}.min', kind='double', default=lo, unit=u,
                      description=f'Lowest {name} position, {u}.', target=f'{at}.min'),
            ParamSpec(name=f'joints.{name}.max', kind='double', default=hi, unit=u,
                      description=f'Highest {name} position, {u}.', target=f'{at}.max'),
            ParamSpec(name=f'joints.{name}.max_velocity', kind='double', default=velocity, unit=f'{u}/s',
                      description=f'{name} speed limit, {u}/s.', low=0.0, low_open=True,
                      target=f'{at}.max_velocity'),
            ParamSpec(name=f'joints.{name}.max_acceleration', kind='double', default=acceleration,
                      unit=f'{u}/s^2', description=f'{name} acceleration limit, {u}/s^2 (ramp time = speed / this).',
                      low=0.0, low_open=True, target=f'{at}.max_acceleration'),
            ParamSpec(name=f'joy.{name}.axis', kind='integer', default=-1,
                      description=f'The joystick axis (sensor_msgs/Joy on joy) that moves {name}; -1: none.',
                      low=-1, high=1000),
            ParamSpec(name=f'joy.{name}.scale', kind='double', default=velocity, unit=f'{u}/s',
                      description=f'{name} velocity at full joystick deflection, {u}/s (negative: reversed).',
                      low=-1.0e6, high=1.0e6),
            ParamSpec(name=f'joints.{name}.command_interface', kind='string', default='velocity',
                      description=f"How ros2_control commands {name}: its <ros2_control> command interface, by "
                                  f"which packed joint_commands arrays are read ('velocity' or 'position').",
                      choices=choices_of(CommandInterface)),
        ]
    return specs



def _base_specs() -> tuple[ParamSpec, ...]:
    """The moving base's sea state and tilt (core/base.py): all 0, a base that stands still."""
    specs: list[ParamSpec] = []
    for motion, unit, high, what in (('heave', 'm', 100.0, 'heave (upward)'), ('roll', 'rad', 0.5, 'roll about x'),
                                     ('pitch', 'rad', 0.5, 'pitch about y')):
        specs += [
            ParamSpec(name=f'base.{motion}.amplitude', kind='double', default=0.0, unit=unit, read_only=True,
                      description=f"Sea state: amplitude of the base's harmonic {what}, {unit} (0 = none).",
                      low=0.0, high=high, target=f'base.{motion}_amplitude', quiet=True),
            ParamSpec(name=f'base.{motion}.period', kind='double', default=0.0, unit='s', read_only=True,
                      description=f"Sea state: period of the base's {motion}, s (0 = none).",
                      low=0.0, high=1.0e4, target=f'base.{motion}_period', quiet=True),
            ParamSpec(name=f'base.{motion}.phase', kind='double', default=0.0, unit='rad', read_only=True,
                      description=f"Sea state: phase of the base's {motion} at t = 0, rad (A sin(2 pi t / T + phase)).",
                      low=-1.0e3, high=1.0e3, target=f'base.{motion}_phase', quiet=True),
        ]
    specs.append(ParamSpec(
        name='base.tilt', kind='double_array', default=[0.0, 0.0], unit='rad', read_only=True,
        description='Static [roll, pitch] of the crane base, rad (a truck on a slope; REP 103 roll about x, '
                    'then pitch about y).', low=-0.5, high=0.5, length=2, target='base.tilt',
        quiet=True))
    return tuple(specs)

PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(name='rate_hz', kind='double', default=100.0, unit='Hz', read_only=True,
              description='Tick rate, Hz: every tick advances 1/rate_hz s of sim time.',
              low=0.0, high=1.0e6, low_open=True, smallest=SMALLEST_RATE_HZ, target='integrator.rate_hz'),
    ParamSpec(name='integrator.rtol', kind='double', default=1.0e-8,
              description='Relative tolerance of the Dormand-Prince 5(4) error control.',
              low=0.0, high=1.0, low_open=True, smallest=SMALLEST_TOLERANCE, target='integrator.rtol'),
    ParamSpec(name='integrator.atol', kind='double', default=1.0e-10,
              description='Absolute tolerance of the Dormand-Prince 5(4) error control.',
              low=0.0, high=1.0, low_open=True, smallest=SMALLEST_TOLERANCE, target='integrator.atol'),
    ParamSpec(name='integrator.max_steps_per_tick', kind='integer', default=10000,
              description='Step budget of one tick.', low=1, high=1e9, target='integrator.max_steps_per_tick'),
    ParamSpec(name='gravity', kind='double', default=9.81, unit='m/s^2', read_only=True,
              description='Gravitational acceleration, m/s^2.', low=0.0, high=100.0, low_open=True,
              target='gravity'),
    ParamSpec(name='load.mass', kind='double', default=1200.0, unit='kg', read_only=True,
              description='Load mass, kg.', low=0.0, high=1.0e7, low_open=True, smallest=SMALLEST_MASS,
              target='load.mass'),
    ParamSpec(name='load.size', kind='double_array', default=[2.21, 0.85, 0.85], unit='m', read_only=True,
              description='Load box edges [a, b, c] along body x, y, z, m.', low=0.0, low_open=True, length=3,
              target='load.size'),
    ParamSpec(name='load.hook_offset', kind='double_array', default=[], unit='m', read_only=True,
              description='Hook point [x, y, z] in the body frame from the centre of mass, m; '
                          '[] = top-face centre [0, 0, c/2].', length=3, optional=True, target='load.hook_offset'),
    ParamSpec(name='load.inertia', kind='double_array', default=[], unit='kg m^2', read_only=True,
              description='Principal moments [Jx, Jy, Jz] about the centre of mass, kg m^2; [] = homogeneous box.',
              low=0.0, low_open=True, length=3, optional=True, target='load.inertia'),
    ParamSpec(name='load.drag_coefficient', kind='double', default=1.05,
              description='Drag coefficient C_D of the load.', low=0.0, high=10.0, target='load.drag_coefficient'),
    ParamSpec(name='rope.length', kind='double', default=3.0, unit='m', read_only=True,
              description='Initial paid-out rope length chi(0), m.', low=0.0, high=1.0e4, low_open=True,
              target='rope.length'),
    ParamSpec(name='rope.model', kind='string', default='rigid', read_only=True,
              description="Rope model: 'rigid' (inextensible) or 'elastic' (EA, damping, no compression).",
              choices=choices_of(RopeModel), target='rope.model'),
    ParamSpec(name='rope.stiffness', kind='double', default=5.0e7, unit='N', read_only=True,
              description='Elastic rope axial stiffness EA, N.', low=0.0, high=1.0e12, low_open=True,
              target='rope.stiffness'),
    ParamSpec(name='rope.damping', kind='double', default=1.0e5, unit='N s/m', read_only=True,
              description='Elastic rope axial damping, N s/m.', low=0.0, high=1.0e9, target='rope.damping'),
    ParamSpec(name='rope.diameter', kind='double', default=0.0, unit='m', read_only=True,
              description='Rope diameter for the wind drag on the rope, m; 0 = no drag on the rope.',
              low=0.0, high=1.0, quiet=True, target='rope.diameter'),
    ParamSpec(name='rope.drag_coefficient', kind='double', default=0.0,
              description='Drag coefficient of the rope as a cylinder across the wind; 0 = no drag on the rope.',
              low=0.0, high=10.0, quiet=True, target='rope.drag_coefficient'),
    ParamSpec(name='hook.mass', kind='double', default=0.0, unit='kg', read_only=True,
              description='Mass of the hook block between the rope and the sling, kg; 0 = no hook block '
                          '(the rope holds the load directly).', low=0.0, high=1.0e6, quiet=True,
              target='hook.mass'),
    ParamSpec(name='hook.size', kind='double', default=0.0, unit='m^2', read_only=True,
              description='Drag area C_D A of the hook block, m^2 (0 = no drag on it).',
              low=0.0, high=100.0, quiet=True, target='hook.drag_area'),
    ParamSpec(name='sling.length', kind='double', default=1.0, unit='m', read_only=True,
              description="Sling length from the hook to the load's hook point, m (with a hook block).",
              low=0.0, high=1.0e3, low_open=True, quiet=True, target='hook.sling_length'),
    ParamSpec(name='air.density', kind='double', default=1.225, unit='kg/m^3',
              description='Air density, kg/m^3.', low=0.0, high=10.0, target='aero.air_density'),
    ParamSpec(name='aero.relative_velocity', kind='bool', default=False,
              description='Drag from the air velocity relative to the load (aerodynamic damping); '
                          'false = the paper (air velocity only).', target='aero.relative_velocity'),
    ParamSpec(name='wind.direction', kind='double', default=0.0, unit='rad',
              description='Direction of wind/speed messages, rad, in wind.direction_convention '
                          '(default ENU, where the air goes: 0 = +X).',
              target='inputs.wind_direction', convert=wind_direction),
    ParamSpec(name='wind.direction_convention', kind='string', default='enu_towards',
              description="How wind.direction reads: 'enu_towards' (where the air goes, counter-clockwise from "
                          "+X) or 'met_from' (meteorological: where it comes from, clockwise from north; "
                          "0 = from the north, blowing towards -Y).",
              choices=choices_of(DirectionConvention)),
    ParamSpec(name='wind.profile', kind='string', default='none',
              description="Wind profile from the anemometer to the load: 'none' (the paper) or 'power_law'.",
              choices=choices_of(WindProfile), target='aero.profile'),
    ParamSpec(name='wind.anemometer_mount', kind='string', default='boom_tip',
              description="Where the anemometer of wind/speed and wind/velocity is: 'boom_tip' (moving with "
                          "the crane: the power-law profile runs from the tip's height to the load's) or "
                          "'fixed' (at wind.anemometer_height).",
              choices=choices_of(AnemometerMount), target='aero.anemometer_mount'),
    ParamSpec(name='wind.anemometer_height', kind='double', default=10.0, unit='m',
              description='Anemometer height z_a of the power-law profile, m (with wind.anemometer_mount '
                          'fixed; the reference height of further anemometers).',
              low=0.0, high=1.0e4, low_open=True, target='aero.anemometer_height'),
    ParamSpec(name='wind.profile_exponent', kind='double', default=0.14,
              description='Exponent of the power-law profile.', low=0.0, high=1.0, target='aero.profile_exponent'),
    ParamSpec(name='wind.timeout', kind='double', default=2.0, unit='s',
              description='Sim-time age after which the wind input is stale, s (0 = never).',
              low=0.0, high=1.0e6, target='inputs.wind_timeout'),
    ParamSpec(name='wind.stale_policy', kind='string', default='hold',
              description="What a stale wind does: 'hold' the last value or fall to 'zero'.",
              choices=choices_of(StalePolicy), target='inputs.wind_stale_policy'),
    ParamSpec(name='safety.chart_wind_speed', kind='double', default=9.0, unit='m/s',
              description="EN 13000: the load chart's permissible 3-second gust v_max for the configuration, m/s.",
              low=0.0, high=100.0),
    ParamSpec(name='safety.wind_coefficient', kind='double', default=0.0,
              description="EN 13000: the load's wind coefficient c_W (A_W = A_P c_W); 0 = load.drag_coefficient.",
              low=0.0, high=10.0),
    ParamSpec(name='safety.projected_area', kind='double', default=0.0, unit='m^2',
              description="EN 13000: the load's projected area A_P, m^2; 0 = the box's largest area across a "
                          'horizontal wind, c sqrt(a^2 + b^2).', low=0.0, high=1.0e4),
    ParamSpec(name='safety.load_chart.radii', kind='double_array', default=list(safety.EXAMPLE_CHART_RADII),
              unit='m',
              description="Load chart: working radii, m, increasing (the load's horizontal distance from the slew "
                          'axis); [] with rated_loads [] = no load-moment indicator. Default: an example chart '
                          '(docs/safety.md).'),
    ParamSpec(name='safety.load_chart.rated_loads', kind='double_array', default=list(safety.EXAMPLE_CHART_LOADS),
              unit='kg',
              description='Load chart: the rated load at each radius, kg, linear between them (0 beyond the last).'),
    ParamSpec(name='stability.enabled', kind='bool', default=False, read_only=True,
              description='Compute the outrigger reactions and the tipping margin (core/stability.py); '
                          'false: not modelled, and neither is published.', target='stability.enabled', quiet=True),
    ParamSpec(name='stability.carrier.mass', kind='double', default=12000.0, unit='kg', read_only=True,
              description="The carrier's mass (chassis and outriggers, not slewing), kg.", low=0.0, high=1.0e7,
              target='stability.carrier_mass', quiet=True),
    ParamSpec(name='stability.carrier.centre_of_mass', kind='double_array', default=[0.0, 0.0, 1.0], unit='m',
              read_only=True, description="The carrier's centre of mass [x, y, z] in the carrier frame (the world "
                                          'frame: the slew axis at its origin, the ground at z = 0), m.',
              length=3, target='stability.carrier_centre_of_mass', quiet=True),
    ParamSpec(name='stability.superstructure.mass', kind='double', default=6000.0, unit='kg', read_only=True,
              description='The superstructure with its counterweight (slewing with the crane), kg.',
              low=0.0, high=1.0e7, target='stability.superstructure_mass', quiet=True),
    ParamSpec(name='stability.superstructure.centre_of_mass', kind='double_array', default=[-1.0, 0.0, 1.5],
              unit='m', read_only=True,
              description="The superstructure's centre of mass [x, y, z] in the slewing frame (x along the boom's "
                          'horizontal direction, z up, the origin on the slew axis at the ground), m.',
              length=3, target='stability.superstructure_centre_of_mass', quiet=True),
    ParamSpec(name='stability.boom.mass', kind='double', default=1500.0, unit='kg', read_only=True,
              description='The boom (jib) mass, kg.', low=0.0, high=1.0e7, target='stability.boom_mass', quiet=True),
    ParamSpec(name='stability.boom.centre_fraction', kind='double', default=0.5, read_only=True,
              description="Where the boom's centre of mass lies along the jib, as a fraction of its length from "
                          'the pivot (it luffs and telescopes with the boom).', low=0.0, high=1.0,
              target='stability.boom_centre_fraction', quiet=True),
    ParamSpec(name='stability.pads.x', kind='double_array', default=[2.5, -2.5, -2.5, 2.5], unit='m',
              read_only=True, description='The four outrigger pads x in the carrier frame, m, counter-clockwise '
                                          '(a convex quadrilateral, with stability.pads.y).',
              length=4, target='stability.pads_x', quiet=True),
    ParamSpec(name='stability.pads.y', kind='double_array', default=[2.2, 2.2, -2.2, -2.2], unit='m',
              read_only=True, description='The four outrigger pads y in the carrier frame, m.',
              length=4, target='stability.pads_y', quiet=True),
    ParamSpec(name='stability.margin_limit', kind='double', default=1.0 / 0.85,
              description='The least tipping margin (tipping load over load): under it /diagnostics reports an '
                          'error. Default 1/0.85: ASME B30.5 rates a crane on outriggers at 85 % of its tipping '
                          'load.', low=1.0, high=100.0, quiet=True),
    ParamSpec(name='stability.warn_fraction', kind='double', default=0.1,
              description="/diagnostics warns of a near lift-off when a pad's reaction falls under this fraction "
                          'of the mean reaction.', low=0.0, high=1.0, quiet=True),
    ParamSpec(name='joy.enable_button', kind='integer', default=0,
              description="The joystick's dead-man button: its axes act while it is held; -1: always.",
              low=-1, high=1000),
    ParamSpec(name='joy.deadzone', kind='double', default=0.05,
              description='Joystick deflection under which an axis counts as 0.', low=0.0, high=1.0),
    ParamSpec(name='trajectory.position_gain', kind='double', default=1.0, unit='1/s',
              description='Position feedback of the trajectory follower (~/joint_trajectory, '
                          'follow_joint_trajectory): velocity command = setpoint velocity + gain x position '
                          'error, 1/s.', low=0.0, high=1.0e3),
    ParamSpec(name='trajectory.stopped_velocity_tolerance', kind='double', default=0.01, unit='rad/s or m/s',
              description='Speed under which a joint counts as stopped at a trajectory goal, rad/s or m/s.',
              low=0.0, high=1.0e3),
    ParamSpec(name='commands.timeout', kind='double', default=0.5, unit='s',
              description='Sim-time age after which a velocity command falls to zero (dead man), s (0 = never).',
              low=0.0, high=1.0e6, target='inputs.command_timeout'),
    ParamSpec(name='command_interface', kind='string', default='velocity',
              description="Meaning of ~/commands entries: 'velocity' or 'position'.",
              choices=choices_of(CommandInterface)),
    ParamSpec(name='crane.pivot_radius', kind='double', default=1.25, unit='m', read_only=True,
              description='R0: radius of the jib pivot from the slew axis, m.', low=0.0, high=1.0e3,
              target='crane.pivot_radius'),
    ParamSpec(name='crane.pivot_height', kind='double', default=1.55, unit='m', read_only=True,
              description='Z0: height of the jib pivot, m.', low=-1.0e3, high=1.0e3, target='crane.pivot_height'),
    ParamSpec(name='crane.initial.slew', kind='double', default=0.5 * math.pi, unit='rad', read_only=True,
              description='Initial slew angle, rad.', target='crane.initial_slew'),
    ParamSpec(name='crane.initial.telescope', kind='double', default=8.0, unit='m', read_only=True,
              description='Initial jib length, m.', target='crane.initial_telescope'),
    ParamSpec(name='crane.initial.luff', kind='double', default=math.radians(20.0), unit='rad', read_only=True,
              description='Initial jib inclination above horizontal, rad.', target='crane.initial_luff'),
    *_joint_specs(),
    ParamSpec(name='initial.rope_angles', kind='double_array', default=[0.0, 0.0], unit='rad', read_only=True,
              description='Initial rope angles from vertical [theta_x, theta_y], rad: the rope is straight down '
                          'turned by theta_x about world x, then by theta_y about world y.',
              length=2, target='initial.rope_angles'),
    ParamSpec(name='initial.bryant_angles', kind='double_array', default=[0.0, 0.0, 0.0], unit='rad',
              read_only=True, description='Initial Bryant angles [Psi, theta, Phi] of the load, rad.',
              length=3, target='initial.bryant_angles'),
    ParamSpec(name='initial.angular_velocity', kind='double_array', default=[0.0, 0.0, 0.0], unit='rad/s',
              read_only=True, description='Initial angular velocity of the load, body frame, rad/s.',
              length=3, target='initial.angular_velocity'),
    *_base_specs(),
    ParamSpec(name='frame_id', kind='string', default='world', read_only=True,
              description='Frame of all world-frame outputs.'),
    ParamSpec(name='load_frame_id', kind='string', default='load', read_only=True,
              description='Frame of the load (child frame of load/odom).'),
    ParamSpec(name='boom_tip_frame_id', kind='string', default='boom_tip', read_only=True,
              description='TF frame at the boom tip (child of frame_id; z up, x along the jib, turned by the slew).'),
    ParamSpec(name='hook_frame_id', kind='string', default='hook', read_only=True,
              description='TF frame at the hook point (child of load_frame_id, at load.hook_offset; on /tf_static).'),
    ParamSpec(name='hook_block_frame_id', kind='string', default='hook_block', read_only=True,
              description='TF frame of the hook block, with hook.mass > 0 (child of boom_tip_frame_id and '
                          "parent of load_frame_id; the world's axes).", quiet=True),
    ParamSpec(name='publish_clock', kind='bool', default=False, read_only=True,
              description='Publish /clock with the sim time.'),
    ParamSpec(name='publish_tf', kind='bool', default=True, read_only=True,
              description='Publish /tf (frame_id -> boom tip, -> load; with hook.mass > 0 boom tip -> hook '
                          'block -> load) and /tf_static (load -> hook), '
                          'where tf2_msgs is installed.'),
    ParamSpec(name='publish_boom_tip_tf', kind='bool', default=True, read_only=True,
              description='Publish frame_id -> boom tip on /tf (false: leave the crane frames to a '
                          'robot_state_publisher fed with robot_description and joint_states).'),
    ParamSpec(name='tf_rate_hz', kind='double', default=0.0, unit='Hz', read_only=True,
              description='Rate of /tf in sim time, Hz (0 = every tick).', low=0.0, high=1.0e6),
    ParamSpec(name='real_time_factor', kind='double', default=1.0,
              description='Sim seconds per wall second (0 = as fast as possible).', low=0.0, high=1.0e6,
              smallest=SMALLEST_RATE_HZ),
    ParamSpec(name='lockstep', kind='bool', default=False, read_only=True,
              description='Advance only on ~/step service calls.'),
    ParamSpec(name='steps_per_call', kind='integer', default=1,
              description='Ticks advanced by one ~/step call.', low=1, high=1e9),
    ParamSpec(name='diagnostics_rate_hz', kind='double', default=1.0, unit='Hz', read_only=True,
              description='Rate of /diagnostics on the steady clock, Hz (0 = none).', low=0.0, high=1.0e3,
              smallest=SMALLEST_RATE_HZ),
    ParamSpec(name='markers.rate_hz', kind='double', default=20.0, unit='Hz', read_only=True,
              description='Rate of ~/markers (visualization_msgs/MarkerArray) in sim time, Hz (0 = none).',
              low=0.0, high=1.0e3, smallest=SMALLEST_RATE_HZ),
    ParamSpec(name='markers.wind_arrow_scale', kind='double', default=0.2, unit='m per m/s',
              description='Length of the wind arrow of ~/markers per wind speed, m per m/s.', low=0.0, high=1.0e3),
    ParamSpec(name='anemometers.topics', kind='string_array', default=[], read_only=True,
              description='Topics of further anemometers, fused with wind/speed and wind/velocity by taking '
                          'the fresh one with the highest 3-s gust at the boom tip; [] = none.'),
    ParamSpec(name='anemometers.types', kind='string_array', default=[], read_only=True,
              description="Message of each further anemometer: 'speed' (std_msgs/Float64, towards "
                          "wind.direction) or 'velocity' (geometry_msgs/Vector3Stamped)."),
    ParamSpec(name='anemometers.heights', kind='double_array', default=[], unit='m', read_only=True,
              description='Mounting height of each further anemometer, m (used by the power-law profile).'),
)
"""Every parameter of the node and the offline simulator, in the order the node declares them."""

SPECS: dict[str, ParamSpec] = {s.name: s for s in PARAMETERS}
"""The parameters by name."""
BY_TARGET: dict[str, ParamSpec] = {s.target: s for s in PARAMETERS if s.target is not None}
"""The core's parameters by where they land in SimParams."""

DEFAULTS: dict[str, Any] = {s.name: s.default for s in PARAMETERS}


CORE_DEFAULTS: dict[str, Any] = {target: spec.core_value(DEFAULTS) for target, spec in BY_TARGET.items()}
"""The defaults of the SimParams records' fields, by attribute path ('load.hook_offset': None)."""


def check_fields(record: Any, path: str) -> None:
    """Check each field of a SimParams record that a parameter lands in; keep the checked value.

    Args:
        record: A frozen dataclass of core/params.py, being constructed.
        path: Its attribute path in SimParams ('' for SimParams, 'crane.limits[1]').

    Raises:
        ParameterError: A field breaks its parameter's rules; the message names the parameter.
    """
    for f in dataclasses.fields(record):
        spec = BY_TARGET.get(f'{path}.{f.name}' if path else f.name)
        if spec is None:
            continue
        value = getattr(record, f.name)
        checked = spec.check(value)
        if spec.kind in ('bool', 'double_array'):  # tuples of floats, bools (numbers stay as given)
            object.__setattr__(record, f.name, checked)


def _put(tree: dict[Any, Any], target: str, value: Any) -> None:
    keys: list[Any] = []
    for part in target.split('.'):
        attr, _, index = part.partition('[')
        keys.append(attr)
        if index:
            keys.append(int(index.rstrip(']')))
    for key in keys[:-1]:
        tree = tree.setdefault(key, {})
    tree[keys[-1]] = value


def _build(cls: type[Any], tree: Mapping[Any, Any]) -> Any:
    """Return cls (a dataclass) made from tree, its records made first, in field order."""
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name not in tree:
            continue
        value = tree[f.name]
        if isinstance(value, Mapping):
            hint = hints[f.name]
            if dataclasses.is_dataclass(hint):
                value = _build(typing.cast(type, hint), value)
            else:  # a tuple of records, by index
                value = tuple(_build(t, value[i]) for i, t in enumerate(typing.get_args(hint)))
        kwargs[f.name] = value
    return cls(**kwargs)


def from_values(cls: type[Any], values: Mapping[str, Any]) -> Any:
    """Return cls (SimParams) from complete flat parameter values, each put where its target says."""
    tree: dict[Any, Any] = {}
    for spec in BY_TARGET.values():
        _put(tree, typing.cast(str, spec.target), spec.core_value(values))
    return _build(cls, tree)
