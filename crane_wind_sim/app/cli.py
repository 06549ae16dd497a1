"""The `crane-wind-sim` command: simulate offline, plot a bag, run the demo."""

from __future__ import annotations

import argparse
import re
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn

from .. import config, process
from ..bag.keys import PARAMS_KEY  # noqa: F401 - re-exported for the tests and users of cli
from ..bag.simulate import MAX_DURATION_S, SimulateOptions
from ..bag.simulate import simulate as run_simulation
from ..bag.writer import COMPRESSIONS
from ..core.checks import NumberError, number
from ..errors import CliError, CraneSimError, one_line
from ..package import __version__
from ..scenarios.builtin import DEFAULT_SCENARIO, SCENARIOS

PROG = 'crane-wind-sim'


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and exit 2), as every other error of the command."""

    def error(self, message: str) -> NoReturn:
        """Print the problem on one line, the option first when a check named it; exit 2."""
        found = re.fullmatch(r'argument ([^:]+): (-.*)', message, flags=re.DOTALL)
        text = found.group(2) if found else message
        self.exit(2, f'{PROG}: error: {" ".join(text.split())} (see {self.prog} --help)\n')


def _number(option: str, **bounds: Any) -> Callable[[str], float]:
    """Return the argparse type of a numeric option: the text as a number that passes number()."""
    integer = bool(bounds.get('integer'))

    def parse(text: str) -> float:
        try:
            value: float = int(text) if integer else float(text)
        except ValueError:
            msg = f'{option} must be {"a whole number" if integer else "a number"}, got {text!r}'
            raise argparse.ArgumentTypeError(msg) from None
        try:
            return number(option, value, **bounds)
        except NumberError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = option
    parse.bounds = bounds  # type: ignore[attr-defined]  # for the tests: which options are checked
    return parse




def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description='A rotary crane and its load swinging under wind (ROS 2 Jazzy).',
    )
    parser.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')

    sim = sub.add_parser('simulate', help='run the simulation offline, from input bags to an output bag')
    _simulate_args(sim)

    plot = sub.add_parser('plot', help='draw the load path and time series of a bag as PNGs')
    plot.add_argument('bag', type=Path, help='a bag written by simulate or recorded from the node')
    plot.add_argument('--out', type=Path, default=None, help='directory of the PNGs (default: beside the bag)')
    plot.add_argument('--animate', type=Path, default=None, metavar='FILE',
                      help='also animate the crane, rope, load and wind to FILE.gif (matplotlib and Pillow) '
                      'or FILE.mp4 (needs ffmpeg)')
    plot.add_argument('--speed', type=_number('--speed', low=0.0, high=1.0e4, low_open=True, smallest=1e-3),
                      default=1.0, metavar='X',
                      help='sim seconds per second of animation (default 1: real time)')
    plot.add_argument('--fps', type=_number('--fps', low=0.0, high=1.0e4, low_open=True, smallest=1e-3), default=10.0,
                      help='frames per second of animation (default 10)')

    _demo_parser(sub)
    _record_parser(sub)
    _play_parser(sub)
    _validate_parser(sub)
    _sweep_parser(sub)
    _view_parser(sub)
    _urdf_parser(sub)
    sub.add_parser('precompile', help="compile the core ahead of its first use (numba's cache beside the modules)",
                   description="Compile the core's numba functions once, so that the node's first start takes "
                   "a second instead of compiling for half a minute (dev/bootstrap and a colcon build do it; "
                   "run it after a pip install).")
    from ..design.fmu.build import add_parser as _fmu_parser

    _fmu_parser(sub)
    return parser


def _simulate_args(p: argparse.ArgumentParser) -> None:
    p.add_argument('--scenario', choices=sorted(SCENARIOS), default=None,
                   help=f'built-in scenario: its parameter file, input bag and duration (default: {DEFAULT_SCENARIO} '
                   'when neither --params nor --inputs is given)')
    p.add_argument('--params', action='append', type=Path, default=[], metavar='FILE',
                   help='ROS 2 parameter file (/**/crane_wind_sim: ros__parameters:), repeatable, in order')
    p.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='parameter override, as ros2 run ... -p NAME:=VALUE; repeatable')
    p.add_argument('--inputs', action='append', type=Path, default=[], metavar='BAG',
                   help='bag of wind and joint-command messages on the input topics, repeatable')
    p.add_argument('--duration', type=_number('--duration', low=0.0, high=MAX_DURATION_S, low_open=True,
                                              smallest=1e-3, unit=' s'),
                   default=None, metavar='S', help='sim seconds')
    p.add_argument('--out', type=Path, default=None, metavar='BAG', help='output bag (default: out/<scenario>)')
    p.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    p.add_argument('--overwrite', action='store_true', help='replace an existing output bag')
    p.add_argument('--quiet', action='store_true', help='no progress')
    p.add_argument('--markers', action='store_true',
                   help='also write ~/markers (RViz/Foxglove MarkerArray) at markers.rate_hz of sim time')
    p.add_argument('--output-rate', type=_number('--output-rate', low=0.0, high=1.0e6, low_open=True, smallest=1e-3,
                                                 unit=' Hz'), default=None, metavar='HZ',
                   help='record the outputs at HZ of sim time (the first tick of each period; default: every tick)')
    p.add_argument('--compression-format', choices=COMPRESSIONS, default=None,
                   help='compress the MCAP chunks (read back by ros2 bag, rosbags and mcap; default: none)')
    _wind_args(p)


def _wind_args(p: argparse.ArgumentParser) -> None:
    from ..scenarios.wind_spec import SPEC_HELP

    p.add_argument('--wind', default=None, metavar='SPEC',
                   help='wind source (see below) on the anemometer topics, replacing the wind of the '
                   'input bags, e.g. eog:mean=10,gust=6,start=5')
    p.epilog = SPEC_HELP
    p.formatter_class = argparse.RawDescriptionHelpFormatter


def simulate_options(args: argparse.Namespace) -> SimulateOptions:
    """Return the SimulateOptions of parsed simulate arguments."""
    return SimulateOptions(
        scenario=args.scenario, params=tuple(args.params), overrides=tuple(args.param), inputs=tuple(args.inputs),
        duration_s=args.duration, out=args.out, storage=args.storage, overwrite=args.overwrite,
        markers=args.markers, wind=args.wind, output_rate_hz=args.output_rate, compression=args.compression_format,
    )


def simulate(options: SimulateOptions, *, quiet: bool = False) -> Path:
    """Run the offline simulation; report progress and warnings on stderr; return the output bag."""

    def say(text: str) -> None:
        print(f'{PROG}: {text}', file=sys.stderr, flush=True)

    def warn(text: str) -> None:
        print(f'{PROG}: warning: {text}', file=sys.stderr)

    result = run_simulation(options, log=None if quiet else say, warn=warn)
    if not quiet:
        wall = result.wall_s
        speed = result.duration_s / max(wall, 1e-9)
        say(f'{result.duration_s:g} s simulated in {wall:.2f} s ({speed:.0f}x real time), wrote {result.out}')
    return result.out


def plot(args: argparse.Namespace) -> list[Path]:
    """Draw the PNGs of a bag, and its animation with --animate."""
    from ..visualisation.plot import plot_bag

    animation = getattr(args, 'animate', None)
    if animation is not None:  # before drawing anything: a bad suffix or no ffmpeg ends it at once
        from ..visualisation.animate import AnimationError, check_output

        try:
            check_output(animation, speed=args.speed, fps=args.fps)
        except AnimationError as exc:
            raise CliError(str(exc)) from None
    out = args.out or args.bag.parent / f'{args.bag.name}_plots'
    files = plot_bag(args.bag, out)
    if animation is not None:
        from ..visualisation.animate import animate_bag

        def note(text: str) -> None:
            print(f'{PROG}: {text}', file=sys.stderr)

        files.append(animate_bag(args.bag, animation, speed=args.speed, fps=args.fps, on_note=note).path)
    for f in files:
        print(f)
    return files


def _urdf_parser(sub: Any) -> None:
    from ..messages.urdf import TOPICS

    p = sub.add_parser(
        'urdf', help="print the crane's URDF, as the node publishes it on robot_description",
        description="Print the crane's URDF for parameter files and overrides, as the node with these "
        "parameters publishes it on robot_description: for robot_state_publisher's robot_description "
        "parameter, check_urdf or RViz (docs/ros2-control.md).",
    )
    p.add_argument('--params', action='append', type=Path, default=[], metavar='FILE',
                   help='ROS 2 parameter file (/**/crane_wind_sim: ros__parameters:), repeatable, in order')
    p.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='parameter override, as ros2 run ... -p NAME:=VALUE; repeatable')
    p.add_argument('--joint-commands-topic', default=TOPICS['joint_commands'], metavar='TOPIC',
                   help="the node's joint_commands topic as resolved, for the <ros2_control> block "
                   f"(default: {TOPICS['joint_commands']})")
    p.add_argument('--joint-states-topic', default=TOPICS['joint_states'], metavar='TOPIC',
                   help=f"the node's joint_states topic as resolved (default: {TOPICS['joint_states']})")
    p.add_argument('-o', '--out', type=Path, default=None, metavar='FILE', help='write to FILE instead of stdout')


def urdf(args: argparse.Namespace) -> None:
    """Print (or write) the crane's URDF for the parameters given."""
    from ..messages.urdf import crane_urdf

    values = config.resolve(list(args.params), list(args.param))
    text = crane_urdf(values, {'joint_commands': args.joint_commands_topic, 'joint_states': args.joint_states_topic})
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text)


