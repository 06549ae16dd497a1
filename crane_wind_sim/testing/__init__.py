"""A test kit for controllers against the simulator: helpers and a pytest plugin.

Its rooms: messages (inputs to publish, stamps, buffers of what came), probe (Probe, a node of
the test's own with its own context and executor: publishers, raw listening with receive times,
service calls, graph waits, every wait with a deadline), simulator (SimOptions and CraneSim, the
handle of the simulator under test: a Probe with the simulator beside it), recording (a recorder kept in step with the
kit), plugin (the marker and the fixtures, re-exported here for the ``pytest11`` entry point
``crane_wind_sim.testing``) and waiting (KitError, and wait_for failing a test on time-out).

The plugin (entry point ``pytest11``, so it is active wherever the package is installed) gives:

- ``crane_sim``: a running simulator (:class:`CraneSim`) on an isolated ROS domain, lockstep and
  in-process by default; set it up with ``@pytest.mark.crane_sim(**options)``, the keyword
  arguments of :class:`SimOptions`.
- ``crane_sim_factory``: ``crane_sim_factory(**options)`` starts one; called again, it closes it
  and starts another (e.g. a run without, then one with a controller); closed at the test's end.
- ``crane_sim_domain``: the test's domain id (set as ``ROS_DOMAIN_ID`` for the test and the
  processes it starts, discovery limited to localhost).

A :class:`CraneSim` holds a probe node of its own that publishes inputs, subscribes to the
simulator's outputs and calls its services; it spins only inside the kit's calls (``step``,
``run_for``, ``wait_for``, ...), and so does an in-process simulator node. Lockstep: each ``step``
publishes the inputs that are due (``feed``), waits until the simulator has them, calls
``~/step`` (``steps_per_call`` ticks), and waits until the outputs of the last tick (and the answer
of every controller registered with ``sync_with``) are in. That makes a run deterministic and as
fast as the machine. Sim time (``lockstep=False``): the node runs at ``real_time_factor`` and
publishes ``/clock``; the kit follows ``/clock`` and publishes fed inputs when it passes them.

Isolation: the domain comes from crane_wind_sim.ros.launch.isolated_domain(): an id that no
other user of the kit on the machine holds, from ``CRANE_SIM_DOMAIN_IDS`` (default 1-101).

See ``examples/test_my_controller.py`` and the README's "Testing your controller".
"""

from __future__ import annotations

from ..ros.launch import DOMAIN_IDS_ENV, Launched, isolated_domain
from .messages import Received, bag_inputs, joint_command, stamp_ns, wind_speed, wind_velocity
from .plugin import crane_sim, crane_sim_domain, crane_sim_factory, pytest_configure
from .probe import Probe
from .recording import Recording
from .simulator import DEFAULT_OUTPUTS, CraneSim, SimOptions, crane_simulator, node_command
from .waiting import KitError, wait_for

__all__ = [
    'DEFAULT_OUTPUTS',
    'DOMAIN_IDS_ENV',
    'CraneSim',
    'KitError',
    'Launched',
    'Probe',
    'Received',
    'Recording',
    'SimOptions',
    'bag_inputs',
    'crane_sim',
    'crane_sim_domain',
    'crane_sim_factory',
    'crane_simulator',
    'isolated_domain',
    'joint_command',
    'node_command',
    'pytest_configure',
    'stamp_ns',
    'wait_for',
    'wind_speed',
    'wind_velocity',
]
