"""The bags shipped in bags/ besides the scenarios' inputs: anemometer records and golden outputs.

``python -m crane_wind_sim.bag.shipped --out bags`` rewrites the golden output bags of both
scenarios; with ``--wind-data TOA5_FILE`` it also rewrites the two anemometer bags from the real
record (see bags/README.md).

Anemometer bags (:func:`anemometer_messages`): ``/wind/velocity`` (geometry_msgs/Vector3Stamped,
frame ``world``) at the record's 20 Hz, offered with sensor-data QoS (best effort, depth 5) as an
anemometer driver offers it. Axes: the sonic head's (Ux, Uy) turned about the vertical so that
the record's mean horizontal wind points along +X (the streamwise frame of eddy-covariance
practice, and the paper's wind direction); Z is the measured vertical Uz, not tilt-corrected;
the head's compass orientation is not in the record, so X is not a compass direction. Times
(log and header stamp) run from 0 at the first sample, so the bag is sim-time input for
``simulate --inputs`` and plays with its own timing. Samples the instrument flagged bad are left
out. The crane-gust variant is the same record with every component multiplied by one factor,
so that its peak horizontal speed is :data:`CRANE_GUST_PEAK` m/s.

Golden bags (:func:`write_golden`): what ``simulate --scenario NAME`` writes, reduced to the
inputs and the outputs that ``validate`` and ``plot`` use, MCAP with zstd chunks.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import stamps
from ..messages.interface import INPUTS, OUTPUTS, resolve
from ..messages.typestore import jazzy_typestore
from ..scenarios.wind_data import read_toa5
from .keys import SOURCE_KEY
from .qos import dump_qos, qos_profile
from .reader import bag_info, read_raw
from .writer import BagWriter

if TYPE_CHECKING:
    from ..scenarios.wind_data import WindRecord

ANEMOMETER_BAG = 'anemometer_2012_06_07'
CRANE_GUSTS_BAG = 'anemometer_2012_06_07_crane_gusts'
CRANE_GUST_PEAK = 18.0
"""Peak horizontal speed of the crane-gust variant, m/s: the paper's highest gust."""
GOLDEN_BAGS = {
    'paper-wind-tunnel': 'paper_wind_tunnel_golden',
    'paper-crane-cycle': 'paper_crane_cycle_golden',
}
GOLDEN_OUTPUTS = ('pose', 'bryant_angles', 'tension', 'joint_states', 'wind')
"""Output topics kept in golden bags (validate compares pose, tension, joint_states)."""
FRAME_ID = 'world'


def streamwise_angle(record: WindRecord) -> float:
    """Return the angle (rad, about +Z) that turns the record's mean horizontal wind onto +X."""
    good = record.velocity[record.good]
    return -math.atan2(float(good[:, 1].mean()), float(good[:, 0].mean()))


def anemometer_messages(record: WindRecord, *, scale: float = 1.0) -> list[tuple[int, Any]]:
    """Return (time ns, Vector3Stamped) of the good samples, in the streamwise world frame.

    Args:
        record: The anemometer record.
        scale: Factor applied to every component.

    Returns:
        The messages in time order, stamped with their time from the first sample.

    """
    types = jazzy_typestore().types
    angle = streamwise_angle(record)
    c, s = math.cos(angle), math.sin(angle)
    out = []
    for t, (ux, uy, uz), good in zip(record.time, record.velocity, record.good, strict=True):
        if not good:
            continue
        ns = stamps.from_seconds(float(t))
        stamp = stamps.stamp(ns, types['builtin_interfaces/msg/Time'])
        vector = types['geometry_msgs/msg/Vector3'](
            x=scale * (c * ux - s * uy), y=scale * (s * ux + c * uy), z=scale * float(uz),
        )
        header = types['std_msgs/msg/Header'](stamp=stamp, frame_id=FRAME_ID)
        out.append((ns, types['geometry_msgs/msg/Vector3Stamped'](header=header, vector=vector)))
    return out


