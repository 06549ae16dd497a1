"""The physics core: crane, rope, load and wind, with no ROS and no bag code."""

from __future__ import annotations

from ..errors import DivergenceError, InputError, IntegrationError, ParameterError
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
from .simulation import Applied, HeldInputs, InputStatus, Simulation, Snapshot, TickBatch, TickStats

__all__ = [
    'JOINT_NAMES',
    'AeroParams',
    'Applied',
    'CraneParams',
    'DivergenceError',
    'HeldInputs',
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
    'TickBatch',
    'TickStats',
]
