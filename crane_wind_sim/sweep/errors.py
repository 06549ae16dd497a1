"""Errors of the sweeps (defined with the package's other errors in crane_wind_sim.errors)."""

from __future__ import annotations

from ..errors import SpecError, SweepError

__all__ = ['SpecError', 'SweepError']
