"""Tests for the node's diagnostic statuses, built without ROS."""

from __future__ import annotations

import math

import pytest

from crane_wind_sim import config
from crane_wind_sim.core import Simulation
from crane_wind_sim.core.safety import LiftParams, LoadChart, assess
from crane_wind_sim.ros.diagnostics import (
    CommandReport,
    IntegratorReport,
    Level,
    Throttle,
    TopicCounter,
    WindReport,
    command_status,
    integrator_status,
    load_moment_status,
    rope_status,
    statuses,
    wind_limit_status,
    wind_status,
)


def integrator(**changes) -> IntegratorReport:
    """Return a healthy real-time integrator report with changes."""
    base = IntegratorReport(
        mode='real time', requested_rtf=1.0, achieved_rtf=1.0, ticks=100, sim_time=1.0,
        overruns=0, recent_overruns=0, tick_time_mean=5e-4, tick_time_max=1e-3,
        period_error_p50=1e-5, period_error_p99=2e-4,
        lateness_p50=1e-5, lateness_p99=3e-4, late_ticks=0, evaluations=7, rejected=0, constraint_error=1e-12,
        failed_ticks=0, error='',
    )
    return base._replace(**changes)


@pytest.mark.parametrize(
    ('speed', 'level', 'text'),
    [
        (9.99, Level.OK, 'normal work'),
        (10.0, Level.WARN, 'restricted'),
        (17.0, Level.WARN, 'restricted'),
        (17.01, Level.WARN, 'anchor crane, halve load'),
        (20.0, Level.WARN, 'anchor crane, halve load'),
        (20.01, Level.ERROR, 'stop work'),
    ],
)
def test_wind_limits_follow_the_paper(speed: float, level: Level, text: str) -> None:
    """Under 10 m/s OK, to 17 restricted, to 20 anchor and halve, above 20 stop."""
    status = wind_limit_status('n', assess(speed), fresh=True, at_load=speed)
    assert status.level == level
    assert status.message == f'{speed:.3g} m/s: {text}'
    assert dict(status.values)['band'] == text


def test_wind_limits_include_en13000_for_the_lift() -> None:
    """A light, large load has a permissible speed under the paper's limits: ERROR above it."""
    lift = LiftParams(mass=500.0, projected_area=8.0, wind_coefficient=1.2, chart_wind_speed=9.0)
    status = wind_limit_status('n', assess(8.0, lift), fresh=True, at_load=8.0)
    assert status.level == Level.ERROR
    assert 'EN 13000' in status.message
    assert float(dict(status.values)['EN 13000 permissible (m/s)']) < 8.0


def test_wind_limits_without_a_fresh_reading_are_stale() -> None:
    """No reading, or only a stale one, gives STALE."""
    assert wind_limit_status('n', None, fresh=False, at_load=None).level == Level.STALE
    stale = wind_limit_status('n', assess(25.0), fresh=False, at_load=25.0)
    assert stale.level == Level.STALE
    assert 'stop work' in stale.message


def test_integrator_status_levels() -> None:
    """OK when healthy, WARN on overruns or a slow loop, ERROR on a failed tick."""
    assert integrator_status('n', integrator()).level == Level.OK
    assert integrator_status('n', integrator(recent_overruns=3)).level == Level.WARN
    slow = integrator_status('n', integrator(achieved_rtf=0.5))
    assert slow.level == Level.WARN
    assert 'slower than asked' in slow.message
    assert integrator_status('n', integrator(mode='lockstep', achieved_rtf=0.01)).level == Level.OK
    failed = integrator_status('n', integrator(error='integration failed: budget'))
    assert failed.level == Level.ERROR
    assert 'holding the last good state' in failed.message
    assert dict(failed.values)['failed ticks'] == '0'