def _demo_parser(sub: Any) -> None:
    from ..visualisation.view import DEFAULT_PORT
    from .demo import WIND_OFFSET_S

    p = sub.add_parser(
        'demo', help="the main job: the paper's working cycle on the live node under real gusts (out/)",
        description="Run the whole stack as a user does: start the simulator node, replay the shipped "
        "crane-scale-gust anemometer bag into it (play), drive the crane through the paper's working "
        'cycle (cycle_publisher), record a bag (record), validate it and draw the plots; all under OUT. '
        'About a minute. --offline runs the paper-crane-cycle scenario offline instead (seconds).',
    )
    p.add_argument('--out', type=Path, default=Path('out'), help='output directory (default: out)')
    p.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    p.add_argument('--offline', action='store_true',
                   help='simulate the paper-crane-cycle scenario offline and plot it (no ROS graph)')
    p.add_argument('--rate', type=_number('--rate', low=0.0, high=20.0, low_open=True, smallest=1e-3),
                   default=1.0, metavar='X',
                   help="the node's real-time factor and the player's rate (default: 1, real time)")
    p.add_argument('--wind-bag', type=Path, default=None, metavar='BAG',
                   help='wind bag to replay (default: the shipped anemometer_2012_06_07_crane_gusts)')
    p.add_argument('--wind-offset', type=_number('--wind-offset', low=0.0, high=MAX_DURATION_S, unit=' s'),
                   default=WIND_OFFSET_S, metavar='S',
                   help=f'where the wind starts in the bag, s (default: {WIND_OFFSET_S:g}, gusts to 18 m/s)')
    p.add_argument('--anti-sway', action='store_true',
                   help='put the anti_sway controller between the cycle and the crane (shaped slew)')
    p.add_argument('--domain-id', type=_number('--domain-id', low=0, high=232, integer=True), default=None,
                   metavar='ID',
                   help='ROS domain (default: ROS_DOMAIN_ID if set, else a free one, printed)')
    p.add_argument('--view', nargs='?', type=_number('--view', low=1, high=65535, integer=True), const=DEFAULT_PORT,
                   default=None, metavar='PORT',
                   help=f'also serve the run to Foxglove on ws://localhost:PORT (crane-wind-sim view; '
                   f'default {DEFAULT_PORT})')