def crane_gust_scale(record: WindRecord) -> float:
    """Return the factor that makes the record's peak horizontal speed CRANE_GUST_PEAK."""
    return CRANE_GUST_PEAK / float(record.horizontal_speed[record.good].max())


def write_anemometer(path: Path, toa5: Path, *, crane_gusts: bool = False) -> float:
    """Write an anemometer bag from a TOA5 record; return the scale applied (1 for the real one)."""
    record = read_toa5(toa5)
    scale = crane_gust_scale(record) if crane_gusts else 1.0
    topic = resolve(INPUTS['wind_velocity'].name)
    angle = streamwise_angle(record)
    custom = {
        SOURCE_KEY: 'anemometer record',
        'crane_wind_sim.wind_source': (
            f'{toa5.name}: Campbell CSAT3 at 20 Hz, 7.11 m above a field, from'
            f' {record.start.isoformat(sep=" ")} local time (CC0 1.0, usda-ars-ussl/fluxpart)'
        ),
        'crane_wind_sim.wind_axes': (
            f'sonic head (Ux, Uy) turned by {math.degrees(angle):.3f} deg about +Z so that the'
            ' mean horizontal wind is +X; Z = Uz (vertical); X is not a compass direction'
        ),
        'crane_wind_sim.wind_scale': f'{scale:.6f}',
    }
    if crane_gusts:
        custom['crane_wind_sim.wind_scale_note'] = (
            f'scaled to crane-scale gusts: every component x {scale:.4f}, peak horizontal speed'
            f' {CRANE_GUST_PEAK:g} m/s; not a measurement at this speed'
        )
    with BagWriter(path, custom_data=custom, overwrite=True, compress=True) as writer:
        writer.add_topic(topic, INPUTS['wind_velocity'].msgtype,
                         qos=qos_profile(reliability='best_effort', depth=5))
        for ns, msg in anemometer_messages(record, scale=scale):
            writer.write(topic, ns, msg)
    return scale


def write_golden(path: Path, scenario: str) -> None:
    """Write a scenario's golden bag: simulate's output, reduced to GOLDEN_OUTPUTS and inputs."""
    from .simulate import SimulateOptions, simulate  # what the command runs makes the golden bags

    keep = {resolve(t.name) for t in INPUTS.values()}
    keep |= {resolve(OUTPUTS[k].name) for k in GOLDEN_OUTPUTS}
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        full = Path(tmp) / 'full'
        simulate(SimulateOptions(scenario=scenario, out=full))
        info = bag_info(full)
        topics = [t for t in info.topics if t.topic in keep and t.count]
        with BagWriter(path, custom_data=info.custom_data, overwrite=True, compress=True) as writer:
            for t in topics:
                writer.add_topic(t.topic, t.msgtype, qos=dump_qos(t.qos) if t.qos else None)
            for m in read_raw(full, topics={t.topic: t.msgtype for t in topics}):
                writer.write_raw(m.topic, m.time_ns, m.data)


def main(argv: list[str] | None = None) -> int:
    """Rewrite the golden bags, and with --wind-data the anemometer bags."""
    parser = argparse.ArgumentParser(prog='python -m crane_wind_sim.bag.shipped', description=main.__doc__)
    parser.add_argument('--wind-data', type=Path, default=None, metavar='TOA5',
                        help='the TOA5 anemometer record (rewrites the anemometer bags)')
    parser.add_argument('--out', type=Path, default=Path('bags'), help='directory of the bags (default: bags)')
    args = parser.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    if args.wind_data is not None:
        write_anemometer(out / ANEMOMETER_BAG, args.wind_data)
        scale = write_anemometer(out / CRANE_GUSTS_BAG, args.wind_data, crane_gusts=True)
        print(f'wrote {out / ANEMOMETER_BAG} and {out / CRANE_GUSTS_BAG} (scale {scale:.4f})')
    for scenario, name in GOLDEN_BAGS.items():
        write_golden(out / name, scenario)
        print(f'wrote {out / name}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())

