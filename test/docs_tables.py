"""The tables of docs/ that repeat the code, made from the code.

``python -m test.docs_tables`` rewrites them in place (between ``<!-- table: NAME -->`` and
``<!-- end table -->``); test/test_docs.py fails while a doc differs from what this makes.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from crane_wind_sim import config
from crane_wind_sim.messages import interface, markers
from test import layers

ROOT = Path(__file__).resolve().parents[1]
QOS = {
    'sensor': 'best effort, keep last 5',
    'command': 'reliable, keep last 10',
    'output': 'reliable, keep last 10',
    'applied': f'reliable, transient local, keep last {interface.APPLIED_DEPTH}',
}


def _short(msgtype: str) -> str:
    return msgtype.replace('/msg/', '/')


def topics_table() -> str:
    """Return the node's topics as a markdown table."""
    rows = ['| direction | topic | type | QoS | meaning |', '|---|---|---|---|---|']
    groups = (('in', interface.INPUTS.values()),
              ('out', [*interface.OUTPUTS.values(), markers.TOPIC, *interface.STABILITY_OUTPUTS.values(),
                       *interface.HOOK_OUTPUTS.values()]),
              ('applied', interface.APPLIED.values()))
    for direction, topics in groups:
        for t in topics:
            rows.append(f'| {direction} | `{t.name}` | {_short(t.msgtype)} | {QOS[t.qos]} | {t.meaning} |')
    return '\n'.join(rows)


def _value(value: object) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list):
        return '[' + ', '.join(_value(v) for v in value) + ']'
    return f'{value!r}' if isinstance(value, str) else f'{value:g}' if isinstance(value, float) else str(value)


def _range(s: config.ParamSpec) -> str:
    """Return what a parameter takes: its choices, or its range ('(' where the simulator refuses the bound)."""
    if s.choices:
        return 'one of ' + ', '.join(s.choices)
    low = None if s.low is None else _value(float(s.low))
    high = None if s.high is None else _value(float(s.high))
    if low is not None and high is not None:
        text = f'{"(" if s.low_open else "["}{low}, {high}]'
    elif low is not None:
        text = f'{">" if s.low_open else ">="} {low}'
    elif high is not None:
        text = f'<= {high}'
    else:
        return ''
    if s.smallest is not None:
        text += f', {"" if s.low_open else "0 or "}at least {_value(s.smallest)}'
    return text


def parameters_table() -> str:
    """Return the node's parameters as a markdown table, from the schema (config.PARAMETERS)."""
    rows = ['| parameter | type | unit | default | range | runtime | description |', '|---|---|---|---|---|---|---|']
    defaults = config.defaults()
    for s in config.PARAMETERS:
        kind = s.kind if s.length is None else f'{s.kind}[{s.length}]'
        rows.append(f'| `{s.name}` | {kind} | {s.unit} | `{_value(defaults[s.name])}` | {_range(s)} |'
                    f' {"no" if s.read_only else "yes"} | {s.description.replace("|", "/")} |')
    return '\n'.join(rows)


TABLES = {'topics': ('docs/interface.md', topics_table), 'parameters': ('docs/interface.md', parameters_table),
          'layers': ('docs/layers.md', layers.markdown)}


def region(name: str) -> re.Pattern[str]:
    """Return the pattern of a generated table's region in its doc."""
    return re.compile(rf'(<!-- table: {name} -->\n)(.*?)\n?(<!-- end table -->)', re.DOTALL)


def current(name: str) -> str | None:
    """Return the table as its doc has it, None if the doc has no such region."""
    doc, _ = TABLES[name]
    m = region(name).search((ROOT / doc).read_text(encoding='utf-8'))
    return None if m is None else m.group(2)


def write() -> None:
    """Rewrite every generated table in its doc."""
    for name, (doc, make) in TABLES.items():
        path = ROOT / doc
        text = path.read_text(encoding='utf-8')
        new, n = region(name).subn(lambda m, t=make(): m.group(1) + t + '\n' + m.group(3), text)
        if n != 1:
            sys.exit(f'{doc}: no region <!-- table: {name} --> ... <!-- end table -->')
        path.write_text(new, encoding='utf-8')


if __name__ == '__main__':
    write()
