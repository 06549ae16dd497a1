"""The crane as a URDF (robot_description), generated from the node's parameters, without ROS.

The kinematic chain is the core's (core/crane.py: rho = R0 + l cos(beta), tip = (rho cos(alpha),
rho sin(alpha), Z0 + l sin(beta))), one URDF joint per crane joint, named as in ``joint_states``:

    joint           type       parent -> child               axis        position
    slew            revolute   frame_id -> turret            z           alpha, rad
    luff            revolute   turret -> boom                -y at       beta, rad (up from
                                                             (R0, 0, Z0) horizontal)
    telescope       prismatic  boom -> boom_head             x (boom)    l, m (pivot to tip)
    boom_tip_level  revolute   boom_head -> boom_tip         -y, mimic   -beta: the tip frame is
                               (boom_tip_frame_id)           of luff     level, as the node's /tf
    winch           prismatic  boom_tip -> rope_plumb        -z          chi, m (rope length)

``rope_plumb`` is the point the rope's length below the tip, on the plumb line: where the load's
attachment would be with the rope hanging still. The swinging load itself is not part of the
URDF: its pose is on /tf (frame_id -> load_frame_id) and load/pose. The links other than frame_id
and the tip are named after boom_tip_frame_id's prefix (``crane/boom_tip`` gives ``crane/turret``).

Limits come from the actuator parameters ``joints.<name>.min/max/max_velocity``; a slew whose
limits are at least :data:`CONTINUOUS_RAD` either side is a continuous joint. Efforts are not
modelled (the actuators are kinematic): effort="0", which ros2_control reads as no effort limit.
The visuals are boxes and a cylinder in the markers' crane colour: a base column up to the
pivot height, the turret out to the pivot, the boom's base section (the shortest boom) and its
telescopic section, which slides out with the telescope joint.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple
from xml.sax.saxutils import escape, quoteattr

from .. import config
from ..core import JOINT_NAMES
from .frames import Frames
from .markers import CRANE_COLOUR

CONTINUOUS_RAD = 1.0e5
"""A slew with limits at least this far either side of zero is a continuous URDF joint, rad."""
ROBOT_NAME = 'crane'
TOPIC = 'robot_description'
"""Where the node publishes the URDF (std_msgs/String, reliable, transient local; in its namespace)."""

HARDWARE_PLUGIN = 'joint_state_topic_hardware_interface/JointStateTopicSystem'
"""ros2_control's hardware interface for a simulator on topics (Jazzy)."""
TRIGGER_THRESHOLD = -1.0
"""The plugin's trigger_joint_command_threshold: it writes only while the summed |state - command|
exceeds this, so -1 has it write every cycle. Its default (1e-5) stops resending a velocity the
joint already tracks, and the node's dead-man (commands.timeout) would then stop the joint."""
STATE_INTERFACES = ('position', 'velocity', 'effort')
"""What joint_states carries for every joint (effort: the winch's is the tension, the others' 0).
The plugin's read() sets each finite field, and fails on one the block does not declare."""
TOPICS = {'joint_commands': '/joint_commands', 'joint_states': '/joint_states'}
"""The node's joint topics, resolved in the root namespace without remapping."""

URDF_PARAMETERS: frozenset[str] = frozenset(
    {'crane.pivot_radius', 'crane.pivot_height', 'frame_id', 'boom_tip_frame_id', 'rope.length'}
    | {f'crane.initial.{name}' for name in ('slew', 'telescope', 'luff')}
    | {f'joints.{name}.{what}' for name in JOINT_NAMES for what in ('min', 'max', 'max_velocity', 'command_interface')}
)
"""The parameters the URDF is made from: a change of one publishes robot_description again."""


class Links(NamedTuple):
    """The URDF's link names."""

    world: str
    base: str
    turret: str
    boom: str
    boom_head: str
    boom_tip: str
    rope_plumb: str

    @classmethod
    def of(cls, frames: Frames) -> Links:
        """Return the link names: frame_id, the tip's frame and the others under the tip's prefix."""
        prefix = frames.boom_tip.rpartition('/')[0]
        prefix = f'{prefix}/' if prefix else ''
        return cls(frames.world, f'{prefix}base', f'{prefix}turret', f'{prefix}boom', f'{prefix}boom_head',
                   frames.boom_tip, f'{prefix}rope_plumb')


def _f(x: float) -> str:
    return repr(float(x))


def _xyz(v: tuple[float, float, float]) -> str:
    return ' '.join(_f(x) for x in v)


def _box(size: tuple[float, float, float], at: tuple[float, float, float]) -> str:
    return (f'    <visual>\n      <origin xyz="{_xyz(at)}" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{_xyz(size)}"/></geometry>\n'
            f'      <material name="crane"/>\n    </visual>\n')


def _link(name: str, visuals: str = '') -> str:
    if not visuals:
        return f'  <link name={quoteattr(name)}/>\n'
    return f'  <link name={quoteattr(name)}>\n{visuals}  </link>\n'


def _joint(name: str, kind: str, parent: str, child: str, *, xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
           axis: tuple[float, float, float] | None = None, limit: tuple[float, float, float] | None = None,
           velocity: float | None = None, mimic: tuple[str, float] | None = None) -> str:
    out = [f'  <joint name={quoteattr(name)} type="{kind}">',
           f'    <parent link={quoteattr(parent)}/>', f'    <child link={quoteattr(child)}/>',
           f'    <origin xyz="{_xyz(xyz)}" rpy="0 0 0"/>']
    if axis is not None:
        out.append(f'    <axis xyz="{_xyz(axis)}"/>')
    if limit is not None:
        lower, upper, vel = limit
        out.append(f'    <limit lower="{_f(lower)}" upper="{_f(upper)}" effort="0" velocity="{_f(vel)}"/>')
    elif velocity is not None:
        out.append(f'    <limit effort="0" velocity="{_f(velocity)}"/>')
    if mimic is not None:
        out.append(f'    <mimic joint={quoteattr(mimic[0])} multiplier="{_f(mimic[1])}" offset="0"/>')
    out.append('  </joint>')
    return '\n'.join(out) + '\n'


