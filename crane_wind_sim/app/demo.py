"""The main job, live: the whole stack as a user runs it (what ``crane-wind-sim demo`` runs).

Every part is its own process on one ROS domain, talking over DDS:

    crane_sim            the simulator node: the paper's crane (msg_config/paper_crane.yaml),
                         publish_clock, real_time_factor = rate
    crane-wind-sim play  the crane-scale-gust anemometer bag (bags/anemometer_2012_06_07_crane_gusts)
                         into wind/velocity, from wind_offset_s on, at rate
    cycle_publisher      the paper's working cycle (slew, telescope, luff, winch) on joint_commands,
                         in sim time (/clock)
    anti_sway            (with anti_sway) the slew controller between them: the cycle goes to
                         operator/joint_commands, the controller commands joint_commands
    crane-wind-sim record  the node's inputs and outputs, /clock, /diagnostics and its markers
                         (receive times; the messages are stamped in sim time), into
                         OUT/live-crane-cycle/
    crane-wind-sim view  (with view_port) the node's topics served to Foxglove on
                         ws://localhost:view_port (docs/visualisation.md)

The parts start at once; the demo waits until the recorder has subscribed to every topic and
stored the node's parameters, and the cycle publisher hears /clock (so the node hears it: they
found each other), then resumes the player and starts the cycle together, and stops the recorder
and the node a second (sim time) after the cycle and the wind end. Then ``validate`` re-simulates
the bag offline from its inputs and compares (report printed, overlays in
OUT/live-crane-cycle_validation/), and ``plot`` draws it (OUT/live-crane-cycle_plots/, with an
animation of the run, animation.gif, at ANIMATION_SPEED times real time). Each process's output
is in OUT/live-crane-cycle_logs/.

The validation is exact: the recorder takes the node's ~/applied/* topics (what each tick fed
the physics, from the first tick on), so validate replays the same inputs at the same ticks and
the demo passes only if the re-simulation reproduces the live run (validate's EXACT_LIMITS:
position 1e-9 m, tension 1e-6 N), however busy the machine was.

The domain: ROS_DOMAIN_ID if set, else a free one (crane_wind_sim.ros.launch.isolated_domain),
printed so that RViz or Foxglove can join it; discovery stays on this machine unless
ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, NamedTuple

from .. import process, stamps
from ..bag.record import default_topics
from ..bag.shipped import CRANE_GUSTS_BAG
from ..control import PAPER_CYCLE
from ..core import ParameterError
from ..core.checks import number
from ..messages.interface import resolve
from ..messages.markers import TOPIC as MARKERS_TOPIC
from ..resources import share_path
from ..ros.launch import Launched, LaunchError, LaunchTimeout, isolated_domain, stop_all, wait_for

NAME = 'live-crane-cycle'
ANIMATION = 'animation.gif'
"""The animation's file name, in the plots' directory."""
ANIMATION_SPEED = 2.0
"""Sim seconds per second of the animation: the 40-s cycle in about 20 s (about 200 frames)."""
WIND_OFFSET_S = 510.0
"""Where the wind starts in the anemometer bag, s: the stretch of the record (12:53:30 on) that
the offline paper-crane-cycle scenario is made from, gusts up to 18 m/s."""
TAIL_S = 1.0
"""Sim time recorded after the cycle and the wind end, s."""


class DemoOptions(NamedTuple):
    """How to run the live demo."""

    out: Path = Path('out')
    storage: str = 'mcap'
    rate: float = 1.0
    """Real-time factor of the node, and the player's rate."""
    wind_bag: Path | None = None
    """Default: the shipped crane-scale-gust anemometer bag."""
    wind_offset_s: float = WIND_OFFSET_S
    anti_sway: bool = False
    domain_id: int | None = None
    """None: ROS_DOMAIN_ID if set, else a free one."""
    view_port: int | None = None
    """Serve the run to Foxglove on this port (crane-wind-sim view); None: no viewer."""
    setup_timeout_s: float = 90.0


class DemoResult(NamedTuple):
    """Where the outputs are, and how the validation went."""

    bag: Path
    plots: list[Path]
    validation: Path
    logs: Path
    passed: bool
    """The bag replayed exactly and reproduced the live run."""
    report: str
    domain_id: int
    wall_s: float
    animation: Path | None = None
    """The GIF of the run, beside the plots."""


