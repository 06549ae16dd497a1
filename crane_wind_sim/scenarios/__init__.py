"""What a run is fed: the built-in scenarios, wind sources and records, and the offline loop over known inputs."""

from __future__ import annotations

from .builtin import DEFAULT_SCENARIO, SCENARIOS, Scenario

__all__ = ['DEFAULT_SCENARIO', 'SCENARIOS', 'Scenario']
