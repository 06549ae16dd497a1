"""The soak (test/faults/soak.py): a short run by default, the hour with -m soak."""

from __future__ import annotations

from pathlib import Path

import pytest

from .soak import check, run_soak

SHORT_S = 10.0
"""Sim seconds of the run in every test session (about half a minute of wall time on two shared cores)."""


@pytest.mark.slow
def test_soak_short(tmp_path: Path, ros_domain_id: int) -> None:
    """10 s at 1 kHz in lockstep, gusts and the working cycle, recorded: every tick, bounded memory."""
    report = run_soak(SHORT_S, tmp_path, domain_id=ros_domain_id, sample_s=2.5)
    print(report.summary())
    check(report)
    assert report.ticks == round(SHORT_S * 1000)


@pytest.mark.soak
def test_soak_one_hour(tmp_path: Path, ros_domain_id: int) -> None:
    """One hour of sim time at 1 kHz (python -m test.faults.soak runs the same and prints more)."""
    report = run_soak(3600.0, tmp_path, domain_id=ros_domain_id, sample_s=60.0)
    print(report.summary())
    check(report)
