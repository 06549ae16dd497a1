"""Shared test setup: ROS graph isolation per test and the suite's markers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from crane_wind_sim.ros.launch import isolated_domain

# Set before any test imports rclpy, so no DDS participant of the suite leaves this machine.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

# CRANE_SIM_DOMAIN_IDS=FIRST-LAST moves the suite to other ids, so that two runs on one machine
# (two checkouts, or a run beside the demo) do not cross-talk.


@pytest.fixture(autouse=True)
def ros_domain_id() -> Iterator[int]:
    """Give every test a ROS_DOMAIN_ID no one else on the machine holds, and localhost-only discovery.

    The ids are held as the kit and the demo hold theirs (crane_wind_sim.ros.launch.isolated_domain,
    a lock per id): a simulator that a test starts with the kit, on another worker or inside the
    test, never lands on a domain a test is using (ids handed out per worker without the lock
    did, and a test heard another's robot_description).
    """
    with isolated_domain() as domain_id:
        yield domain_id


# Every process the suite starts inherits these marks in its environment, so that one still alive
# after its test is found, re-parented to init or not, and named: the session's (this process's,
# one per xdist worker), checked after each test and at the session's end, and the run's (the
# same in every worker), checked by the process pytest was started as once the workers are gone.
SESSION_MARK = 'CRANE_SIM_TEST_SESSION'
# The tests stop what they start with SIGINT, as Ctrl-C does. A suite run in the background of a
# script inherits SIGINT ignored, and its children would too: the suite takes it back.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
RUN_MARK = 'CRANE_SIM_TEST_RUN'
os.environ[SESSION_MARK] = uuid.uuid4().hex
os.environ.setdefault(RUN_MARK, os.environ[SESSION_MARK])
LEFT_GRACE_S = 5.0
"""How long a process the test stopped may take to be gone (its exit reaped) after the test."""
SESSION_HELPERS = ('multiprocessing.resource_tracker', 'multiprocessing.forkserver')
"""Processes that serve the test process itself for the session and end with it (Python's own)."""


def suite_processes(key: str = SESSION_MARK) -> dict[int, str]:
    """Return the live processes (pid: command line) that carry this session's (or run's) mark, but this one."""
    mark = f'{key}={os.environ[key]}'.encode() + b'\0'
    found = {}
    for entry in os.scandir('/proc'):
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            with open(f'/proc/{entry.name}/environ', 'rb') as f:
                if mark not in f.read():
                    continue
            with open(f'/proc/{entry.name}/cmdline', 'rb') as f:
                command = f.read().replace(b'\0', b' ').decode(errors='replace').strip()
        except OSError:  # gone, or a zombie (its environment is no longer readable)
            continue
        if command and not any(helper in command for helper in SESSION_HELPERS):
            found[int(entry.name)] = command
    return found


def _state(pid: int) -> str:
    """Return what /proc says of a process's state, parent and signals (why it did not stop)."""
    try:
        status = Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return 'gone'
    wanted = ('State', 'PPid', 'SigBlk', 'SigIgn', 'SigCgt')
    return ', '.join(line.replace('\t', ' ') for line in status.splitlines() if line.split(':')[0] in wanted)


def _kill(pids: dict[int, str]) -> None:
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


@pytest.fixture(autouse=True)
def nothing_left_running(request: pytest.FixtureRequest) -> Iterator[None]:
    """Fail a test that leaves a process it started alive (after a grace period), naming it; kill it.

    Session fixtures that a test asks for are set up before this one, so what they start is in
    the processes seen before the test, and stays theirs.
    """
    before = set(suite_processes())
    yield
    deadline = time.monotonic() + LEFT_GRACE_S
    while left := {pid: cmd for pid, cmd in suite_processes().items() if pid not in before}:
        if time.monotonic() > deadline:
            _kill(left)
            names = '; '.join(f'pid {pid} ({_state(pid)}): {cmd[:200]}' for pid, cmd in sorted(left.items()))
            pytest.fail(f'{request.node.nodeid} left {len(left)} process(es) running {LEFT_GRACE_S:g} s after it'
                        f' (killed now): {names}', pytrace=False)
        time.sleep(0.05)


@pytest.hookimpl(trylast=True)  # after xdist has stopped its workers
def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Fail the run if a process the suite started outlives its session fixtures; name and kill it."""
    key = SESSION_MARK if os.environ.get('PYTEST_XDIST_WORKER') else RUN_MARK
    deadline = time.monotonic() + LEFT_GRACE_S
    while left := suite_processes(key):
        if time.monotonic() > deadline:
            _kill(left)
            for pid, cmd in sorted(left.items()):
                print(f'\nERROR: a process the suite started outlived it (killed now): pid {pid}: {cmd[:200]}',
                      file=sys.stderr)
            session.exitstatus = pytest.ExitCode.TESTS_FAILED
            return
        time.sleep(0.05)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Run the slow tests first: under xdist a long test that starts last leaves the other workers idle."""
    items.sort(key=lambda item: item.get_closest_marker('slow') is None)


def pytest_configure(config: pytest.Config) -> None:
    """Register the suite's markers; give the processes the suite starts a SIGHUP that stops them.

    The tools keep an ignored SIGHUP, as nohup asks (crane_wind_sim.process.detached), and a
    child inherits an ignored signal: a suite started under nohup would hand every process it
    starts an ignored SIGHUP, and the tests that SIGHUP stops them would fail. The nohup case is
    tested on its own (test_process.py).
    """
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    config.addinivalue_line('markers', 'slow: takes more than a few seconds (-m "not slow")')
    config.addinivalue_line(
        'markers', 'soak: runs for an hour or more; deselected by default (setup.cfg), run with -m soak'
    )


ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'crane_wind_sim'


@pytest.fixture(scope='session')
def colcon_install(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Build the package with colcon once per session; return its install base.

    The build compiles the core into the install (setup.py's build_py), as a user's colcon build
    does: an installed node comes up from numba's cache (test_package.py checks it).
    """
    base = tmp_path_factory.mktemp('colcon')
    colcon = Path(sys.executable).parent / 'colcon'
    result = subprocess.run(
        [str(colcon), '--log-base', str(base / 'log'), 'build', '--base-paths', str(ROOT),
         '--build-base', str(base / 'build'), '--install-base', str(base / 'install')],
        cwd=base, capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=300, check=False,
    )
    assert result.returncode == 0, f'colcon build failed:\n{result.stdout}\n{result.stderr}'
    return base / 'install' / PACKAGE


def installed_env(install: Path) -> dict[str, str]:
    """Return os.environ with PYTHONPATH pointing at the install's site-packages."""
    (site,) = install.glob('lib/python3*/site-packages')
    return {**os.environ, 'PYTHONPATH': str(site)}


@pytest.fixture
def installed_node(colcon_install: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Make subprocess tests run the colcon-installed crane_sim (as ros2 run does); return it."""
    exe = colcon_install / 'lib' / PACKAGE / 'crane_sim'
    monkeypatch.setenv('CRANE_SIM_EXECUTABLE', str(exe))
    monkeypatch.setenv('PYTHONPATH', installed_env(colcon_install)['PYTHONPATH'])
    return exe


@pytest.fixture(scope='session', autouse=True)
def compiled_core() -> None:
    """Compile the core once (crane_wind_sim.precompile), before a test starts a node.

    numba keeps what it compiles on disk beside the modules; a node started on a fresh clone then
    loads it in a second, instead of compiling for 15-20 s before it comes up (the tests wait 20 s
    for a node).
    """
    from crane_wind_sim.precompile import precompile

    precompile()


@pytest.fixture(scope='session')
def msgs_env() -> dict[str, str]:
    """Build dev/msgs/ (tf2_msgs, simulation_interfaces, control_msgs) from the ROS wheels once (dev/build_msgs,
    cached); return the env that finds them.

    The environment puts the package on PYTHONPATH and its libraries on LD_LIBRARY_PATH, for
    subprocesses: the test process itself stays without them, as a pip install is.
    """
    result = subprocess.run(
        [str(ROOT / 'dev' / 'build_msgs')], capture_output=True, text=True, stdin=subprocess.DEVNULL,
        timeout=600, check=False,
    )
    assert result.returncode == 0, f'dev/build_msgs failed:\n{result.stderr}'
    prefix = Path(result.stdout.strip().splitlines()[-1])
    (site,) = prefix.glob('lib/python3*/site-packages')
    paths = {'PYTHONPATH': str(site), 'LD_LIBRARY_PATH': str(prefix / 'lib')}
    return {k: os.pathsep.join(filter(None, [v, os.environ.get(k, '')])) for k, v in paths.items()}
