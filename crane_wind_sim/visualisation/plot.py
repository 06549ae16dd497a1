"""Figures of a run: the load's path on three planes (the paper's Figs. 15-17) and time series."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import stamps
from ..bag import BagError, read_messages
from ..messages.interface import OUTPUTS, resolve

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
    return files
