"""Errors of the physics core (defined with the package's other errors in crane_wind_sim.errors)."""

from __future__ import annotations

from ..errors import DivergenceError, InputError, IntegrationError, ParameterError

__all__ = ['DivergenceError', 'InputError', 'IntegrationError', 'ParameterError']