def demo(args: argparse.Namespace) -> int:
    """Run the main job live (or, with --offline, the paper's crane cycle offline); return the exit code."""
    if args.offline:
        _demo_offline(args)
        return 0
    return _demo_live(args)


def _demo_live(args: argparse.Namespace) -> int:
    """Run the live demo; print the validation and where the outputs are; 0 if it validated, else 1."""
    from ..errors import LaunchError
    from .demo import DemoOptions, run, summary

    options = DemoOptions(
        out=args.out, storage=args.storage, rate=args.rate, wind_bag=args.wind_bag,
        wind_offset_s=args.wind_offset, anti_sway=args.anti_sway, domain_id=args.domain_id,
        view_port=args.view,
    )

    def say(text: str) -> None:
        print(f'{PROG}: {text}', file=sys.stderr, flush=True)

    try:
        result = run(options, log=say)
    except LaunchError as exc:
        lines = str(exc).splitlines() or [type(exc).__name__]
        for line in lines[1:]:  # the tail of the failing process's log
            print(line, file=sys.stderr)
        msg = f'demo: {lines[0]} (the logs of every process: {args.out}/live-crane-cycle_logs)'
        raise CliError(msg) from None
    print(result.report)
    for line in summary(result):
        say(line)
    return 0 if result.passed else 1


