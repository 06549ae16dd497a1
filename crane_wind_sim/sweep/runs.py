"""The runs of a sweep: run index -> grid point, seed and parameter values, the same wherever asked.

Run i is replicate i % runs of grid point i // runs; the grid points enumerate the axes in the order
written, the last varying fastest. Its seed and its draws come from numpy's SeedSequence: run i
uses the child SeedSequence(seed).spawn(...)[i], i.e. SeedSequence(seed, spawn_key=(i,)), whose
first 63 bits are the run's seed (the turbulence's, unless wind.seed is set). The parameter NAME is
drawn from its own stream, SeedSequence(seed, spawn_key=(i, crc32(NAME))), so that adding a
parameter to a spec leaves the draws of the others as they were.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Iterator
from typing import Any, NamedTuple

import numpy as np

from .spec import SWEEP_SPECS, Choice, Distribution, SweepSpec, Values, node_values, point_indices, point_values

__all__ = [
    'RunDef',
    'Values',
    'describe',
    'node_values',
    'point_indices',
    'point_values',
    'run_def',
    'run_defs',
    'run_seed',
    'sweep_values',
]


class RunDef(NamedTuple):
    """One run of a sweep."""

    number: int
    """Its index in the sweep, from 0 (the table's column run)."""
    point: int
    """Grid point."""
    replicate: int
    """Run at its grid point, from 0."""
    seed: int
    values: Values
    """(name, value) of every parameter of the spec, in the spec's order."""


def run_seed(root: int, index: int) -> int:
    """Return the seed of run index: the first 63 bits of SeedSequence(root, spawn_key=(index,))."""
    state = np.random.SeedSequence(root, spawn_key=(index,)).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


def _stream(root: int, index: int, name: str) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(root, spawn_key=(index, zlib.crc32(name.encode()))))


def _draw(form: Choice | Distribution, rng: np.random.Generator) -> Any:
    if isinstance(form, Choice):
        k = int(rng.choice(len(form.values), p=form.weights))
        return form.values[k]
    a, b = form.args
    if form.kind == 'uniform':
        return float(rng.uniform(a, b))
    if form.kind == 'normal':
        return float(rng.normal(a, b))
    return float(b * rng.weibull(a))


def run_def(spec: SweepSpec, index: int) -> RunDef:
    """Return run index of the sweep.

    Raises:
        IndexError: There is no such run.
    """
    if not 0 <= index < spec.total:
        msg = f'run {index} is not in 0..{spec.total - 1}'
        raise IndexError(msg)
    point, replicate = divmod(index, spec.runs)
    fixed = dict(point_values(spec, point))
    values = []
    for name, form in spec.parameters:
        if isinstance(form, (Choice, Distribution)):
            values.append((name, _draw(form, _stream(spec.seed, index, name))))
        else:
            values.append((name, fixed[name]))
    return RunDef(index, point, replicate, run_seed(spec.seed, index), tuple(values))


def run_defs(spec: SweepSpec, indices: Iterator[int] | None = None) -> Iterator[RunDef]:
    """Yield the runs of the sweep (all, in order, by default)."""
    for i in indices if indices is not None else range(spec.total):
        yield run_def(spec, i)


def sweep_values(values: Values) -> dict[str, Any]:
    """Return every sweep-only parameter of a run (SWEEP_PARAMETERS), the defaults filling the gaps."""
    out = {s.name: s.default for s in SWEEP_SPECS.values()}
    for name, value in values:
        if name in SWEEP_SPECS:
            out[name] = value
    return out


def describe(run: RunDef) -> str:
    """Return 'name=value, ...' of a run's parameters and its seed, for messages."""
    parts = [f'{n}={_short(v)}' for n, v in run.values]
    return ', '.join([*parts, f'seed={run.seed}'])


def _short(value: Any) -> str:
    if isinstance(value, float) and math.isfinite(value):
        return f'{value:.6g}'
    return repr(value) if isinstance(value, str) else str(value)
