"""Errors of the physics core."""

from __future__ import annotations


class ParameterError(ValueError):
    """A physical or numerical parameter is invalid."""


class InputError(ValueError):
    """An input (wind, joint command) is invalid."""


class IntegrationError(RuntimeError):
    """The integrator could not advance the state."""


class DivergenceError(IntegrationError):
    """The state left what the parameters allow: not finite, or more kinetic energy than possible."""