def _demo_offline(args: argparse.Namespace) -> None:
    """Run the paper's crane cycle offline, then plot it."""
    out_dir: Path = args.out
    bag = simulate(SimulateOptions(scenario=DEFAULT_SCENARIO, out=out_dir / DEFAULT_SCENARIO, storage=args.storage,
                                   overwrite=True, markers=True))
    from .demo import ANIMATION, ANIMATION_SPEED

    plots_dir = out_dir / f'{DEFAULT_SCENARIO}_plots'
    plots = plot(argparse.Namespace(bag=bag, out=plots_dir, animate=plots_dir / ANIMATION, speed=ANIMATION_SPEED,
                                    fps=10.0))
    print(f'{PROG}: bag {bag}, {len(plots) - 1} plots and {ANIMATION} in {plots_dir}', file=sys.stderr)


def _record_parser(sub: Any) -> None:
    p = sub.add_parser(
        'record', help="record topics to a bag (default: the node's inputs and outputs)",
        description='Record topics (raw CDR) to a rosbag2 bag, MCAP by default, metadata version 9 with '
        "the publishers' offered QoS, and the simulator node's parameters. Topics are subscribed when "
        'their first publisher appears. Ctrl-C or SIGTERM closes the bag complete; a killed recorder '
        'loses at most the messages of its last flush interval: recover the rest with --recover BAG.',
    )
    p.add_argument('topics', nargs='*', metavar='TOPIC',
                   help="absolute topic names (default: the node's inputs, outputs and applied inputs, /clock, "
                   '/diagnostics)')
    p.add_argument('-a', '--all', action='store_true', dest='all_topics',
                   help='record every published topic (but /rosout and /parameter_events)')
    p.add_argument('-o', '--output', '--out', type=Path, default=None, metavar='BAG', dest='output',
                   help='bag directory (default: rosbag2_YYYY_MM_DD-HH_MM_SS)')
    p.add_argument('-s', '--storage', choices=('mcap', 'sqlite3'), default='mcap')
    p.add_argument('--flush-interval', type=_number('--flush-interval', low=0.0, high=1.0e6, low_open=True,
                                                    smallest=1e-3, unit=' s'),
                   default=1.0, metavar='S',
                   help='longest time between flushes: the most a killed recorder loses (default: 1.0 s)')
    p.add_argument('--use-sim-time', action='store_true',
                   help='log times from /clock (sim time) instead of the receive time; waits for /clock')
    p.add_argument('--clock-wait', type=_number('--clock-wait', low=0.0, high=1.0e6, unit=' s'),
                   default=10.0, metavar='S',
                   help='with --use-sim-time: how long to wait for the first /clock (default: 10 s)')
    p.add_argument('--namespace', default='/', help="the simulator node's namespace (default: /)")
    p.add_argument('--node', default=config.NODE_NAME,
                   help=f"the simulator node's name, for its parameters and ~/ topics (default: {config.NODE_NAME})")
    p.add_argument('--duration', type=_number('--duration', low=0.0, high=1.0e9, low_open=True, smallest=1e-3,
                                              unit=' s'),
                   default=None, metavar='S', help='stop after S seconds (wall time)')
    p.add_argument('--overwrite', action='store_true', help='replace an existing bag')
    p.add_argument('--recover', type=Path, default=None, metavar='BAG',
                   help='instead of recording: rewrite a killed recording complete with all it flushed')


