"""The outcome of a validation and the text ``validate`` prints of it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .scales import EXACT_LIMITS, FIG10_FLOOR

if TYPE_CHECKING:
    from pathlib import Path

    from .scales import Quantity, Variation


@dataclass(frozen=True, kw_only=True)
class Report:
    """The outcome of a validation (validate) or of a comparison of two runs (compare_runs)."""

    bag: Path
    time_base: str
    """The time base, as the report names it ('bag start'); compare_runs: how the samples were paired."""
    parameters: str
    """Where the parameters came from, in words."""
    rate_hz: float
    duration_s: float
    inputs: int = 0
    skipped_inputs: int = 0
    """Inputs after the last output (receive time base) or invalid (skipped, as the node does)."""
    quantities: list[Quantity]
    variation: Variation | None
    tolerance_pct: float
    plots: list[Path] = field(default_factory=list)
    wind_ticks: tuple[int, int] | None = None
    """(ticks whose re-simulated wind at the load differs from the recorded load/wind, ticks
    compared): how well the inputs were placed in time; None without load/wind."""
    aligned: int = 0
    """Wind inputs moved to the tick at which the recorded load/wind shows them."""
    exact_inputs: bool = False
    """The inputs were replayed exactly as the run took them (applied topics, or a simulate bag)."""
    why_approximate: str = ''
    """Why an approximate time base was taken, if a reason is known."""
    parameter_changes: int = 0
    """Runtime parameter changes replayed at their ticks."""
    against: Path | None = None
    """compare_runs: the run compared with (the golden bag)."""

    @property
    def passed(self) -> bool:
        """Tell whether every quantity is within its limit."""
        return all(q.passed for q in self.quantities)

    @property
    def reproduced(self) -> bool:
        """Tell whether an exact replay gave the recorded run (every error within EXACT_LIMITS)."""
        return self.exact_inputs and bool(self.quantities) and all(
            q.max <= EXACT_LIMITS[q.kind] for q in self.quantities
        )


def format_report(report: Report) -> str:
    """Return the report as the text ``validate`` prints."""
    if report.against is not None:
        head = (f'validate {report.bag} against {report.against}: {report.duration_s:.2f} s compared'
                f' at the stamps both recorded; parameters of {report.against.name}: {report.parameters}')
    else:
        kind = 'exact replay' if report.exact_inputs else 'approximate'
        head = (
            f'validate {report.bag}: re-simulated {report.duration_s:.2f} s at {report.rate_hz:g} Hz'
            f' from {report.inputs} inputs (time base: {report.time_base}, {kind}'
            + (f'; {report.skipped_inputs} inputs skipped' if report.skipped_inputs else '')
            + (f'; {report.aligned} wind inputs moved to their load/wind tick' if report.aligned else '')
            + (f'; {report.parameter_changes} parameter change(s) replayed' if report.parameter_changes else '')
            + f'); parameters: {report.parameters}'
        )
    lines = [
        head,
        (f'{"quantity":<16}{"unit":<6}{"samples":>8}{"RMS error":>13}{"max error":>13}'
         f'{"max/scale":>12}  scale; limit'),
    ]
    for q in report.quantities:
        mark = '' if q.passed else '  FAIL'
        lines.append(
            f'{q.name:<16}{q.unit:<6}{q.samples:>8}{q.rms:>13.4g}{q.max:>13.4g}'
            f'{q.percent:>11.4g}%  {q.scale:.4g} {q.unit}: {q.scale_is}; limit {q.limit:.4g} {q.unit}'
            f' ({q.limit_is}){mark}'
        )
    if (v := report.variation) is not None:
        lines.append(
            f'Fig. 10, dX = 100 (X_sim - X_rec) / X_rec: max |dX| {v.max_abs:.4g} %, RMS'
            f' {v.rms:.4g} % over {v.percent.size} samples ({v.left_out} left out where'
            f' |X_rec| < {100 * FIG10_FLOOR:g} % of its peak)'
        )
    if report.wind_ticks is not None:
        differ, total = report.wind_ticks
        lines.append(
            f'inputs in time: the wind at the load differs from the recorded load/wind at {differ}'
            f' of {total} ticks' + (' (inputs taken a tick early or late)' if differ else '')
        )
    if report.against is None:
        if report.exact_inputs:
            limits = ', '.join(f'{k} {v:g}' for k, v in EXACT_LIMITS.items())
            lines.append(
                'exact replay: the run reproduced (every maximum error within ' + limits + ')'
                if report.reproduced else
                'exact replay: the run was NOT reproduced (a maximum error above ' + limits + ')'
            )
        else:
            why = f' ({report.why_approximate})' if report.why_approximate else ''
            lines.append(f'approximate replay: inputs placed by their {report.time_base} times{why}')
    for path in report.plots:
        lines.append(f'plot {path}')
    relative = all(q.limit_is.endswith('of the scale') for q in report.quantities)
    within = f'{report.tolerance_pct:g} % of its scale' if relative else 'its limit'
    lines.append(f'PASS: every maximum error within {within}' if report.passed
                 else f'FAIL: a maximum error above {within}')
    return '\n'.join(lines)
