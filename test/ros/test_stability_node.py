"""The node with stability.enabled: the two outputs' publishers and the outriggers' status (in-process)."""

from __future__ import annotations

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from crane_wind_sim.ros.diagnostics import Level
from crane_wind_sim.ros.node import CraneSimNode


def _outriggers(ctx: Context, **params: object) -> tuple[bool, list]:
    node = CraneSimNode(context=ctx, parameter_overrides=[Parameter('lockstep', value=True),
                                                          *(Parameter(k, value=v) for k, v in params.items())])
    try:
        with node._lock:
            for _ in range(3):
                node._tick()
        statuses = [s for s in node.diagnostic_statuses() if s.name.endswith(': outriggers')]
        return 'tipping_margin' in node._publishers_by_key, statuses
    finally:
        node.destroy_node()


def test_node_reports_the_outriggers_only_when_enabled() -> None:
    """OK for the paper's load, ERROR for one that tips the crane, and neither status nor topics when off."""
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        published, (ok,) = _outriggers(ctx, **{'stability.enabled': True})
        assert published and ok.level == Level.OK
        _, (tipping,) = _outriggers(ctx, **{'stability.enabled': True, 'load.mass': 9000.0})
        assert tipping.level == Level.ERROR and 'under the limit' in tipping.message
        published, none = _outriggers(ctx)
        assert not published and none == []
    finally:
        rclpy.shutdown(context=ctx)