def record(args: argparse.Namespace) -> None:
    """Record topics until Ctrl-C, SIGTERM or --duration; or recover a killed recording."""
    if args.recover is not None:
        from ..bag.recover import recover

        if args.topics or args.output is not None or args.all_topics:
            msg = '--recover BAG takes no topics, --all or --output'
            raise CliError(msg)
        got = recover(args.recover)
        print(f'{PROG}: recovered {got.path}: {got.messages} messages on {got.topics} topics',
              file=sys.stderr)
        return
    if args.all_topics and args.topics:
        msg = 'give topics or --all, not both'
        raise CliError(msg)
    out = args.output or Path(time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S'))
    if (out.exists() or out.is_symlink()) and not args.overwrite:
        msg = f'{out}: exists already (--overwrite replaces a bag)'
        raise CliError(msg)
    with _ros_errors():
        from ..bag.record import RecordOptions
        from ..bag.record import record as run_recorder

        run_recorder(RecordOptions(
            out=out, topics=tuple(args.topics), all_topics=args.all_topics, storage=args.storage,
            flush_interval_s=args.flush_interval, use_sim_time=args.use_sim_time,
            namespace=args.namespace, node=args.node, duration_s=args.duration,
            overwrite=args.overwrite, clock_wait_s=args.clock_wait,
        ))


def _play_parser(sub: Any) -> None:
    from ..bag.play import DEFAULT_CLOCK_HZ, NODE_NAME

    p = sub.add_parser(
        'play', help="publish a bag's topics with their recorded timing and QoS",
        description="Publish a bag's messages (raw CDR) with their recorded timing and QoS, as ros2 bag "
        'play does. The whole bag is checked before the first message goes out. With --start-paused '
        f'it waits for a call of /{NODE_NAME}/resume (std_srvs/Trigger; also ~/pause, ~/toggle_paused), '
        'or Enter when stdin is a terminal.',
    )
    p.add_argument('bag', type=Path, help='the bag (directory, or a .mcap or .db3 file)')
    p.add_argument('-r', '--rate', type=_number('--rate', low=0.0, high=1.0e6, low_open=True, smallest=1e-3),
                   default=1.0,
                   help='playback speed factor (default: 1)')
    p.add_argument('-l', '--loop', action='store_true', help='play again and again until stopped')
    p.add_argument('--topics', nargs='+', default=[], metavar='TOPIC', help='play only these topics')
    p.add_argument('-m', '--remap', nargs='+', action='extend', default=[], metavar='FROM:=TO',
                   help='publish topic FROM of the bag as TO')
    p.add_argument('--clock', nargs='?',
                   type=_number('--clock', low=0.0, high=1.0e4, low_open=True, smallest=1e-3, unit=' Hz'),
                   const=DEFAULT_CLOCK_HZ, default=None, metavar='HZ',
                   help=f'publish /clock with the bag time at HZ (default {DEFAULT_CLOCK_HZ:g} Hz)')
    p.add_argument('--start-paused', action='store_true', help='start paused; resume with ~/resume')
    p.add_argument('--start-offset', type=_number('--start-offset', low=0.0, high=1.0e9, unit=' s'), default=0.0,
                   metavar='S', help="skip the bag's first S seconds")
    p.add_argument('--playback-duration', type=_number('--playback-duration', low=0.0, high=1.0e9, low_open=True,
                                                       smallest=1e-3, unit=' s'),
                   default=None, metavar='S', help='play at most S seconds of the bag')
    p.add_argument('-d', '--delay', type=_number('--delay', low=0.0, high=1.0e6, unit=' s'), default=0.0, metavar='S',
                   help='wait S seconds after creating the publishers, before playing')
    p.add_argument('--node-name', default=NODE_NAME, help=f"the player node's name (default: {NODE_NAME})")


def play(args: argparse.Namespace) -> None:
    """Play a bag until its end (or, with --loop, until Ctrl-C or SIGTERM)."""
    with _ros_errors():
        from ..bag.play import PlayOptions, parse_remap
        from ..bag.play import play as run_player

        run_player(PlayOptions(
            bag=args.bag, rate=args.rate, loop=args.loop, topics=tuple(args.topics),
            remap=tuple(parse_remap(x) for x in args.remap), clock_hz=args.clock,
            start_paused=args.start_paused, start_offset_s=args.start_offset,
            playback_duration_s=args.playback_duration, delay_s=args.delay, node_name=args.node_name,
        ))


@contextmanager
def _ros_errors() -> Iterator[None]:
    """Turn rclpy's errors (bad names, failed initialisation) into one-line CliErrors."""
    try:
        yield
    except Exception as exc:
        if not type(exc).__module__.startswith('rclpy'):
            raise
        raise CliError(one_line(exc)) from None


def _validate_parser(sub: Any) -> None:
    from ..bag.validate import DEFAULT_TOLERANCE_PCT, TimeBase

    p = sub.add_parser(
        'validate', help='re-simulate a bag from its inputs and compare with its recorded outputs',
        description='Re-simulate from the inputs in the bag with the parameters recorded in it (then '
        '--params and -p on top), compare with the recorded load/pose (or --reference), rope/tension and '
        "joint_states, print RMS and maximum errors and the percentage variation of X (the paper's "
        'Fig. 10), draw overlay plots, and exit 1 if a maximum error is above its limit (2 on a bad bag or '
        'bad parameters). A bag recorded from the node with its ~/applied/* topics (record takes them by '
        'default) replays exactly: the same inputs at the same ticks; others replay approximately, placed by '
        'receive time, and the report says which. Scales: position against the swing (the largest '
        'peak-to-peak range of the load relative to the boom tip, at least 1 mm), orientation in degrees '
        'against the largest recorded rotation (at least 1 deg), tension against the weight m g, each joint '
        "against its recorded range (at least 0.01). With --against GOLDEN the bag's recorded run is "
        'compared with another recorded run on the same scales (taken from GOLDEN) instead.',
    )
    p.add_argument('bag', type=Path, help='the bag (from simulate, or recorded from the node)')
    p.add_argument('--against', type=Path, default=None, metavar='GOLDEN',
                   help='compare the recorded run with the run recorded in GOLDEN (a regression test of a '
                   'controller against its golden bag) at the stamps both have; no re-simulation')
    p.add_argument('--params', action='append', type=Path, default=[], metavar='FILE',
                   help='ROS 2 parameter file applied over the recorded parameters, repeatable')
    p.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='parameter override, repeatable')
    p.add_argument('--tolerance', type=_number('--tolerance', low=0.0, high=1.0e6, unit=' %'),
                   default=DEFAULT_TOLERANCE_PCT, metavar='PCT',
                   help="pass limit: each maximum error in percent of its quantity's scale "
                   f'(default: {DEFAULT_TOLERANCE_PCT:g})')
    p.add_argument('--tolerance-position', type=_number('--tolerance-position', low=0.0, high=1.0e9, unit=' m'),
                   default=None, metavar='M',
                   help='pass limit of the position error in metres, instead of the percentage')
    p.add_argument('--tolerance-angle', type=_number('--tolerance-angle', low=0.0, high=1.0e9, unit=' deg'),
                   default=None, metavar='DEG',
                   help='pass limit of the orientation error in degrees, instead of the percentage')
    p.add_argument('--tolerance-tension', type=_number('--tolerance-tension', low=0.0, high=1.0e9, unit=' N'),
                   default=None, metavar='N',
                   help='pass limit of the rope force error in newtons, instead of the percentage')
    p.add_argument('--exact', action='store_true',
                   help='pass only if the bag replays exactly and reproduces the run (position 1e-9 m, '
                   'orientation 1e-7 deg, tension 1e-6 N, joints 1e-9)')
    p.add_argument('--reference', default=None, metavar='TOPIC',
                   help='compare against measured load poses on TOPIC (PoseStamped, PointStamped, ...) '
                   'instead of load/pose')
    p.add_argument('--time-base', choices=[b.value for b in TimeBase], default=TimeBase.AUTO.value,
                   help="when the inputs take effect: applied (the node's ~/applied/* topics: exact), log "
                   '(log time is sim time), receive (recorded from the live node, approximate), bag-start '
                   '(no simulator outputs); default: auto, applied where the bag allows it')
    p.add_argument('--namespace', default='/', help="the simulator node's namespace in the bag (default: /)")
    p.add_argument('--plots', type=Path, default=None, metavar='DIR',
                   help='directory of the overlay PNGs (default: <bag>_validation beside the bag)')
    p.add_argument('--no-plots', action='store_true', help='draw no plots')
    p.add_argument('--no-wind-alignment', action='store_true',
                   help="receive time base: keep wind inputs at their receive-time tick instead of the tick "
                   "at which the node's recorded load/wind shows them")


