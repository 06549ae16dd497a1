"""Rewrite the built-in scenarios' input bags from their definitions in crane_wind_sim.scenarios.builtin.

python -m crane_wind_sim.bag.scenario_inputs --wind-data TOA5 --out bags
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..messages.interface import INPUTS
from ..scenarios.builtin import (
    CRANE_WIND_START_S,
    SCENARIOS,
    crane_cycle_commands,
    crane_cycle_wind,
    topic_name,
    wind_tunnel_inputs,
)
from ..scenarios.offline import InputMessage
from .writer import BagWriter


def write_inputs(path: Path, messages: list[InputMessage], custom: dict[str, str]) -> None:
    """Write messages (of the input topics) to an MCAP bag at path, replacing it, with custom metadata."""
    with BagWriter(path, storage='mcap', custom_data=custom, overwrite=True) as writer:
        keys = sorted({m.key for m in messages})
        for key in keys:
            writer.add_topic(topic_name(key), INPUTS[key].msgtype)
        for m in sorted(messages, key=lambda m: m.time_ns):
            writer.write(topic_name(m.key), m.time_ns, m.msg)


def main(argv: list[str] | None = None) -> int:
    """Rewrite the scenarios' input bags."""
    parser = argparse.ArgumentParser(prog='python -m crane_wind_sim.bag.scenario_inputs', description=main.__doc__)
    parser.add_argument('--wind-data', required=True, help='the TOA5 anemometer record')
    parser.add_argument('--out', default='bags', help='directory of the bags (default: bags)')
    args = parser.parse_args(argv)
    out = Path(args.out)
    tunnel = SCENARIOS['paper-wind-tunnel']
    write_inputs(out / tunnel.inputs_bag, wind_tunnel_inputs(tunnel.duration),
                  {'crane_wind_sim.scenario': tunnel.name})
    cycle = SCENARIOS['paper-crane-cycle']
    wind, scale = crane_cycle_wind(args.wind_data, cycle.duration)
    write_inputs(
        out / cycle.inputs_bag, wind + crane_cycle_commands(cycle.duration),
        {'crane_wind_sim.scenario': cycle.name, 'crane_wind_sim.wind_scale': f'{scale:.6f}',
         'crane_wind_sim.wind_source': f'{Path(args.wind_data).name} from t = {CRANE_WIND_START_S} s'},
    )
    print(f'wrote {out / tunnel.inputs_bag} and {out / cycle.inputs_bag} (wind scale {scale:.4f})')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
