"""What the package is known by outside: its version, and the id of its Gymnasium environment."""

from __future__ import annotations

__version__ = '0.1.0'

ENV_ID = 'crane_wind_sim/CraneWind-v0'
"""The Gymnasium environment, registered when the package is imported (crane_wind_sim/__init__.py)."""

__all__ = ['ENV_ID', '__version__']