def validate(args: argparse.Namespace) -> int:
    """Validate a bag; print the report; return 0 if it passes, 1 if not."""
    from ..bag.validate import Tolerances, compare_runs, format_report
    from ..bag.validate import validate as run_validation

    tolerances = Tolerances(args.tolerance, args.tolerance_position, args.tolerance_angle, args.tolerance_tension)
    plots = None if args.no_plots else (args.plots or args.bag.parent / f'{args.bag.name}_validation')
    if args.against is not None:
        report = compare_runs(args.bag, args.against, params=args.params, overrides=args.param,
                              tolerances=tolerances, namespace=args.namespace, plots=plots)
    else:
        report = run_validation(
            args.bag, params=args.params, overrides=args.param, tolerances=tolerances,
            reference=args.reference, time_base=args.time_base,
            namespace=args.namespace, plots=plots, align_wind=not args.no_wind_alignment,
            progress=lambda text: print(f'{PROG}: {text}', file=sys.stderr, flush=True),
        )
    print(format_report(report))
    if args.exact and not report.reproduced:
        print(f'{PROG}: validate --exact: the bag did not replay exactly'
              + ('' if report.exact_inputs else f' ({report.why_approximate or "approximate time base"})'),
              file=sys.stderr)
        return 1
    return 0 if report.passed else 1


