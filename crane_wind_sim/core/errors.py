"""Re-export of crane_wind_sim.errors' core errors, kept only for the importers being rewritten.

Import from crane_wind_sim.errors. Still importing this module: core/params.py, core/simulation.py,
core/batch.py and config.py; the module goes when they import crane_wind_sim.errors.
"""

from __future__ import annotations

from ..errors import DivergenceError, InputError, IntegrationError, ParameterError

__all__ = ['DivergenceError', 'InputError', 'IntegrationError', 'ParameterError']
