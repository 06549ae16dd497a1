"""The package's errors: one root, CraneSimError, under it every error raised on purpose.

    CraneSimError
    ├── ParameterError        a physical or numerical parameter is invalid (also a ValueError)
    ├── InputError            an input (wind, joint command) is invalid (also a ValueError)
    ├── IntegrationError      the integrator could not advance the state (also a RuntimeError)
    │   └── DivergenceError   the state left what the parameters allow
    ├── BagError              a bag could not be written or read
    ├── SweepError            a sweep cannot be run or resumed
    │   └── SpecError         a sweep spec is invalid; the message names the file and the key
    ├── LaunchError           a process did not start or behave, or no domain id is free
    │   └── LaunchTimeout     something a launcher waited for did not happen in time
    ├── CliError              a problem of the command line, reported on one line
    ├── SimulateError         the options of an offline run do not describe a run
    ├── AnimationError        an animation cannot be written (its format, or no ffmpeg)
    ├── FmuError              the FMU cannot be built
    └── ViewError             the live view cannot serve (a bad option, a taken port)

The classes are also importable where they are raised (crane_wind_sim.core, .bag, .sweep,
.ros.launch, .cli, .animate, .fmu.build, .view). one_line() is the one way of putting an exception's
message on one line.
This module imports nothing of the package, so every layer (the core included) can use it.
"""

from __future__ import annotations

__all__ = [
    'AnimationError',
    'BagError',
    'CliError',
    'CraneSimError',
    'DivergenceError',
    'FmuError',
    'InputError',
    'IntegrationError',
    'LaunchError',
    'LaunchTimeout',
    'ParameterError',
    'SimulateError',
    'SpecError',
    'SweepError',
    'ViewError',
    'one_line',
]


class CraneSimError(Exception):
    """The root of the package's errors: the message says what was wrong, with which value."""


class ParameterError(CraneSimError, ValueError):
    """A physical or numerical parameter is invalid."""


class InputError(CraneSimError, ValueError):
    """An input (wind, joint command) is invalid."""


class IntegrationError(CraneSimError, RuntimeError):
    """The integrator could not advance the state."""


class DivergenceError(IntegrationError):
    """The state left what the parameters allow: not finite, or more kinetic energy than possible."""


class BagError(CraneSimError):
    """Bag could not be written or read."""


class SweepError(CraneSimError):
    """A sweep cannot be run or resumed."""


class SpecError(SweepError):
    """A sweep spec is invalid; the message names the file and the key."""


class LaunchError(CraneSimError, RuntimeError):
    """A process did not start or behave, or no domain id is free (the message says which)."""


class LaunchTimeout(LaunchError, TimeoutError):
    """Something waited for did not happen in time (the message names what and how long)."""


class CliError(CraneSimError):
    """A problem to report on one line, with a non-zero exit."""


class SimulateError(CraneSimError):
    """The options of an offline run do not describe a run (the text names the option)."""


class AnimationError(CraneSimError):
    """An animation that cannot be written (the format, or a missing ffmpeg)."""


class FmuError(CraneSimError):
    """The FMU could not be built."""


class ViewError(CraneSimError):
    """A problem of the live view: a bad option, or a server that cannot start."""


def one_line(exc: BaseException) -> str:
    """Return exc's message on one line: runs of whitespace, newlines included, become one space.

    A message-less exception gives its class's name, so the line is never empty.
    """
    return ' '.join(str(exc).split()) or type(exc).__name__