def _sweep_parser(sub: Any) -> None:
    p = sub.add_parser(
        'sweep', help='run many simulations over grids and distributions of wind, load, rope and cycle',
        description='Run the runs of a sweep spec (see examples/sweep_crane_cycle.yaml) on all local cores, '
        'or on a Dask cluster with --scheduler, driving the core directly; write a journal of finished runs '
        '(runs.jsonl), a table with one row a run (results.csv) and summary plots into --out. The same spec '
        'gives the same table wherever it ran. Run again on the same --out, it resumes: finished runs are not '
        'redone. Exit 0 when every run succeeded, 1 when some failed, 2 on a bad spec, 130 when interrupted.',
    )
    p.add_argument('spec', type=Path, help='the sweep spec (YAML)')
    p.add_argument('--out', type=Path, default=None, metavar='DIR',
                   help="the sweep's directory (default: out/sweep_<name>)")
    p.add_argument('--workers', type=_number('--workers', low=1, high=4096, integer=True), default=None, metavar='N',
                   help='local worker processes (default: every core; 1 runs in this process)')
    p.add_argument('--scheduler', default=None, metavar='ADDRESS',
                   help='run on the dask.distributed cluster whose scheduler is at ADDRESS (tcp://host:8786); '
                   'its workers need crane_wind_sim installed (and --nthreads 1: a run holds the GIL)')
    p.add_argument('--fresh', action='store_true', help='discard the results already in --out and start over')
    p.add_argument('--retry-failed', action='store_true', help='run again the runs that failed before')
    p.add_argument('--no-plots', action='store_true', help='draw no plots')
    p.add_argument('--dry-run', action='store_true', help='check the spec and list its runs; run nothing')
    p.add_argument('--quiet', action='store_true', help='no progress lines (failed runs are still reported)')


def sweep(args: argparse.Namespace) -> int:
    """Run or resume a sweep; print its summary; return 0 if every run succeeded, 1 if not."""
    from ..sweep import load_spec, run_defs, run_sweep, summary_lines
    from ..sweep.runs import describe

    def say(text: str) -> None:
        print(f'{PROG}: sweep: {text}', file=sys.stderr, flush=True)

    spec = load_spec(args.spec)
    if args.dry_run:
        axes = ', '.join(f'{n} ({len(f.values)})' for n, f in spec.axes) or 'none'
        print(f'{spec.name}: {spec.total} runs = {spec.points} grid points x {spec.runs}; axes: {axes}; '
              f'{spec.warmup:g} s warm-up + {spec.duration:g} s each; digest {spec.digest[:16]}')
        for listed in run_defs(spec, iter(range(min(spec.total, 10)))):
            print(f'  run {listed.number}: {describe(listed)}')
        if spec.total > 10:
            print(f'  ... {spec.total - 10} more')
        return 0
    out = args.out or Path('out') / f'sweep_{spec.name}'
    quiet = args.quiet

    def report(text: str) -> None:
        if not quiet or ' failed (' in text or text.startswith(('warning', 'interrupted')):
            say(text)

    summary = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler, fresh=args.fresh,
                        retry_failed=args.retry_failed, plots=not args.no_plots, report=report)
    for line in summary_lines(summary.rows):
        print(line)
    print(f'table: {summary.table}')
    for figure in summary.plots:
        print(f'plot: {figure}')
    if not quiet:
        rate = summary.executed / max(summary.elapsed, 1e-9)
        say(f'{summary.executed} runs in {summary.elapsed:.1f} s ({rate:.2f} runs/s), '
            f'{summary.skipped} already done; wrote {summary.out}')
    return 0 if summary.failed == 0 else 1


