"""The core's cold compile: numba compiling each path with an empty cache (prints figures; asserts nothing).

    .venv/bin/python benchmarks/compile_bench.py [--package DIR ...] [--rounds 2]

Each package directory given (default: this checkout's crane_wind_sim) is copied without numba's
cache (modification times kept) and `python -m crane_wind_sim.precompile` runs on the copy, which
compiles and times the paths one after the other: the node's live tick first, then blocks of
ticks, then the batched environments. Several directories are timed in turns (one round each
before the next round), so that two versions of the code are measured beside each other.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def compile_times(package: Path) -> dict[str, float]:
    """Return precompile's seconds per path for a copy of package without numba's cache."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / 'crane_wind_sim'
        shutil.copytree(package, copy, ignore=shutil.ignore_patterns('__pycache__'))
        result = subprocess.run([sys.executable, '-m', 'crane_wind_sim.precompile'], cwd=tmp,
                                env={'PYTHONPATH': tmp, 'PATH': '/usr/bin:/bin'}, capture_output=True, text=True,
                                check=True, stdin=subprocess.DEVNULL)
    return {m.group(1): float(m.group(2)) for m in re.finditer(r'precompile: (.+): ([0-9.]+) s', result.stderr)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--package', type=Path, action='append', default=[],
                        help='a crane_wind_sim package directory (repeatable; default: this checkout)')
    parser.add_argument('--rounds', type=int, default=2)
    args = parser.parse_args()
    packages = args.package or [ROOT / 'crane_wind_sim']
    for round_ in range(1, args.rounds + 1):
        for package in packages:
            times = compile_times(package)
            text = ', '.join(f'{k} {v:.1f} s' for k, v in times.items())
            print(f'round {round_}: {package}: {text}')


if __name__ == '__main__':
    main()
