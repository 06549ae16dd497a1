"""The wind_publisher node: a wind source published on the anemometer topics at a fixed rate.

Parameters (read-only):
- `source` (string): a wind spec, e.g. `eog:mean=10,gust=6,start=5,topic=both,rate=20`; the
  format is crane_wind_sim.scenarios.wind_spec.SPEC_HELP (`crane-wind-sim simulate --help` prints it). It
  names the source, the direction, the topics and the rate.
- `frame_id` (string, 'world'): frame of wind/velocity.
- `use_sim_time` (ROS's own): which clock drives the source.

Topics (relative to the namespace, sensor-data QoS as the simulator subscribes: best effort,
depth 5): `wind/speed` (std_msgs/Float64, the horizontal speed) and/or `wind/velocity`
(geometry_msgs/Vector3Stamped, world frame, stamped with the node's clock).

Time: the timer runs on the node's clock. With use_sim_time the source's t is the sim time itself
(the simulator's starts at 0), so the node and `simulate --wind SPEC` give the same wind at the
same sim time; on wall time t is the time since the node started. The messages are the ones
wind_spec makes offline, serialized.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

from ..config import ParamSpec
from ..core import InputError, ParameterError
from ..messages import interface
from ..scenarios.wind_spec import WindSpec, messages, parse_wind_spec
from .executable import Usage, declare, run_node

NODE_NAME = 'wind_publisher'
DEFAULT_SOURCE = 'constant:speed=0'
PARAMETERS = (
    ParamSpec(name='source', kind='string', default=DEFAULT_SOURCE,
              description='Wind spec: KIND[:KEY=VALUE,...] (see wind_spec.SPEC_HELP; crane-wind-sim simulate --help).',
              read_only=True),
    ParamSpec(name='frame_id', kind='string', default='world', description='Frame of wind/velocity.', read_only=True),
)
"""The node's parameters, as it declares them (use_sim_time is ROS's own)."""
KEYS = ('wind_speed', 'wind_velocity')
"""The topics it may publish (interface.INPUTS of the simulator): the spec's topic= picks them."""

_CLASSES: dict[str, Any] = {'wind_speed': Float64, 'wind_velocity': Vector3Stamped}


class WindPublisher(Node):
    """Publish a wind source on wind/speed and/or wind/velocity (see the module doc)."""

    def __init__(self, **kwargs: Any) -> None:
        """Make the node; kwargs go to rclpy's Node (context, parameter_overrides, namespace...).

        Raises:
            ParameterError: The source spec is invalid.
            InputError: The spec's recorded file is missing or malformed.
        """
        super().__init__(NODE_NAME, **kwargs)
        values = declare(self, PARAMETERS)
        self._frame_id = values['frame_id']
        self._spec: WindSpec = parse_wind_spec(str(values['source']))
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self._origin_ns = 0 if self._sim_time else self.get_clock().now().nanoseconds
        qos = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
        self._publishers_by_key = {
            key: self.create_publisher(_CLASSES[key], interface.INPUTS[key].name, qos)
            for key in self._spec.keys()
        }
        self._tick_timer = self.create_timer(1.0 / self._spec.rate_hz, self._tick)
        self.get_logger().info(
            f'publishing {self._spec.text!r} on {", ".join(interface.INPUTS[k].name for k in self._spec.keys())} '
            f'at {self._spec.rate_hz:g} Hz in {"sim" if self._sim_time else "wall"} time'
        )

    @property
    def spec(self) -> WindSpec:
        """Return the source being published."""
        return self._spec

    def source_time_ns(self, clock_ns: int) -> int:
        """Return the source's t (ns) at a time of the node's clock (ns)."""
        return clock_ns - self._origin_ns

    def _tick(self) -> None:
        now = self.get_clock().now().nanoseconds
        t = self.source_time_ns(now)
        for key, msg in messages(self._spec, t, frame_id=self._frame_id, stamp_ns=now):
            self._publishers_by_key[key].publish(interface.serialize(msg))


def usage() -> Usage:
    """Return what wind_publisher --help tells."""
    return Usage(
        NODE_NAME, 'Publishes a wind source (a wind spec) on the anemometer topics at a fixed rate.', PARAMETERS,
        [('out', interface.INPUTS[k].name, interface.INPUTS[k].msgtype) for k in KEYS], 'docs/testing-controllers.md',
    )


def main(args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C or SIGTERM; return the exit code (2 on a bad source or argument)."""
    return run_node(NODE_NAME, WindPublisher, (ParameterError, InputError), args, usage=usage)


if __name__ == '__main__':
    raise SystemExit(main())
