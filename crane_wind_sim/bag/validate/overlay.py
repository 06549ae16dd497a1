"""Overlay figures of a validation: re-simulated against recorded, and the Fig. 10 variation."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core import JOINT_NAMES

if TYPE_CHECKING:
    from .scales import Variation

_DPI = 110


def _overlay(plt: Any, path: Path, t: np.ndarray, sim: np.ndarray, rec: np.ndarray, *,
             labels: list[str], unit: str, scale: float = 1.0, title: str) -> Path:
    sim = sim.reshape(len(t), -1)
    rec = rec.reshape(len(t), -1)
    fig, axes = plt.subplots(len(labels), 1, figsize=(9, 2.2 * len(labels) + 0.8), sharex=True,
                             squeeze=False)
    for i, (ax, label) in enumerate(zip(axes[:, 0], labels, strict=True)):
        ax.plot(t, rec[:, i] * scale, lw=1.6, color='0.6', label='recorded')
        ax.plot(t, sim[:, i] * scale, lw=0.9, color='C0', ls='--', label='re-simulated')
        ax.set_ylabel(f'{label} [{unit}]')
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc='best', fontsize='small')
    axes[-1, 0].set_xlabel('sim time [s]')
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path


def draw(out: Path, overlays: dict[str, Any], variation: Variation | None, *, title: str) -> list[Path]:
    """Write the PNGs of a validation into out; return their paths.

    Args:
        out: Directory (created).
        overlays: ``position``, ``orientation``, ``tension``, ``joints``: (time s, simulated,
            recorded) as validate builds them.
        variation: The percentage variation of X, or None.
        title: Figure title (the bag's name).

    Returns:
        The files written.

    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    files = []
    if 'position' in overlays:
        t, sim, rec = overlays['position']
        files.append(_overlay(plt, out / 'position.png', t, sim, rec, labels=['X', 'Y', 'Z'],
                              unit='m', title=f'{title}: load centre of mass'))
    if 'orientation' in overlays:
        t, sim, rec = overlays['orientation']
        files.append(_overlay(plt, out / 'bryant_angles.png', t, sim, rec,
                              labels=['Psi', 'theta', 'Phi'], unit='deg', scale=180.0 / np.pi,
                              title=f'{title}: Bryant angles'))
    if 'tension' in overlays:
        t, sim, rec = overlays['tension']
        files.append(_overlay(plt, out / 'tension.png', t, sim, rec, labels=['|T|'], unit='N',
                              title=f'{title}: rope tension'))
    if 'joints' in overlays:
        t, sim, rec = overlays['joints']
        files.append(_overlay(plt, out / 'joints.png', t, sim, rec, labels=list(JOINT_NAMES),
                              unit='m | rad', title=f'{title}: joint positions'))
    if variation is not None:
        fig, ax = plt.subplots(figsize=(9, 3.5))
        ax.plot(variation.time_s, variation.percent, '.', ms=2.0)
        ax.axhline(0.0, color='0.5', lw=0.8)
        ax.set_xlabel('sim time [s]')
        ax.set_ylabel('100 (X_sim - X_rec) / X_rec [%]')
        ax.set_title(f'{title}: percentage variation of X (Fig. 10)')
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        path = out / 'fig10_x_variation.png'
        fig.savefig(path, dpi=_DPI)
        plt.close(fig)
        files.append(path)
    return files
