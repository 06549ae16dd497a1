"""The outrigger outputs: only with stability.enabled, in the bag from both loops, and their CDR bytes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from crane_wind_sim import config
from crane_wind_sim.bag import read_messages
from crane_wind_sim.bag.reader import bag_info
from crane_wind_sim.bag.simulate import SimulateOptions, simulate
from crane_wind_sim.core import Simulation
from crane_wind_sim.messages import cdr
from crane_wind_sim.messages.interface import OUTPUTS, STABILITY_OUTPUTS, TYPESTORE, outputs, resolve, serialize

ON = ('stability.enabled:=true',)


def test_outputs_only_when_enabled() -> None:
    """Without stability.enabled the outputs are OUTPUTS alone; with it, the two more after them."""
    assert outputs(config.resolve()) is OUTPUTS
    values = config.resolve(overrides=ON)
    assert list(outputs(values)) == [*OUTPUTS, *STABILITY_OUTPUTS]


def test_packed_bytes_are_the_messages_serialised() -> None:
    """The packed CDR of the reactions and the margin reads back as the record's numbers and serialises the same."""
    sim = Simulation(config.to_sim_params(config.resolve(overrides=ON)))
    ticks = sim.advance(4)
    rec = ticks.records()
    encoder = cdr.OutputEncoder()
    for key, o in STABILITY_OUTPUTS.items():
        packed = encoder.pack_rows(key, ticks.times_ns(), ticks.rows)
        for k in range(4):
            data = packed[k].tobytes()
            msg = TYPESTORE.deserialize_cdr(data, o.msgtype)
            assert serialize(msg) == data
            if key == 'tipping_margin':
                assert msg.data == rec['tipping_margin'][k]
            else:
                assert msg.data.tolist() == rec['outrigger_reactions'][k].tolist()
                assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == [('pads', 4, 4)]


def test_bag_holds_them_from_both_loops_byte_for_byte(tmp_path: Path) -> None:
    """simulate records the two topics with stability on; the batched bag is the tick-by-tick one."""
    got = []
    for batch in (False, True):
        out = tmp_path / ('batch' if batch else 'tick') / 'bag'
        simulate(SimulateOptions(scenario='paper-crane-cycle', duration_s=3.0, overrides=ON, out=out, batch=batch))
        got.append(next(out.glob('*.mcap')).read_bytes())
    assert got[0] == got[1]
    out = tmp_path / 'batch' / 'bag'
    counts = {t.topic: t.count for t in bag_info(out).topics}
    assert counts[resolve(STABILITY_OUTPUTS['tipping_margin'].name)] == 300
    margins = [m.msg.data for m in read_messages(out, topics={'/crane/tipping_margin': 'std_msgs/msg/Float64'})]
    assert np.all(np.isfinite(margins)) and min(margins) > 1.0
    assert 'stability.enabled: true' in bag_info(out).custom_data['crane_wind_sim.parameters']


def test_bag_without_it_has_no_such_topic(tmp_path: Path) -> None:
    """By default neither topic nor any stability parameter is in the bag."""
    out = tmp_path / 'bag'
    simulate(SimulateOptions(scenario='paper-crane-cycle', duration_s=0.5, out=out))
    info = bag_info(out)
    assert not {resolve(o.name) for o in STABILITY_OUTPUTS.values()} & {t.topic for t in info.topics}
    assert 'stability' not in info.custom_data['crane_wind_sim.parameters']


def test_plots_show_the_outriggers_only_with_them(tmp_path: Path) -> None:
    """plot_bag adds outriggers.png for a bag with the outrigger outputs, and not for one without."""
    from crane_wind_sim.visualisation.plot import plot_bag

    for on, name in ((True, 'on'), (False, 'off')):
        out = tmp_path / name
        simulate(SimulateOptions(scenario='paper-crane-cycle', duration_s=1.0, overrides=ON if on else (), out=out))
        files = [p.name for p in plot_bag(out, tmp_path / f'{name}_plots')]
        assert ('outriggers.png' in files) is on
