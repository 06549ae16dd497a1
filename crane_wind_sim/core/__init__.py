"""The physics core: crane, rope, load and wind, with no ROS and no bag code."""

from __future__ import annotations

from .errors import DivergenceError, InputError, IntegrationError, ParameterError
from .params import (
    JOINT_NAMES,
    AeroParams,
    CraneParams,
    InitialParams,
    InputParams,
    IntegratorParams,
    JointLimits,
    LoadParams,
    RopeParams,
    SimParams,
)
from .simulation import Applied, InputStatus, Simulation, Snapshot, TickStats

__all__ = [
    'JOINT_NAMES',
    'AeroParams',
    'Applied',
    'CraneParams',
    'DivergenceError',
    'InitialParams',
    'InputError',
    'InputParams',
    'InputStatus',
    'IntegrationError',
    'IntegratorParams',
    'JointLimits',
    'LoadParams',
    'ParameterError',
    'RopeParams',
    'SimParams',
    'Simulation',
    'Snapshot',
    'TickStats',
]
