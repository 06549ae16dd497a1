"""Compile the core ahead of its first use, so that the node's first start takes a second, not half a minute.

numba compiles the core's functions (crane_wind_sim.core.jit) on their first call and keeps the
machine code on disk beside each module (``__pycache__/*.nbi``, ``*.nbc``), keyed on the source
file's modification time and size. With an empty cache, as after an install, the node's first
tick compiles for 15-30 s; from the cache it loads in about a second. This module calls each
compiled path once, so that everything the node, the offline simulator, validate, the sweeps and
the environments run is in the cache:

    crane-wind-sim precompile           # by hand, e.g. after a pip install

dev/bootstrap runs it after installing, and setup.py's build runs it on the built modules, whose
cache then goes into the install with them (colcon build; a build keeps the files' modification
times). Without numba (or with CRANE_WIND_SIM_NO_JIT=1) there is nothing to compile.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from .core.jit import ENABLED


def _live() -> None:
    """The node's tick and its packed outputs (ros/node.py)."""
    from .core import SimParams, Simulation
    from .messages import cdr, interface

    sim = Simulation(SimParams())
    sim.command_velocity('slew', 0.1)
    sim.set_wind((5.0, 0.0, 0.0))
    row = sim.advance().rows[0]
    sim.step()
    cdr.OutputEncoder().row_packer(list(interface.OUTPUTS)).pack(sim.time_ns, row)


def _blocks() -> None:
    """Blocks of ticks and their rows (simulate, validate, the kit's lockstep)."""
    from .core import SimParams, Simulation
    from .messages import cdr, interface

    sim = Simulation(SimParams())
    sim.command_velocity('slew', 0.1)
    batch = sim.advance(3, snapshots=False)
    rows = sim.fill(batch)
    sim.advance()
    encoder = cdr.OutputEncoder()
    for key in interface.OUTPUTS:
        encoder.pack_rows(key, batch.times_ns(), rows)


def _batch() -> None:
    """Many simulations at once (the vector environment)."""
    from .core import SimParams
    from .core.batch import Batch

    batch = Batch(SimParams(), 2)
    batch.advance(np.zeros((2, 4)), np.zeros((2, 3)))
    batch.observe()


PATHS: tuple[tuple[str, Callable[[], None]], ...] = (
    ('the live tick (crane_sim)', _live),
    ('blocks of ticks (simulate, validate)', _blocks),
    ('batched simulations (envs)', _batch),
)


NOTICE_S = 1.0
"""How long the node's start may take loading the compiled tick before it says it is compiling, s."""
NOTICE = ('compiling the core: the first start after an install does it once '
          '(`crane-wind-sim precompile` does it ahead)')


def tick_cached() -> bool | None:
    """Tell whether numba's cache holds the node's compiled tick for the source as it is now.

    True: the start loads it; False: it compiles (no cache, or one of another source); None: numba's
    cache cannot be read here (its internals differ), so only the time taken can tell.
    """
    if not ENABLED:
        return True
    try:
        from .core.kernel import run

        dispatcher: Any = run
        return bool(dispatcher._cache._cache_file._load_index())  # noqa: SLF001 - numba's own check of the index
    except Exception:  # noqa: BLE001 - any failure to read it: not known
        return None


@contextlib.contextmanager
def noticing(notice: Callable[[str], None], *, after_s: float = NOTICE_S) -> Iterator[Callable[[], float]]:
    """For a block that may compile the core: call notice(NOTICE) if it compiles and is still running after after_s.

    From the cache the node's start takes a fraction of a second (more on a loaded machine); one
    that compiles takes longer, and whoever waits for the node hears why (from a timer thread). A
    start whose tick is in the cache says nothing, however long it takes (tick_cached). Yields a
    function that returns the seconds since the block began, or 0.0 when the tick was cached.
    """
    start = time.perf_counter()
    cached = tick_cached()
    timer = threading.Timer(after_s, notice, args=(NOTICE,)) if not cached else None
    if timer is not None:
        timer.daemon = True
        timer.start()
    try:
        yield lambda: 0.0 if cached else time.perf_counter() - start
    finally:
        if timer is not None:
            timer.cancel()


def warm() -> None:
    """Load the node's compiled tick (compiling it if the cache lacks it)."""
    if ENABLED:
        _live()


def precompile(log: Callable[[str], None] | None = None) -> float:
    """Compile (or load from the cache) every compiled path once; return the wall time, s."""
    start = time.perf_counter()
    if not ENABLED:
        if log is not None:
            log('numba is not installed (or CRANE_WIND_SIM_NO_JIT is set): nothing to compile')
        return 0.0
    for name, run in PATHS:
        t0 = time.perf_counter()
        run()
        if log is not None:
            log(f'{name}: {time.perf_counter() - t0:.1f} s')
    return time.perf_counter() - start


def main() -> int:
    """Precompile, saying what and how long on stderr."""

    def say(text: str) -> None:
        print(f'precompile: {text}', file=sys.stderr, flush=True)

    total = precompile(say)
    say(f'done in {total:.1f} s')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
