"""The ROS 2 Jazzy message types that bags are written and read with (crane_wind_sim.typestore)."""

from __future__ import annotations

from ..typestore import jazzy_typestore

__all__ = ['jazzy_typestore']
