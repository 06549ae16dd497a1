"""The simulator as an FMI 2.0 co-simulation FMU (pythonfmu): the slave and its builder."""

from __future__ import annotations

from .build import MODEL_NAME, FmuError, build_fmu

__all__ = ['MODEL_NAME', 'FmuError', 'build_fmu']
