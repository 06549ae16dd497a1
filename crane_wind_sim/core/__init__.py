"""The physics core: crane, rope, load and wind, with no ROS and no bag code."""

from __future__ import annotations

from ..errors import DivergenceError, InputError, IntegrationError, ParameterError
from .inputs import Applied, HeldInputs, InputStatus
from .params import (
    JOINT_NAMES,
    AeroParams,
    BaseParams,
    CraneParams,
    InitialParams,
    InputParams,
    IntegratorParams,
    JointLimits,
    LoadParams,
    RopeParams,
    SimParams,
)
from .simulation import Simulation, Ticks, TickStats
from .snapshot import TICK, Snapshot

__all__ = [
    'JOINT_NAMES',
    'TICK',
    'AeroParams',
    'Applied',
    'BaseParams',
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
    'TickStats',
    'Ticks',
]
