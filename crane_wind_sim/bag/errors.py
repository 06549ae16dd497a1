"""Bag I/O errors (defined with the package's other errors in crane_wind_sim.errors)."""

from __future__ import annotations

from ..errors import BagError

__all__ = ['BagError']
