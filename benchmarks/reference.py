"""What the benchmarks share: the paper-crane-cycle inputs, runs of the core, and their reference.

The reference is the same model and inputs with every piece of every tick integrated by scipy's
DOP853 at rtol 1e-12, atol 1e-14.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, TypeVar

import numpy as np
from scipy.integrate import solve_ivp

from crane_wind_sim import config
from crane_wind_sim.bag.simulate import read_inputs
from crane_wind_sim.core import Simulation, Snapshot
from crane_wind_sim.core.stepper import Integrator, StepStats
from crane_wind_sim.scenarios.builtin import SCENARIOS
from crane_wind_sim.scenarios.offline import InputMessage, batches, ticks

T = TypeVar('T')

TOLERANCES: tuple[tuple[float, float], ...] = ((1e-4, 1e-6), (1e-6, 1e-8), (1e-8, 1e-10), (1e-10, 1e-12))
"""The core's (rtol, atol) settings of the work-precision table."""


class Scenario(NamedTuple):
    """A scenario ready to run."""

    values: dict[str, Any]
    """Parameter values (config.resolve)."""
    inputs: list[InputMessage]
    duration_ns: int


class Run(NamedTuple):
    """One run of the core."""

    wall: float
    """Wall time of the loop, s."""
    positions: np.ndarray
    """Centre of mass per tick, (ticks, 3), m."""
    evaluations: int
    """Right-hand-side evaluations."""
    snapshots: list[Snapshot]
    """One per tick if asked for (the reference), else empty."""
    cpu: float = float('nan')
    """CPU time of the loop, s (batched_trajectory; a shared machine moves it less than the wall time)."""


def load_scenario(name: str = 'paper-crane-cycle', *, rate: float, duration: float) -> Scenario:
    """Return a built-in scenario's parameters and input messages at a tick rate, for duration s."""
    scenario = SCENARIOS[name]
    values = config.resolve([scenario.param_path()], [f'rate_hz:={rate!r}'])
    return Scenario(values, read_inputs([scenario.inputs_path()]), round(duration * 1e9))


def scipy_integrator(method: str, rtol: float, atol: float) -> Integrator:
    """Return an integrator of one piece by scipy's solve_ivp with this method and tolerances.

    The core's own tolerances are ignored: the piece is integrated by solve_ivp from scratch (no
    step size carried over between pieces), as a user of scipy would.
    """

    def integrate(f, t0, y0, t1, **_: Any):  # the core's rtol, atol, first_step, max_steps: unused
        sol = solve_ivp(f, (t0, t1), y0, method=method, rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(sol.message)
        return sol.y[:, -1], StepStats(len(sol.t) - 1, 0, sol.nfev, t1 - t0)

    return integrate  # type: ignore[return-value]


dop853 = scipy_integrator('DOP853', 1e-12, 1e-14)
"""The reference: DOP853 at rtol 1e-12, atol 1e-14."""


def trajectory(
    values: dict[str, Any],
    inputs: Sequence[InputMessage],
    duration_ns: int,
    integrator: Integrator | None = None,
    *,
    snapshots: bool = False,
) -> Run:
    """Run the core on the inputs for duration_ns; time the loop.

    The loop reads only the centre of mass from the state each tick (as a controller or a sweep
    would); with snapshots=True it also keeps every tick's snapshot (untimed use: the reference).
    """
    params = config.to_sim_params(values)
    sim = Simulation(params) if integrator is None else Simulation(params, integrator=integrator)
    rows: list[np.ndarray] = []
    kept: list[Snapshot] = []
    evals = 0
    start = time.perf_counter()
    for _ in ticks(sim, inputs, duration_ns=duration_ns, command_interface=values['command_interface']):
        rows.append(sim.state[0:3])
        evals += sim.last_tick.evaluations
        if snapshots:
            kept.append(sim.snapshot())
    return Run(time.perf_counter() - start, np.array(rows), evals, kept)


def batched_trajectory(values: dict[str, Any], inputs: Sequence[InputMessage], duration_ns: int) -> Run:
    """Run the core on the inputs for duration_ns in compiled blocks (offline.batches); time the loop."""
    sim = Simulation(config.to_sim_params(values))
    rows: list[np.ndarray] = []
    evals = 0
    start, cpu = time.perf_counter(), time.process_time()
    for batch in batches(sim, inputs, duration_ns=duration_ns, command_interface=values['command_interface']):
        rows.append(batch.records()['position'])
        evals += batch.evaluations
    return Run(time.perf_counter() - start, np.vstack(rows), evals, [], time.process_time() - cpu)


def reference(scenario: Scenario) -> Run:
    """Return the DOP853 reference run of a scenario."""
    return trajectory(scenario.values, scenario.inputs, scenario.duration_ns, integrator=dop853, snapshots=True)


def max_distance(positions: np.ndarray, ref: np.ndarray) -> float:
    """Return the largest distance between two trajectories of positions, (ticks, 3), m."""
    return float(np.max(np.linalg.norm(positions - ref, axis=1)))


def best_of(repeat: int, fn: Callable[[], T], wall: Callable[[T], float]) -> T:
    """Call fn repeat times; return the result whose wall(result) is the least."""
    results = [fn() for _ in range(repeat)]
    return min(results, key=wall)
