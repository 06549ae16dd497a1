"""Re-export of crane_wind_sim.typestore.jazzy_typestore, kept only for the importer being rewritten.

Import from crane_wind_sim.typestore. Still importing this module: bag/simulate.py; the module goes
when it imports crane_wind_sim.typestore.
"""

from __future__ import annotations

from ..typestore import jazzy_typestore

__all__ = ['jazzy_typestore']
