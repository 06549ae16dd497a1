"""crane_wind_sim: a rotary crane and its load swinging under wind, for ROS 2."""

from __future__ import annotations

from typing import Any

from .package import ENV_ID, __version__

__all__ = ['ENV_ID', '__version__']


def _register_env() -> None:
    """Register CraneWind-v0 with gymnasium (version 1.x has no plugin entry points: on import it is)."""
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - gymnasium is a requirement; the core runs without it
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point='crane_wind_sim.design.envs.crane_wind:CraneWindEnv',
            vector_entry_point='crane_wind_sim.design.envs.vector:CraneWindVectorEnv',
            disable_env_checker=False,
        )


def __getattr__(name: str) -> Any:
    """Import linearize on first use (it needs the compiled core; the package's import stays light)."""
    if name in ('linearize', 'OperatingPoint', 'LinearModel'):
        from .design import linear

        return getattr(linear, name)
    msg = f'module {__name__!r} has no attribute {name!r}'
    raise AttributeError(msg)


_register_env()