class _Probe:
    """The demo's own node: the graph, /clock, service calls."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node('crane_wind_sim_demo', context=self.context, start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.clock_ns: int | None = None

        def on_clock(msg: Any) -> None:
            self.clock_ns = stamps.stamp_ns(msg.clock)

        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.node.create_subscription(Clock, '/clock', on_clock, qos)

    def spin(self) -> None:
        try:
            self.executor.spin_once(timeout_sec=0.05)
        except RuntimeError:
            if process.stop_requested():  # the stop's KeyboardInterrupt, come out of rclpy's C++ as this
                raise KeyboardInterrupt from None
            raise

    def subscribed_by(self, topic: str, node: str) -> bool:
        return any(i.node_name == node for i in self.node.get_subscriptions_info_by_topic(topic))

    def published(self, topic: str) -> list[str]:
        return [i.node_name for i in self.node.get_publishers_info_by_topic(topic)]

    def trigger(self, service: str, *, timeout: float) -> Any:
        from std_srvs.srv import Trigger

        client = self.node.create_client(Trigger, service)
        try:
            wait_for(client.service_is_ready, self.spin, timeout=timeout, what=f'the service {service}')
            future = client.call_async(Trigger.Request())
            wait_for(future.done, self.spin, timeout=timeout, what=f'the answer of {service}')
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@contextlib.contextmanager
def _domain(choice: int | None) -> Iterator[int]:
    if choice is not None:
        yield choice
    elif os.environ.get('ROS_DOMAIN_ID'):
        yield int(os.environ['ROS_DOMAIN_ID'])
    else:
        with isolated_domain() as domain:
            yield domain


@contextlib.contextmanager
def _localhost() -> Iterator[None]:
    """Keep discovery on this machine for the block unless ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise."""
    if os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'):
        yield
        return
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    try:
        yield
    finally:
        os.environ.pop('ROS_AUTOMATIC_DISCOVERY_RANGE', None)


def _check(options: DemoOptions) -> Path:
    number('--rate', options.rate, low=0.0, high=20.0, low_open=True, smallest=1e-3)
    number('--wind-offset', options.wind_offset_s, low=0.0, high=1.0e7, unit=' s')
    if options.domain_id is not None:
        number('--domain-id', options.domain_id, low=0, high=232, integer=True)
    wind = options.wind_bag or share_path('bags', CRANE_GUSTS_BAG)
    if not wind.exists():
        msg = f'{wind}: no such bag'
        raise ParameterError(msg)
    if options.view_port is not None:
        number('--view', options.view_port, low=1, high=65535, integer=True)
    return wind


def run(options: DemoOptions = DemoOptions(), *, log: Callable[[str], None] = print) -> DemoResult:
    """Run the live demo; return where the outputs are and whether the bag validated.

    Raises:
        ParameterError: Bad options.
        LaunchError: A part failed to start or ended badly (its log's tail is in the message).
        LaunchTimeout: A part did not get ready or did not end in time (what is named).
    """
    wind = _check(options)
    out = options.out
    bag = out / NAME
    logs = out / f'{NAME}_logs'
    plots_dir = out / f'{NAME}_plots'
    validation = out / f'{NAME}_validation'
    out.mkdir(parents=True, exist_ok=True)
    for old in (bag, plots_dir, validation, logs):
        if old.is_dir():
            shutil.rmtree(old)
    started = time.monotonic()
    with _domain(options.domain_id) as domain, _localhost():
        env = {'ROS_DOMAIN_ID': str(domain),
               'ROS_AUTOMATIC_DISCOVERY_RANGE': os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}
        log(f'ROS domain {domain} (ROS_DOMAIN_ID={domain} to watch it in RViz or Foxglove); logs in {logs}')
        _live(options, wind, bag, logs, env, domain, log)
    from ..bag.validate import format_report, validate
    from ..visualisation.plot import plot_bag

    log(f'validating {bag} (re-simulating it offline from its inputs)')
    report = validate(bag, plots=validation)
    text = format_report(report)
    plots = plot_bag(bag, plots_dir)
    from ..visualisation.animate import animate_bag

    animation = animate_bag(bag, plots_dir / ANIMATION, speed=ANIMATION_SPEED).path
    return DemoResult(bag, plots, validation, logs, report.reproduced, text, domain, time.monotonic() - started,
                      animation)


def _live(options: DemoOptions, wind: Path, bag: Path, logs: Path, env: dict[str, str], domain: int,
          log: Callable[[str], None]) -> None:
    """Run the processes, from start to the closed bag."""
    py = sys.executable
    rate = options.rate
    duration = max(m.end for m in PAPER_CYCLE)
    params = share_path('msg_config', 'paper_crane.yaml')
    commands = 'operator/joint_commands' if options.anti_sway else 'joint_commands'
    markers = resolve(MARKERS_TOPIC.name)
    procs: dict[str, Launched] = {}

    def start(name: str, args: list[str]) -> Launched:
        procs[name] = Launched([py, *args], name=name, log_dir=logs, env=env)
        return procs[name]

    probe = _Probe(domain)
    try:
        start('crane_sim', ['-m', 'crane_wind_sim.ros.executable', '--ros-args', '--params-file', str(params),
                            '-p', 'publish_clock:=true', '-p', f'real_time_factor:={float(rate)!r}'])
        start('record', ['-m', 'crane_wind_sim', 'record', '-o', str(bag), '-s', options.storage,
                         '--clock-wait', '60', '--flush-interval', '0.5', *default_topics(), markers])
        start('cycle_publisher', ['-m', 'crane_wind_sim.ros.cycle_publisher', '--ros-args', '-p', 'use_sim_time:=true',
                                  '-p', 'start_on_request:=true', '-r', f'joint_commands:={commands}'])
        if options.anti_sway:
            start('anti_sway', ['-m', 'crane_wind_sim.ros.anti_sway'])
        if options.view_port is not None:
            start('view', ['-m', 'crane_wind_sim', 'view', '--port', str(options.view_port)])
        start('play', ['-m', 'crane_wind_sim', 'play', str(wind), '--start-paused', '--rate', f'{rate:g}',
                       '--start-offset', f'{options.wind_offset_s:g}', '--playback-duration', f'{duration:g}'])

        def alive() -> None:
            for p in procs.values():  # the cycle publisher and the player end by themselves
                if p.name not in ('cycle_publisher', 'play') or p.returncode not in (None, 0):
                    p.check()

        def spin() -> None:
            alive()
            probe.spin()

        timeout = options.setup_timeout_s
        recorded = ['/load/pose', '/joint_states', '/rope/tension', '/clock', '/wind/velocity', '/joint_commands']
        wait_for(lambda: all(probe.subscribed_by(t, 'crane_wind_sim_recorder') for t in recorded), spin,
                 timeout=timeout, what='the recorder to subscribe to the node, the player and the commands')
        wait_for(lambda: _has_parameters(bag), spin, timeout=timeout, what="the node's parameters in the recording")
        if options.view_port is not None:
            wait_for(lambda: probe.subscribed_by('/load/pose', 'crane_wind_sim_view'), spin, timeout=timeout,
                     what='the Foxglove viewer')
            log(f'Foxglove: Open connection, ws://localhost:{options.view_port}; layout foxglove/crane_wind_sim.json')
        if options.anti_sway:
            wait_for(lambda: probe.subscribed_by('/operator/joint_commands', 'anti_sway')
                     and probe.subscribed_by('/joint_states', 'anti_sway'), spin, timeout=timeout,
                     what='the anti_sway controller')
        deadline = time.monotonic() + timeout
        while not probe.trigger('/cycle_publisher/start', timeout=timeout).success:
            if time.monotonic() > deadline:
                msg = f'the cycle publisher heard no /clock within {timeout:g} s'
                raise LaunchTimeout(msg)
            spin()
        probe.trigger('/crane_wind_sim_player/resume', timeout=timeout)
        wait_for(lambda: probe.clock_ns is not None, spin, timeout=timeout, what='/clock')
        assert probe.clock_ns is not None
        begin = probe.clock_ns
        log(f'the working cycle and the wind start at t = {stamps.to_seconds(begin):.2f} s of sim time; '
            f'{duration:g} s of cycle at {rate:g}x real time')
        wall = 3.0 * duration / rate + timeout
        wait_for(lambda: procs['cycle_publisher'].returncode is not None, spin, timeout=wall,
                 what='the end of the working cycle')
        wait_for(lambda: procs['play'].returncode is not None, spin, timeout=wall, what='the end of the wind')
        for name in ('cycle_publisher', 'play'):
            if procs[name].returncode != 0:
                procs[name].check()
        end = (probe.clock_ns or begin) + stamps.from_seconds(TAIL_S)
        wait_for(lambda: (probe.clock_ns or 0) >= end, spin, timeout=timeout, what='the last second of sim time')
        code = procs['record'].stop()
        if code != 0:
            msg = f'the recorder exited with {code}:\n{procs["record"].output()[-4000:]}'
            raise LaunchError(msg)
    finally:
        stop_all(list(procs.values()))
        probe.close()


def _has_parameters(bag: Path) -> bool:
    from ..bag.keys import PARAMS_KEY

    try:
        return PARAMS_KEY in (bag / 'metadata.yaml').read_text()
    except OSError:
        return False


def summary(result: DemoResult) -> list[str]:
    """Return the lines that say where the outputs are."""
    return [
        f'bag          {result.bag}  (recorded from the live node; Foxglove opens it, ros2 bag play plays it)',
        f'plots        {result.plots[0].parent}  ({len(result.plots)} PNGs: the load path, time series)'
        if result.plots else 'plots        none',
        f'animation    {result.animation}  (the crane, rope, load and wind, {ANIMATION_SPEED:g}x real time)'
        if result.animation else 'animation    none',
        (f'validation   {result.validation}  ({"reproduced exactly" if result.passed else "NOT reproduced"}: '
         'the bag re-simulated offline from its applied inputs, overlays)'),
        f'logs         {result.logs}  (one per process)',
        f'took {result.wall_s:.0f} s on ROS domain {result.domain_id}',
    ]


__all__ = ['ANIMATION', 'ANIMATION_SPEED', 'NAME', 'WIND_OFFSET_S', 'DemoOptions', 'DemoResult', 'run', 'summary']
