"""The package's architecture as one table: its layers and what stands in each (test_layers.py, docs/layers.md).

Each entry is a directory of crane_wind_sim/ (a subpackage) or one of the few modules at its top.
A module imports its own layer or lower ones; test_layers.py holds every import to this table, and
docs/layers.md shows it (python -m test.docs_tables writes its table from here).
"""

from __future__ import annotations

from typing import NamedTuple


class Layer(NamedTuple):
    """One layer: its number, name and its groups (a subpackage or a top-level module) with what each is."""

    number: int
    name: str
    groups: dict[str, str]


TABLE: tuple[Layer, ...] = (
    Layer(4, 'top', {
        'app/': 'the crane-wind-sim command (one module per subcommand) and the demo',
        'visualisation/': 'plots of a bag, the animation, the live Foxglove view',
        'testing/': "the test kit users' controller tests run on (fixtures, the simulator, messages)",
        '__main__': '`python -m crane_wind_sim`',
    }),
    Layer(3, 'services', {
        'bag/': 'recording, playing, simulating into and validating bags (rosbags)',
        'ros/': 'the node and the other executables',
        'sweep/': 'many runs over grids and distributions, locally or on Dask',
        'design/': 'the linear model, the Gymnasium environments, the FMU',
    }),
    Layer(2, 'models', {
        'config': 'the parameters as ROS sees them (files, overrides, the dump), from the schema',
        'messages/': 'topics and types, CDR bytes, TF frames, markers, the URDF, the typestore',
        'scenarios/': 'the built-in scenarios, wind sources and records, the offline loop over known inputs',
        'precompile': "the core's machine code ahead of its first use",
    }),
    Layer(1, 'physics', {
        'core/': 'the crane, the rope, the load and the wind: the kernel, its inputs, its records, the schema',
        'control/': 'the controllers: the cycle, input shaping, trajectories, the joystick',
    }),
    Layer(0, 'base', {
        'errors': 'the error root',
        'stamps': 'sim time: integer ns <-> ROS stamps and seconds',
        'resources': "the package's shared files",
        'package': "the version and the environment's id",
        'process': 'children that die with their parent, the stop signals',
    }),
)
"""The layers, top first."""

LAYERS: dict[str, int] = {'': 5, **{g.rstrip('/'): layer.number for layer in TABLE for g in layer.groups}}
"""Layer of each group ('' is the package's own __init__, the front door above them all)."""
ONLY: dict[str, set[str]] = {
    'core': {'', 'errors', 'stamps', 'core'},  # no package code but the error root and the time module
    'control': {'', 'errors', 'stamps', 'control', 'core'},
}
"""Groups that may import only these groups, whatever their layer allows."""
SIBLINGS = {'bag', 'ros', 'sweep'}
"""Subpackages of one layer that do not import each other."""


def markdown() -> str:
    """Return the layers as docs/layers.md's table."""
    rows = ['| layer | groups | may import |', '|---|---|---|']
    for layer in TABLE:
        groups = '; '.join(f'`{g}` {what}' for g, what in layer.groups.items())
        below = ('nothing of the package' if layer.number == 0 else 'layer 0 and its own' if layer.number == 1
                 else f'layers 0-{layer.number - 1} and its own')
        limits = [f'`{g}/`: only {", ".join(f"`{x}`" for x in sorted(ONLY[g]) if x and x != g)} and itself'
                  for g in ONLY if f'{g}/' in layer.groups]
        sib = [f'{", ".join(f"`{s}/`" for s in sorted(SIBLINGS))} do not import each other']
        extra = limits + (sib if {g.rstrip('/') for g in layer.groups} >= SIBLINGS else [])
        rows.append(f'| {layer.number} {layer.name} | {groups} | {"; ".join([below, *extra])} |')
    return '\n'.join(rows)
