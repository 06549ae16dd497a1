"""Tests of `crane-wind-sim sweep`: the dry run, exit codes, the summary, the table and the plots."""

from __future__ import annotations

from pathlib import Path

import pytest

from crane_wind_sim.app.cli import main
from crane_wind_sim.sweep.results import read_table

from .support import small, write_spec


def test_dry_run_lists_the_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--dry-run checks the spec, counts the runs and lists them with their seeds, running nothing."""
    spec = write_spec(tmp_path / 'spec.yaml', small())
    assert main(['sweep', str(spec), '--dry-run', '--out', str(tmp_path / 'out')]) == 0
    out = capsys.readouterr().out
    assert out.startswith('small: 4 runs = 2 grid points x 2; axes: rope.length (2);')
    assert '  run 3: wind.mean=' in out and 'rope.length=5, seed=' in out
    assert not (tmp_path / 'out').exists()


def test_bad_spec_exits_2_naming_the_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A bad spec ends with one line naming the file and the key, and exit 2."""
    doc = small()
    doc['parameters']['load.mass'] = {'grid': [600]}
    spec = write_spec(tmp_path / 'spec.yaml', doc)
    assert main(['sweep', str(spec)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f'crane-wind-sim: error: {spec}: parameters.load.mass.grid[0]: ')
    assert len(err.splitlines()) == 1


def test_sweep_writes_table_summary_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A sweep with a failing run exits 1, tables every run, sums up the good ones and draws the plots."""
    doc = small(runs=4)
    doc['parameters']['rope.length'] = {'uniform': [30.0, 45.0]}  # above 40 m: outside the winch limits
    spec = write_spec(tmp_path / 'spec.yaml', doc)
    out = tmp_path / 'out'
    code = main(['sweep', str(spec), '--out', str(out), '--workers', '1', '--quiet'])
    captured = capsys.readouterr()
    rows = read_table(out / 'results.csv')
    assert [int(r['run']) for r in rows] == [0, 1, 2, 3]
    failed = [r for r in rows if r['status'] == 'failed']
    assert failed and all(float(r['rope.length']) > 40.0 for r in failed)
    assert code == 1
    assert captured.out.splitlines()[0] == f'{4 - len(failed)} runs ok, {len(failed)} failed'
    assert f'run {failed[0]["run"]} failed (' in captured.err  # reported even when --quiet
    assert f'table: {out / "results.csv"}' in captured.out
    # The load chart's column: the 1.2 t box at the paper crane's radius, with what the run adds.
    ok = [r for r in rows if r['status'] == 'ok']
    assert all(55.0 < float(r['max_utilisation_pct']) < 100.0 for r in ok), [r['max_utilisation_pct'] for r in ok]
    assert all(8.0 < float(r['max_utilisation_radius_m']) < 10.0 for r in ok)
    assert any(line.startswith('load chart') for line in captured.out.splitlines())
    for name in ('histograms.png', 'exceedance.png', 'wind_limits.png'):
        assert (out / 'plots' / name).stat().st_size > 10_000
        assert f'plot: {out / "plots" / name}' in captured.out