def ros2_control(values: Mapping[str, Any], topics: Mapping[str, str] = TOPICS) -> str:
    """Return the URDF's <ros2_control> block: the four joints on the node's joint topics.

    Each joint has the command interface of ``joints.<name>.command_interface`` and the state
    interfaces of STATE_INTERFACES, its position starting at the node's initial joint position
    (the winch's at rope.length). The plugin writes a JointState naming all four joints, each array
    packed with the commands of the joints that declare it; the node reads it so.

    Args:
        values: Flat parameter values (complete, as config.defaults() fills them).
        topics: The node's resolved 'joint_commands' and 'joint_states' topics.
    """
    initial = {'slew': values['crane.initial.slew'], 'telescope': values['crane.initial.telescope'],
               'luff': values['crane.initial.luff'], 'winch': values['rope.length']}
    out = [f'  <ros2_control name="{ROBOT_NAME}" type="system">', '    <hardware>',
           f'      <plugin>{HARDWARE_PLUGIN}</plugin>',
           f'      <param name="joint_commands_topic">{escape(topics["joint_commands"])}</param>',
           f'      <param name="joint_states_topic">{escape(topics["joint_states"])}</param>',
           f'      <param name="trigger_joint_command_threshold">{_f(TRIGGER_THRESHOLD)}</param>',
           '    </hardware>']
    for name in JOINT_NAMES:
        out += [f'    <joint name="{name}">',
                f'      <command_interface name="{values[f"joints.{name}.command_interface"]}"/>',
                '      <state_interface name="position">',
                f'        <param name="initial_value">{_f(initial[name])}</param>',
                '      </state_interface>',
                *(f'      <state_interface name="{kind}"/>' for kind in STATE_INTERFACES[1:]),
                '    </joint>']
    out.append('  </ros2_control>')
    return '\n'.join(out) + '\n'


def crane_urdf(values: Mapping[str, Any], topics: Mapping[str, str] = TOPICS) -> str:
    """Return the crane's URDF (XML text) for flat parameter values (defaults fill gaps).

    Args:
        values: Flat parameter values.
        topics: The node's resolved joint topics, for the <ros2_control> block (ros2_control()).

    Raises:
        ParameterError: A frame id is invalid (Frames.from_values) or a parameter is (to_sim_params).
    """
    v = {**config.defaults(), **values}
    crane = config.to_sim_params(v).crane
    links = Links.of(Frames.from_values(v))
    slew, telescope, luff, winch = crane.limits
    r0, z0 = crane.pivot_radius, crane.pivot_height
    width = max(0.02 * telescope.max, 0.02)
    section = telescope.max - telescope.min
    r, g, b, a = CRANE_COLOUR
    parts = [
        '<?xml version="1.0"?>\n',
        f'<robot name="{ROBOT_NAME}">\n',
        f'  <material name="crane"><color rgba="{_f(r)} {_f(g)} {_f(b)} {_f(a)}"/></material>\n',
        _link(links.world),
        _link(links.base, _cylinder(1.5 * width, z0)),
        _joint(f'{links.base}_mount', 'fixed', links.world, links.base),
        _link(links.turret, _box((r0, width, width), (0.5 * r0, 0.0, z0)) if r0 > 0.0 else ''),
    ]
    if min(-slew.min, slew.max) >= CONTINUOUS_RAD:
        parts.append(_joint('slew', 'continuous', links.world, links.turret, axis=(0.0, 0.0, 1.0),
                            velocity=slew.max_velocity))
    else:
        parts.append(_joint('slew', 'revolute', links.world, links.turret, axis=(0.0, 0.0, 1.0),
                            limit=(slew.min, slew.max, slew.max_velocity)))
    parts += [
        _link(links.boom, _box((telescope.min, width, width), (0.5 * telescope.min, 0.0, 0.0))),
        _joint('luff', 'revolute', links.turret, links.boom, xyz=(r0, 0.0, z0), axis=(0.0, -1.0, 0.0),
               limit=(luff.min, luff.max, luff.max_velocity)),
        _link(links.boom_head, _box((section, 0.8 * width, 0.8 * width), (-0.5 * section, 0.0, 0.0))
              if section > 0.0 else ''),
        _joint('telescope', 'prismatic', links.boom, links.boom_head, axis=(1.0, 0.0, 0.0),
               limit=(telescope.min, telescope.max, telescope.max_velocity)),
        _link(links.boom_tip),
        _joint('boom_tip_level', 'revolute', links.boom_head, links.boom_tip, axis=(0.0, -1.0, 0.0),
               limit=(-luff.max, -luff.min, luff.max_velocity), mimic=('luff', -1.0)),
        _link(links.rope_plumb),
        _joint('winch', 'prismatic', links.boom_tip, links.rope_plumb, axis=(0.0, 0.0, -1.0),
               limit=(winch.min, winch.max, winch.max_velocity)),
        ros2_control(v, topics),
        '</robot>\n',
    ]
    return ''.join(parts)


def _cylinder(radius: float, height: float) -> str:
    if height <= 0.0:
        return ''
    return (f'    <visual>\n      <origin xyz="0 0 {_f(0.5 * height)}" rpy="0 0 0"/>\n'
            f'      <geometry><cylinder radius="{_f(radius)}" length="{_f(height)}"/></geometry>\n'
            f'      <material name="crane"/>\n    </visual>\n')
