"""Figures of a run: the load's path on three planes (the paper's Figs. 15-17) and time series."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .. import stamps
from ..bag import BagError, read_messages
from ..messages.interface import OUTPUTS, STABILITY_OUTPUTS, resolve

_NEEDED = ('pose', 'bryant_angles', 'joint_states', 'wind')


def _series(bag: Path) -> dict[str, np.ndarray]:
    topics = {resolve(OUTPUTS[k].name): OUTPUTS[k].msgtype for k in _NEEDED}
    rows: dict[str, list] = {k: [] for k in _NEEDED}
    keys = {resolve(OUTPUTS[k].name): k for k in _NEEDED}
    for m in read_messages(bag, topics=topics):
        key = keys[m.topic]
        msg = m.msg
        # The header stamp is the sim time; a bag recorded from the live node logs receive times.
        stamp = msg.header.stamp
        t = stamps.stamp_ns(stamp)
        if key == 'pose':
            p = msg.pose.position
            rows[key].append((t, p.x, p.y, p.z))
        elif key == 'joint_states':
            effort = list(msg.effort)
            rows[key].append((t, effort[3] if len(effort) > 3 else np.nan))
        else:
            v = msg.vector
            rows[key].append((t, v.x, v.y, v.z))
    missing = [resolve(OUTPUTS[k].name) for k in ('pose',) if not rows[k]]
    if missing:
        msg = f'{bag}: no messages on {", ".join(missing)}: nothing to plot'
        raise BagError(msg)
    out = {}
    for k, r in rows.items():
        arr = np.array(r, dtype=float) if r else np.zeros((0, 4))
        if arr.size:
            arr[:, 0] *= 1e-9
        out[k] = arr
    return out


def plot_bag(bag: str | Path, out_dir: str | Path) -> list[Path]:
    """Write PNGs of a bag's load path and time series; return their paths.

    Raises:
        BagError: The bag cannot be read or has no load pose.
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    bag = Path(bag)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s = _series(bag)
    pose = s['pose']
    files = []
    for name, (i, j) in {'xy': (1, 2), 'xz': (1, 3), 'yz': (2, 3)}.items():
        fig, ax = plt.subplots(figsize=(5, 5))
        ax.plot(pose[:, i], pose[:, j], lw=1.0)
        ax.plot(pose[0, i], pose[0, j], 'o', label='start')
        ax.plot(pose[-1, i], pose[-1, j], 's', label='end')
        ax.set_xlabel(f'{name[0].upper()} [m]')
        ax.set_ylabel(f'{name[1].upper()} [m]')
        ax.set_title(f'Load centre of mass, {name[0].upper()}{name[1].upper()} plane')
        ax.set_aspect('equal', adjustable='datalim')
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize='small')
        path = out / f'path_{name}.png'
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)

    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for i, lab in enumerate('XYZ', start=1):
        axes[0].plot(pose[:, 0], pose[:, i], label=lab)
    axes[0].set_ylabel('position [m]')
    b = s['bryant_angles']
    if b.size:
        for i, lab in enumerate(('Psi', 'theta', 'Phi'), start=1):
            axes[1].plot(b[:, 0], np.degrees(b[:, i]), label=lab)
    axes[1].set_ylabel('Bryant angles [deg]')
    joints = s['joint_states']
    if joints.size:
        axes[2].plot(joints[:, 0], joints[:, 1] * 1e-3, label='T')
    axes[2].set_ylabel('rope tension [kN]')
    w = s['wind']
    if w.size:
        axes[3].plot(w[:, 0], np.linalg.norm(w[:, 1:4], axis=1), label='|W| at load')
        for lim, style in ((10.0, ':'), (17.0, '--'), (20.0, '-.')):
            axes[3].axhline(lim, color='grey', ls=style, lw=0.8)
    axes[3].set_ylabel('wind [m/s]')
    axes[3].set_xlabel('sim time [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc='upper right', fontsize='small')
    fig.suptitle(bag.name)
    fig.tight_layout()
    path = out / 'time_series.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    files.append(path)
    files += _plot_outriggers(bag, out, plt)
    return files


def _outrigger_series(bag: Path) -> tuple[np.ndarray, np.ndarray]:
    """Return (t, 4 reactions) and (t, margin) rows of a bag's outrigger outputs (empty without them).

    The arrays carry no stamp: the times are the bag's log times, which simulate sets to the sim time.
    """
    topics = {resolve(o.name): o.msgtype for o in STABILITY_OUTPUTS.values()}
    reactions, margins = [], []
    for m in read_messages(bag, topics=topics):
        if m.msgtype.endswith('Float64MultiArray'):
            reactions.append((m.time_ns * 1e-9, *list(m.msg.data)))
        else:
            margins.append((m.time_ns * 1e-9, m.msg.data))
    return (np.array(reactions, dtype=float).reshape(-1, 5), np.array(margins, dtype=float).reshape(-1, 2))


def _margin_limit(bag: Path) -> float:
    """Return the run's stability.margin_limit from the bag's parameters (the default if not recorded)."""
    import yaml

    from .. import config
    from ..bag.keys import PARAMS_KEY
    from ..bag.reader import bag_info

    text = bag_info(bag).custom_data.get(PARAMS_KEY)
    values = yaml.safe_load(text) if text else None
    params: dict[str, Any] = {}
    if isinstance(values, dict) and values:
        params = dict(next(iter(values.values())).get('ros__parameters', {}))
    return float(params.get('stability.margin_limit', config.SPECS['stability.margin_limit'].default))


def _plot_outriggers(bag: Path, out: Path, plt: Any) -> list[Path]:
    """Write outriggers.png (the pads' reactions and the tipping margin) if the bag has them."""
    reactions, margins = _outrigger_series(bag)
    if not reactions.size and not margins.size:
        return []
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i in range(4):
        if reactions.size:
            axes[0].plot(reactions[:, 0], reactions[:, 1 + i] * 1e-3, label=f'pad {i}')
    axes[0].set_ylabel('pad reaction [kN]')
    if margins.size:
        axes[1].plot(margins[:, 0], margins[:, 1], label='tipping margin')
    axes[1].axhline(1.0, color='red', ls='--', lw=0.8, label='tipping (1)')
    axes[1].axhline(_margin_limit(bag), color='grey', ls=':', lw=0.8, label='limit')
    axes[1].set_ylabel('stabilising / overturning')
    axes[1].set_xlabel('sim time [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc='upper right', fontsize='small')
    fig.suptitle(f'{bag.name}: outriggers')
    fig.tight_layout()
    path = out / 'outriggers.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]
