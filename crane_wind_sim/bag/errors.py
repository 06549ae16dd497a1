"""Re-export of crane_wind_sim.errors.BagError, kept only for the importer being rewritten.

Import from crane_wind_sim.errors. Still importing this module: bag/validate.py; the module goes
when it imports crane_wind_sim.errors.
"""

from __future__ import annotations

from ..errors import BagError

__all__ = ['BagError']
