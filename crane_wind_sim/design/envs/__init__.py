"""Gymnasium environments of the crane: CraneWind-v0 and its vectorised form.

Importing crane_wind_sim registers `crane_wind_sim/CraneWind-v0` (see register()), so that
`gymnasium.make('crane_wind_sim/CraneWind-v0', ...)` works after `import crane_wind_sim`, and
`gymnasium.make('crane_wind_sim:crane_wind_sim/CraneWind-v0', ...)` without it.
"""

from __future__ import annotations

from ...package import ENV_ID
from .crane_wind import CraneWindEnv
from .rewards import OBSERVATION_NAMES, SlewToTarget
from .vector import CraneWindVectorEnv

__all__ = ['ENV_ID', 'OBSERVATION_NAMES', 'CraneWindEnv', 'CraneWindVectorEnv', 'SlewToTarget']
