"""The two pipelines of ``validate``: a bag re-simulated and compared (validate), two runs compared (compare_runs)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ... import config
from ...errors import BagError
from ...messages.interface import OUTPUTS, resolve
from ...stamps import NS_PER_S
from .comparison import against_run, against_simulation
from .recording import Series, check_frame, open_bag, read, reference_type, run_parameters
from .replay import resimulate
from .report import Report
from .scales import DEFAULT_TOLERANCE_PCT, Judgement, Tolerances
from .time_base import TimeBase, plan

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence



def _nothing_to_compare(bag: Path, namespace: str) -> BagError:
    names = ', '.join(resolve(OUTPUTS[k].name, namespace=namespace) for k in ('pose', 'tension', 'joint_states'))
    return BagError(f'{bag}: nothing to compare: no messages on {names}')


def _duration_ns(bag: Path, series: dict[str, Series], dt_ns: int) -> int:
    ends = [float(np.nanmax(s.time_ns)) for k, s in series.items() if s.time_ns.size and k not in ('wind', 'boom_tip')]
    duration_ns = math.ceil(max(ends) / dt_ns) * dt_ns if ends else 0
    if duration_ns <= 0:
        msg = f'{bag}: the recorded samples end at sim time 0, nothing to simulate'
        raise BagError(msg)
    return duration_ns


def _draw(plots: Path | None, judged: Judgement, title: str) -> list[Path]:
    if plots is None:
        return []
    from .overlay import draw

    return draw(plots, judged.overlays, judged.variation, title=title)


def validate(
    bag: str | Path,
    *,
    params: Sequence[Path] = (),
    overrides: Sequence[str] = (),
    tolerance_pct: float = DEFAULT_TOLERANCE_PCT,
    tolerances: Tolerances | None = None,
    reference: str | None = None,
    time_base: TimeBase | str = TimeBase.AUTO,
    namespace: str = '/',
    plots: Path | None = None,
    align_wind: bool = True,
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Re-simulate a bag from its inputs and compare with its recorded outputs (docs/bags.md).

    Args:
        bag: The bag.
        params: Parameter files applied over the recorded parameters, in order.
        overrides: ``name:=value`` overrides applied last.
        tolerance_pct: Pass limit, percent of each quantity's scale (when tolerances is None).
        tolerances: The pass limits, percentages and absolute ones; None: tolerance_pct alone.
        reference: A topic of measured load poses (PoseStamped, PoseWithCovarianceStamped,
            PointStamped, TransformStamped or Odometry, in the simulation's frame) compared
            instead of ``load/pose``.
        time_base: A TimeBase or its value (``auto``, ``applied``, ``log``, ``receive``, ``bag-start``).
        namespace: The simulator node's namespace in the bag.
        plots: Directory for the overlay PNGs; None draws none.
        align_wind: With the receive time base, move wind inputs to the tick at which the
            recorded load/wind shows them.
        progress: Called with a line before the (possibly long) re-simulation.

    Returns:
        The report.

    Raises:
        BagError: A bad bag, nothing to compare, stamps off the tick grid, a bad reference.
        ParameterError: A bad parameter (recorded or given).
        IntegrationError: The integrator failed.

    """
    bag = Path(bag)
    tol = (tolerances or Tolerances(percent=tolerance_pct)).check()
    info = open_bag(bag)
    ref_type = reference_type(bag, info, reference)
    recorded = read(bag, namespace=namespace, reference=reference, reference_type=ref_type)
    if reference is None and not any(k in recorded.series for k in ('pose', 'tension', 'joints')):
        raise _nothing_to_compare(bag, namespace)
    how, clock = plan(bag, info, recorded, choice=time_base, params=params, overrides=overrides,
                      align_wind=align_wind)
    sim_params = config.to_sim_params(how.values)
    dt_ns = sim_params.integrator.dt_ns
    series = dict(recorded.series)
    if reference is not None:
        ref = series['reference']
        series['reference'] = Series(clock.sample_time(ref.log_ns), ref.log_ns, ref.values)
        for time_ns, frame in recorded.reference_frames:
            check_frame(bag, reference, frame, how.values['frame_id'], time_ns)
    duration_ns = _duration_ns(bag, series, dt_ns)
    count = len(how.inputs) if how.base is not TimeBase.APPLIED else sum(len(v) for v in how.applied.values())
    if progress is not None:
        progress(f're-simulating {duration_ns * 1e-9:.2f} s of {bag} ({count} inputs, time base {how.base.words})')
    run, invalid, changes = resimulate(bag, how, duration_ns=duration_ns)
    pose_topic = resolve(OUTPUTS['pose'].name, namespace=namespace)
    weight = sim_params.load.mass * sim_params.gravity
    judged = against_simulation(bag, run, series, dt_ns=dt_ns, weight=weight, reference=reference,
                                pose_topic=pose_topic, tol=tol)
    return Report(
        bag=bag, time_base=how.base.words, parameters=how.where, rate_hz=NS_PER_S / dt_ns,
        duration_s=duration_ns * 1e-9,
        inputs=count, skipped_inputs=how.skipped + invalid, quantities=judged.quantities,
        variation=judged.variation, tolerance_pct=tol.percent, plots=_draw(plots, judged, bag.name),
        wind_ticks=judged.wind_ticks, aligned=how.aligned, exact_inputs=how.exact,
        why_approximate=how.why_approximate, parameter_changes=changes,
    )


def compare_runs(
    bag: str | Path,
    against: str | Path,
    *,
    params: Sequence[Path] = (),
    overrides: Sequence[str] = (),
    tolerances: Tolerances = Tolerances(),
    namespace: str = '/',
    plots: Path | None = None,
) -> Report:
    """Compare a recorded run with another (its golden bag) on validate's scales.

    The runs are compared at the output stamps they share; the scales are those of the run
    compared with (``against``): its swing about its boom tip (recorded ``crane/boom_tip``, else
    from its recorded joints through the crane's kinematics), its load's weight, its joints'
    ranges. The mass and the crane's geometry come from against's parameters (recorded, or
    ``params`` and ``overrides``).

    Raises:
        BagError: A bad bag, no common stamps, nothing to compare.
        ParameterError: A bad parameter.
    """
    bag, against = Path(bag), Path(against)
    tol = tolerances.check()
    open_bag(bag)
    got = read(bag, namespace=namespace).series
    info = open_bag(against)
    golden = read(against, namespace=namespace)
    values, where = run_parameters(against, info, golden, params, overrides)
    sim_params = config.to_sim_params(values)
    judged, end = against_run(bag, against, got, golden.series, params=sim_params, tol=tol)
    return Report(
        bag=bag, time_base='stamps shared with the run compared with', parameters=where,
        rate_hz=sim_params.integrator.rate_hz, duration_s=end, quantities=judged.quantities,
        variation=judged.variation, tolerance_pct=tol.percent, plots=_draw(plots, judged, bag.name), against=against,
    )
