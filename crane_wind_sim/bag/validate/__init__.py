"""Validate the simulator against a bag: what ``crane-wind-sim validate`` runs (docs/bags.md).

A module a job: :mod:`.recording` reads the bag, :mod:`.time_base` places its inputs in sim time,
:mod:`.replay` re-simulates them on offline.replay, :mod:`.comparison` pairs the samples and
:mod:`.scales` judges them, :mod:`.report` says the outcome; :mod:`.pipeline` puts them together.
"""

from .pipeline import compare_runs, validate
from .recording import REFERENCE_TYPES
from .report import Report, format_report
from .scales import DEFAULT_TOLERANCE_PCT, EXACT_LIMITS, Tolerances
from .time_base import MAX_WIND_SHIFT_TICKS, TimeBase

__all__ = [
    'DEFAULT_TOLERANCE_PCT',
    'EXACT_LIMITS',
    'MAX_WIND_SHIFT_TICKS',
    'REFERENCE_TYPES',
    'Report',
    'TimeBase',
    'Tolerances',
    'compare_runs',
    'format_report',
    'validate',
]