def test_counters_report_problems_since_the_last_mark() -> None:
    """A counter's recent counts start again at each mark."""
    c = TopicCounter('wind/speed')
    c.received = 3
    c.fail('wind speed must not be negative, got -1.0 m/s')
    got = c.counts()
    assert (got.bad, got.recent_bad) == (1, 1)
    c.mark()
    assert c.counts().recent_bad == 0
    assert c.counts().last_error.startswith('wind speed must not be negative')


def test_wind_status_names_topic_and_problem() -> None:
    """A wind input is STALE when silent, WARN with bad messages (topic and error named), else OK."""
    c = TopicCounter('wind/speed')
    fresh = WindReport('wind', (c.counts(),), None, 0.01, False, 12.0)
    assert wind_status('n', fresh).level == Level.OK
    silent = WindReport('wind', (c.counts(),), None, None, True, None)
    assert wind_status('n', silent).level == Level.STALE
    assert 'no message yet' in wind_status('n', silent).message
    optional = silent._replace(optional=True)
    assert wind_status('n', optional).level == Level.OK
    c.fail('wind speed is not finite: nan')
    bad = WindReport('wind', (c.counts(),), None, 0.01, False, 12.0)
    status = wind_status('n', bad)
    assert status.level == Level.WARN
    assert 'wind/speed' in status.message
    assert 'not finite' in status.message
    stale_and_bad = bad._replace(age=5.0, stale=True)
    assert wind_status('n', stale_and_bad).level == Level.STALE
    assert 'not finite' in wind_status('n', stale_and_bad).message


def test_command_status_reports_clamped_and_bad() -> None:
    """Commands WARN on clamped or bad messages since the last report, naming the topic."""
    jc, arr = TopicCounter('joint_commands'), TopicCounter('~/commands')
    report = CommandReport((jc.counts(), arr.counts()), ('velocity', 'hold', 'hold', 'hold'), (True, False, False, False))
    status = command_status('n', report)
    assert status.level == Level.OK
    assert 'slew' in status.message
    jc.clamp('slew velocity command 5 clamped to 0.3')
    arr.fail('~/commands has 3 entries, expected 4 (slew, telescope, luff, winch)')
    report = report._replace(counts=(jc.counts(), arr.counts()))
    status = command_status('n', report)
    assert status.level == Level.WARN
    assert 'clamped on joint_commands' in status.message
    assert 'bad on ~/commands' in status.message
    assert dict(status.values)['slew mode'] == 'velocity (timed out, zero)'


def test_rope_status_warns_when_slack() -> None:
    """A taut rope is OK, a slack one WARN."""
    snap = Simulation(config.to_sim_params({})).snapshot()
    assert rope_status('n', snap).level == Level.OK
    assert rope_status('n', snap._replace(slack=True, tension=-5.0)).level == Level.WARN
    assert rope_status('n', None).level == Level.STALE


def test_statuses_cover_every_concern_in_order() -> None:
    """One status each: integrator, the wind inputs, commands, rope, wind limits."""
    snap = Simulation(config.to_sim_params({})).snapshot()
    c = TopicCounter('t').counts()
    out = statuses(
        'crane_wind_sim',
        integrator=integrator(),
        winds=[WindReport('wind', (c,), None, 0.0, False, 5.0), WindReport('wind/mast', (c,), 20.0, 0.0, False, 6.0)],
        commands=CommandReport((c,), ('hold',) * 4, (False,) * 4),
        snapshot=snap,
        assessment=assess(6.0),
        wind_fresh=True,
        lift=config.to_lift_params({}),
    )
    assert [s.name for s in out] == [
        'crane_wind_sim: integrator',
        'crane_wind_sim: wind input wind',
        'crane_wind_sim: wind input wind/mast',
        'crane_wind_sim: commands',
        'crane_wind_sim: rope',
        'crane_wind_sim: wind limits',
        'crane_wind_sim: load moment',
    ]
    assert all(s.level == Level.OK for s in out)


