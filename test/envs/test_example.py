"""The controller-design example runs and ranks its controllers as designed."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / 'examples' / 'controller_design.py'


def test_example_prints_returns_of_random_zvd_and_lqr() -> None:
    """The ZVD shaper earns more than a random policy, and the LQR more than ZVD, with less residual swing."""
    done = subprocess.run([sys.executable, str(EXAMPLE), '--episodes', '1'], capture_output=True, text=True,
                          timeout=300, check=True)
    rows = {m[1]: (float(m[2]), float(m[3]))
            for m in re.finditer(r'^\s*(random|zvd|lqr)\s+(\S+)\s+(\S+)$', done.stdout, re.MULTILINE)}
    assert set(rows) == {'random', 'zvd', 'lqr'}, done.stdout
    assert rows['random'][0] < rows['zvd'][0] < rows['lqr'][0] <= 0.0
    assert rows['lqr'][1] < rows['zvd'][1] < rows['random'][1]
