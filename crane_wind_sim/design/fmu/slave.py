"""The simulator as an FMI 2.0 co-simulation slave (pythonfmu): what runs inside the FMU.

The FMU carries a parameter file (PARAMETER_FILE in its resources) made when it was built; every
scalar parameter of the core (and the elements of its vector parameters) is also an FMU parameter
of the same name, started at the baked value and settable before initialisation. Inputs are the
joint velocity commands, the wind vector at the anemometer and the crane base's acceleration
(core/base.py; 0, the default, leaves a base that the sea-state parameters `base.*` alone move),
held over a communication step; outputs the load's pose, its Bryant angles, the rope tension and
the joint positions after it. A step must be a whole number of ticks of 1/rate_hz: each tick
commands the joints and sets the wind and the base acceleration, then advances the core
(core.Simulation), as the offline simulator does with its inputs.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Initial, Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from ... import config, stamps
from ...core import JOINT_NAMES, InputError, Simulation, Snapshot
from .build import PARAMETER_FILE

NODE_ONLY = (
    'frame_id', 'load_frame_id', 'publish_clock', 'real_time_factor', 'lockstep', 'steps_per_call',
    'diagnostics_rate_hz', 'command_interface', 'markers.', 'safety.', 'anemometers.', 'trajectory.', 'joy.',
)
"""Parameters of the node that mean nothing to the FMU (not exposed)."""
NODE_ONLY_SUFFIXES = ('.command_interface',)
"""Ends of such names: how joints.<name>.command_interface decodes packed joint_commands."""

INPUTS: tuple[str, ...] = (*(f'joint_commands.{j}' for j in JOINT_NAMES), 'wind_velocity.x', 'wind_velocity.y',
                           'wind_velocity.z', 'base_acceleration.x', 'base_acceleration.y', 'base_acceleration.z')
"""Velocity commands (rad/s, m/s; winch positive paying out), the wind at the anemometer (world, m/s) and the
crane base's acceleration (world, m/s^2; Simulation.set_base_acceleration)."""

OUTPUTS: tuple[str, ...] = (
    'load.position.x', 'load.position.y', 'load.position.z',
    'load.orientation.w', 'load.orientation.x', 'load.orientation.y', 'load.orientation.z',
    'load.bryant_angles.psi', 'load.bryant_angles.theta', 'load.bryant_angles.phi',
    'rope.tension', *(f'joint_states.{j}' for j in JOINT_NAMES),
)
"""Centre of mass (m), orientation (unit quaternion body to world), Bryant angles (rad), tension (N), joints."""

_KINDS = {'double': Real, 'integer': Integer, 'bool': Boolean, 'string': String}


def fmu_parameters(values: dict[str, Any]) -> list[tuple[str, str, Any]]:
    """Return (FMU name, kind, value) of the parameters an FMU of these values exposes.

    Scalars by their names; a vector parameter with a value by element, name[1], name[2], ...
    (FMI's structured names, 1-based).
    """
    out = []
    for spec in config.PARAMETERS:
        if spec.name.startswith(NODE_ONLY) or spec.name.endswith(NODE_ONLY_SUFFIXES):
            continue
        value = values[spec.name]
        if spec.kind in _KINDS:
            out.append((spec.name, spec.kind, value))
        elif spec.kind == 'double_array':
            out += [(f'{spec.name}[{i + 1}]', 'double', v) for i, v in enumerate(value)]
    return out


def _outputs(snap: Snapshot) -> dict[str, float]:
    values = (*snap.position, *snap.orientation, *snap.bryant_angles, snap.tension, *snap.joint_positions)
    return dict(zip(OUTPUTS, (float(v) for v in values)))


class CraneWindSimSlave(Fmi2Slave):
    """The FMU's model (see the module doc); the built FMU's class derives from it."""

    author = 'crane_wind_sim maintainers'
    description = "A rotary crane's load swinging on its rope under wind (crane_wind_sim core)."
    license = 'Apache-2.0'

    def __init__(self, **kwargs: Any) -> None:
        """Read the baked parameters from the resources and register the variables."""
        super().__init__(**kwargs)
        self._values = config.resolve([Path(self.resources) / PARAMETER_FILE])
        self._inputs = dict.fromkeys(INPUTS, 0.0)
        self._sim = Simulation(config.to_sim_params(self._values))
        self._out = _outputs(self._sim.snapshot())
        for name, kind, _ in fmu_parameters(self._values):
            var = _KINDS[kind](
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                getter=lambda n=name: self._parameter(n),
                setter=lambda v, n=name, k=kind: self._set_parameter(n, k, v),
            )
            self.register_variable(var, nested=False)
        for name in INPUTS:
            self.register_variable(Real(
                name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                getter=lambda n=name: self._inputs[n], setter=lambda v, n=name: self._inputs.__setitem__(n, float(v)),
            ), nested=False)
        for name in OUTPUTS:
            self.register_variable(Real(
                name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                initial=Fmi2Initial.exact, getter=lambda n=name: self._out[n],
            ), nested=False)

    def _parameter(self, name: str) -> Any:
        base, _, index = name.partition('[')
        value = self._values[base]
        return value[int(index[:-1]) - 1] if index else value

    def _set_parameter(self, name: str, kind: str, value: Any) -> None:
        base, _, index = name.partition('[')
        if kind == 'double':
            value = float(value)
        elif kind == 'integer':
            value = int(value)
        elif kind == 'bool':
            value = bool(value)
        if index:
            vector = list(self._values[base])
            vector[int(index[:-1]) - 1] = value
            value = vector
        self._values[base] = config.check_value(base, value)

    def exit_initialization_mode(self) -> None:
        """Build the simulation from the parameters as set (ParameterError if they are inconsistent)."""
        self._sim = Simulation(config.to_sim_params(self._values))
        self._out = _outputs(self._sim.snapshot())

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Advance the whole ticks of one communication step with the inputs held; False if it is not whole ticks."""
        sim = self._sim
        dt_ns = sim.params.integrator.dt_ns
        start_ns = stamps.from_seconds(current_time)
        end_ns = stamps.from_seconds(current_time + step_size)
        ticks = (end_ns - start_ns) / dt_ns
        if abs(start_ns - sim.time_ns) > 1 or abs(ticks - round(ticks)) > 1e-6 or ticks < 0:
            self.log(f'step from {current_time!r} s by {step_size!r} s is not whole ticks of {dt_ns * 1e-9!r} s '
                     f'from the sim time {sim.time_ns * 1e-9!r} s', status=Fmi2Status.error)
            return False
        commands = [self._inputs[f'joint_commands.{j}'] for j in JOINT_NAMES]
        wind = (self._inputs['wind_velocity.x'], self._inputs['wind_velocity.y'], self._inputs['wind_velocity.z'])
        base = (self._inputs['base_acceleration.x'], self._inputs['base_acceleration.y'],
                self._inputs['base_acceleration.z'])
        if not all(math.isfinite(v) for v in (*commands, *wind)):
            self.log(f'inputs are not finite: commands {commands!r}, wind {wind!r}', status=Fmi2Status.error)
            return False
        try:
            sim.set_base_acceleration(base)  # held, checked: finite and not absurd
        except InputError as exc:
            self.log(str(exc), status=Fmi2Status.error)
            return False
        for _ in range(round(ticks)):
            sim.set_wind(wind)
            for j, v in enumerate(commands):
                sim.command_velocity(j, v)
            sim.advance()
        self._out = _outputs(sim.snapshot())
        return True