def test_throttle_lets_one_event_per_period_through() -> None:
    """Events of a key within the period are held back and counted."""
    t = Throttle(1000)
    assert t.ready('a', 0) == 0
    assert t.ready('a', 10) is None
    assert t.ready('a', 20) is None
    assert t.ready('b', 20) == 0
    assert t.ready('a', 1000) == 2


CHART = LoadChart((3.0, 5.0, 9.0), (6000.0, 4000.0, 2000.0))


@pytest.mark.parametrize(('percent', 'level'), [
    (60.0, Level.OK), (90.0, Level.OK), (90.5, Level.WARN), (100.0, Level.WARN), (100.5, Level.ERROR),
])
def test_load_moment_levels(percent: float, level: Level) -> None:
    """WARN above 90 %, ERROR above 100 % of the rated load at the load's radius (7 m: 3000 kg)."""
    lift = LiftParams(mass=1200.0, projected_area=2.0, chart=CHART, gravity=9.81)
    base = Simulation(config.to_sim_params({})).snapshot()
    tension = percent / 100.0 * 3000.0 * 9.81
    snap = base._replace(position=(7.0 * math.cos(2.0), 7.0 * math.sin(2.0), 3.0), tension=tension)
    status = load_moment_status('n', snap, lift, assess(12.0, lift))
    values = dict(status.values)
    assert status.name == 'n: load moment' and status.level == level
    assert float(values['utilisation (%)']) == pytest.approx(percent, rel=1e-3)
    assert float(values['working radius (m)']) == pytest.approx(7.0, rel=1e-3)
    assert float(values['rated load (kg)']) == pytest.approx(3000.0, rel=1e-4)
    assert float(values['dynamic load (kg)']) == pytest.approx(tension / 9.81, rel=1e-4)
    assert float(values['load moment (t m)']) == pytest.approx(7.0 * tension / 9.81 / 1000.0, rel=1e-3)
    # The wind limits beside it: the paper's bands and EN 13000's speed for this lift.
    assert values['paper wind band'] == 'restricted'
    assert values['3 s gust at the boom tip (m/s)'] == '12'
    assert float(values['EN 13000 permissible wind (m/s)']) == pytest.approx(lift.permissible_wind_speed, rel=1e-3)
    assert '20 stop' in values['paper wind limits (m/s)']
    assert values['utilisation against half the chart (%)'].startswith('n/a')


def test_load_moment_against_half_the_chart_above_17_m_s() -> None:
    """Above the paper's 17 m/s the load is halved: the utilisation against half the chart is given."""
    lift = LiftParams(mass=1200.0, projected_area=2.0, chart=CHART)
    snap = Simulation(config.to_sim_params({})).snapshot()._replace(position=(7.0, 0.0, 3.0), tension=0.6 * 3000.0 * 9.81)
    status = load_moment_status('n', snap, lift, assess(18.0, lift))
    values = dict(status.values)
    assert status.level == Level.OK  # the chart's level; the wind's is the wind-limits status
    assert float(values['utilisation against half the chart (%)']) == pytest.approx(120.0, rel=1e-3)
    assert values['paper wind band'] == 'anchor crane, halve load'


def test_load_moment_without_a_state_a_chart_or_a_wind() -> None:
    """STALE before the first state, OK without a chart; the wind values say n/a before any wind."""
    lift = LiftParams(mass=1200.0, projected_area=2.0, chart=CHART)
    assert load_moment_status('n', None, lift, None).level == Level.STALE
    snap = Simulation(config.to_sim_params({})).snapshot()
    off = load_moment_status('n', snap, LiftParams(mass=1200.0, projected_area=2.0), None)
    assert off.level == Level.OK and 'no load chart' in off.message
    beyond = load_moment_status('n', snap._replace(position=(12.0, 0.0, 0.0)), lift, None)
    assert beyond.level == Level.ERROR and 'beyond the load chart' in beyond.message
    assert dict(beyond.values)['utilisation (%)'] == 'inf'
    assert dict(beyond.values)['paper wind band'] == 'n/a'
