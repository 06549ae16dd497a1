"""The main job end to end: ``crane-wind-sim demo`` (what dev/demo runs), live and --offline."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

from crane_wind_sim.app.demo import ANIMATION, ANIMATION_SPEED, NAME
from crane_wind_sim.bag import bag_info
from crane_wind_sim.control import PAPER_CYCLE

from .faults.support import snapshot_counts
from .processes import descendants, living, wait_until

CYCLE_S = 40.0


def command() -> list[str]:
    """Return the crane-wind-sim console script beside this Python (as dev/demo runs it), or -m."""
    script = Path(sys.executable).parent / 'crane-wind-sim'
    return [str(script)] if script.is_file() else [sys.executable, '-m', 'crane_wind_sim']


def assert_whole_run_animated(gif: Path, seconds: float) -> None:
    """Assert that a GIF shows at least seconds of sim time at the demo's speed, at 10 frames a second."""
    with Image.open(gif) as im:
        assert im.n_frames >= seconds / ANIMATION_SPEED * 10.0
        assert im.info['duration'] == 100


@pytest.mark.slow
def test_demo_runs_the_live_stack_end_to_end(tmp_path: Path) -> None:
    """Node, player, cycle publisher and recorder over DDS, in real time: the bag replays exactly (about 80 s).

    validate takes the node's ~/applied/* topics from the bag, so its re-simulation reproduces
    the live run to validate's exact limits however the machine's CPU was shared out.
    """
    out = tmp_path / 'out'
    result = subprocess.run([*command(), 'demo', '--out', str(out)], capture_output=True, text=True,
                            timeout=900, check=False, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, (result.stdout[-4000:], result.stderr[-4000:])
    assert f'validate {out / NAME}' in result.stdout
    assert 'exact replay: the run reproduced' in result.stdout
    for where in ('bag', 'plots', 'animation', 'validation', 'logs'):
        assert f'crane-wind-sim: {where} ' in result.stderr, result.stderr[-2000:]

    bag = out / NAME
    counts = {t.topic: t.count for t in bag_info(bag).topics}
    assert counts['/wind/velocity'] >= 0.95 * CYCLE_S * 20  # the anemometer's 20 Hz
    assert counts['/joint_commands'] >= 0.9 * CYCLE_S * 20  # the cycle publisher's 20 Hz
    assert counts['/load/pose'] >= 0.9 * CYCLE_S * 100  # the node's 100 Hz
    assert counts['/crane_wind_sim/markers'] > 0
    # The first tick, then each move's start and stop.
    assert counts['/crane_wind_sim/applied/joint_commands'] >= 1 + 2 * len(PAPER_CYCLE)
    assert len(list((out / f'{NAME}_plots').glob('*.png'))) == 4
    assert_whole_run_animated(out / f'{NAME}_plots' / ANIMATION, CYCLE_S)
    assert list((out / f'{NAME}_validation').glob('*.png'))
    logs = sorted(p.stem for p in (out / f'{NAME}_logs').glob('*.log'))
    assert logs == ['crane_sim', 'cycle_publisher', 'play', 'record']

    # The demo's own validate report (validate's exact limits: position 1e-9 m, tension 1e-6 N).
    simulated = re.search(r're-simulated ([0-9.]+) s at 100 Hz from \d+ inputs \(time base: applied, exact replay',
                          result.stdout)
    assert simulated and float(simulated[1]) >= CYCLE_S, result.stdout[-4000:]


def test_demo_offline_simulates_and_plots(tmp_path: Path) -> None:
    """demo --offline: the paper-crane-cycle scenario simulated offline and plotted, no ROS graph."""
    out = tmp_path / 'out'
    result = subprocess.run([*command(), 'demo', '--offline', '--out', str(out)], capture_output=True,
                            text=True, timeout=300, check=False, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr[-4000:]
    assert bag_info(out / 'paper-crane-cycle').count > 0
    assert len(list((out / 'paper-crane-cycle_plots').glob('*.png'))) == 4
    assert_whole_run_animated(out / 'paper-crane-cycle_plots' / ANIMATION, CYCLE_S)


def test_demo_refuses_bad_options(tmp_path: Path) -> None:
    """A bad rate or a missing wind bag ends with one line and exit 2, before anything starts."""
    for args, text in ((['--rate', '0'], '--rate must be in (0, 20], got 0.0'),
                       (['--wind-bag', str(tmp_path / 'none')], 'no such bag')):
        result = subprocess.run([*command(), 'demo', '--out', str(tmp_path), *args], capture_output=True,
                                text=True, timeout=120, check=False)
        assert result.returncode == 2
        assert text in result.stderr.strip().splitlines()[-1]


STOP_S = 5.0
"""How soon after a SIGTERM nothing of the demo may run, s (issue: no process within 5 s)."""


@pytest.mark.slow
def test_demo_stops_on_sigterm_mid_run_and_keeps_the_bag(tmp_path: Path) -> None:
    """SIGTERM to a live demo mid-cycle: it and every process it started are gone within 5 s, and
    the bag recorded so far opens and holds what the recorder had flushed."""
    out = tmp_path / 'out'
    log = tmp_path / 'demo.err'
    with log.open('w') as err:
        demo = subprocess.Popen([*command(), 'demo', '--out', str(out)], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=err)
    bag = out / NAME
    started: set[int] = set()
    try:
        wait_until(lambda: 'the working cycle and the wind start' in log.read_text(), timeout=300,
                   what='the working cycle to start', why=lambda: log.read_text()[-4000:])
        wait_until(lambda: snapshot_counts(bag).get('/load/pose', 0) >= 100, timeout=60,
                   what='a flush with a second of poses', why=lambda: log.read_text()[-4000:])
        flushed = snapshot_counts(bag)['/load/pose']
        started = descendants(demo.pid)
        assert len(started) >= 4, started  # the node, the recorder, the cycle publisher, the player
        demo.send_signal(signal.SIGTERM)
        sent = time.monotonic()
        wait_until(lambda: not living({demo.pid, *started}), timeout=STOP_S,
                   what=f'the demo and its processes to stop: {sorted(living({demo.pid, *started}))} still run')
        stopped_s = time.monotonic() - sent
    finally:
        left = living(started | descendants(demo.pid))
        if demo.poll() is None:
            demo.kill()
        demo.wait()
        for pid in left:
            os.kill(pid, signal.SIGKILL)
    assert demo.returncode == 130, log.read_text()[-4000:]
    assert 'crane-wind-sim: interrupted' in log.read_text()
    counts = {t.topic: t.count for t in bag_info(bag).topics}
    assert counts['/load/pose'] >= flushed
    print(f'stopped {stopped_s:.2f} s after SIGTERM; the bag holds {counts["/load/pose"]} poses')