def _view_parser(sub: Any) -> None:
    from ..visualisation.view import DEFAULT_PORT

    p = sub.add_parser(
        'view', help='serve the live node to Foxglove over WebSocket (no ROS install or bridge needed)',
        description="Subscribe to the simulator node's topics over DDS (raw CDR) and serve them as they are "
        '(ROS 2 schemas, CDR) on a Foxglove WebSocket server on 127.0.0.1 (loopback only), with foxglove-sdk: '
        'in the Foxglove app, Open connection, ws://localhost:PORT, then import foxglove/crane_wind_sim.json. '
        "Default topics: the node's inputs and outputs, /clock, /diagnostics, its markers, /tf, /tf_static. "
        'Ctrl-C or SIGTERM stops it.',
    )
    p.add_argument('topics', nargs='*', metavar='TOPIC', help='absolute topic names (default: as above)')
    p.add_argument('-a', '--all', action='store_true', dest='all_topics',
                   help='serve every published topic (but /rosout and /parameter_events)')
    p.add_argument('--port', type=_number('--port', low=0, high=65535, integer=True), default=DEFAULT_PORT,
                   help=f'TCP port on 127.0.0.1 (default: {DEFAULT_PORT}; 0 takes a free one, printed)')
    p.add_argument('--namespace', default='/', help="the simulator node's namespace (default: /)")
    p.add_argument('--node', default=config.NODE_NAME,
                   help=f"the simulator node's name, for its ~/ topics (default: {config.NODE_NAME})")
    p.add_argument('--duration',
                   type=_number('--duration', low=0.0, high=1.0e7, low_open=True, smallest=1e-3, unit=' s'),
                   default=None, metavar='S', help='stop after S seconds (wall time)')


def view(args: argparse.Namespace) -> None:
    """Serve the live topics to Foxglove until Ctrl-C, SIGTERM or --duration."""
    if args.all_topics and args.topics:
        msg = 'give topics or --all, not both'
        raise CliError(msg)
    with _ros_errors():
        from ..visualisation.view import ViewError, ViewOptions
        from ..visualisation.view import view as serve

        try:
            serve(ViewOptions(
                port=args.port, topics=tuple(args.topics), all_topics=args.all_topics,
                namespace=args.namespace, node=args.node, duration_s=args.duration,
            ))
        except ViewError as exc:
            raise CliError(str(exc)) from None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line (sys.argv if argv is None: the process's own, which dies with its parent).

    SIGINT, SIGTERM and SIGHUP stop a command alike: its children are stopped and its files closed.
    """
    args = _parser().parse_args(argv)
    if argv is None:
        process.follow_parent()
    try:
        with process.stops_as_interrupt():
            return _run(args)
    except CraneSimError as exc:
        print(f'{PROG}: error: {one_line(exc)}', file=sys.stderr)
        return 2
    except OSError as exc:  # a path that cannot be made or written (under a file, no permission, disk full)
        where = f'{exc.filename}: ' if exc.filename else ''
        print(f'{PROG}: error: {where}{exc.strerror or one_line(exc)}', file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        # Interrupted while stopping after an error: say the error too, or it is lost.
        cause = exc.__context__
        after = f' (while stopping after: {one_line(cause)})' if isinstance(cause, Exception) else ''
        print(f'{PROG}: interrupted{after}', file=sys.stderr)
        return 130


def _run(args: argparse.Namespace) -> int:
    """Run the command args names; return its exit code."""
    if args.command == 'simulate':
        simulate(simulate_options(args), quiet=args.quiet)
    elif args.command == 'plot':
        plot(args)
    elif args.command == 'demo':
        return demo(args)
    elif args.command == 'record':
        record(args)
    elif args.command == 'play':
        play(args)
    elif args.command == 'validate':
        return validate(args)
    elif args.command == 'sweep':
        return sweep(args)
    elif args.command == 'view':
        view(args)
    elif args.command == 'urdf':
        urdf(args)
    elif args.command == 'precompile':
        from ..precompile import main as precompile

        return precompile()
    elif args.command == 'fmu':
        from ..design.fmu.build import run as build_fmu

        build_fmu(args)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
