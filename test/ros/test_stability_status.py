"""The outriggers' diagnostic status (ros/diagnostics.py), built without ROS."""

from __future__ import annotations

from crane_wind_sim.ros.diagnostics import Level, StabilityReport, stability_status

LIMIT = 1.0 / 0.85


def _report(reactions: tuple[float, ...], margin: float) -> StabilityReport:
    return StabilityReport(reactions, margin, LIMIT, 0.1)


def test_levels() -> None:
    """OK with every pad down, WARN near lift-off, ERROR when a pad lifts or the margin is under the limit."""
    assert stability_status('sim', _report((5e4, 5e4, 4e4, 4e4), 3.0)).level == Level.OK
    warn = stability_status('sim', _report((8e4, 8e4, 3e3, 4e4), 2.0))
    assert warn.level == Level.WARN and 'pad 2 near lift-off' in warn.message
    lifted = stability_status('sim', _report((9e4, 9e4, 0.0, 3e4), 1.5))
    assert lifted.level == Level.ERROR and 'pad 2 lifted off' in lifted.message
    low = stability_status('sim', _report((9e4, 9e4, 1e4, 3e4), 1.1))
    assert low.level == Level.ERROR and 'under the limit' in low.message
    assert dict(low.values)['tipping margin'] == '1.1'


def test_stale_before_a_tick() -> None:
    """No report (or NaN, before the first tick) is STALE."""
    assert stability_status('sim', None).level == Level.STALE
    assert stability_status('sim', _report((float('nan'),) * 4, float('nan'))).level == Level.STALE
