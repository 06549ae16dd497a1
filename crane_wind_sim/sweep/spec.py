"""Sweep specs: a YAML file naming the base parameters, the cycle, and what each run varies and how.

The format (examples/sweep_crane_cycle.yaml is a documented example):

    name: NAME               optional (default: the file's stem)
    seed: INT                root seed, >= 0, of every random draw of the sweep
    runs: N                  runs per grid point (default 1)
    duration: S              measured sim time of a run, s (after the warm-up)
    warmup: S                default 0: the wind rises smoothly from calm over S while the crane
                             waits; the cycle, the gust and the metrics start at its end
    base:                    what every run starts from (default: the parameters' defaults)
      scenario: NAME         a built-in scenario's parameter file (its inputs bag is not used)
      params: [FILE, ...]    ROS 2 parameter files, relative to the spec, applied in order
      set: {NAME: VALUE}     parameter values on top (flat dotted names, or nested mappings)
    cycle: paper | none | [{joint: J, start: S, end: S, speed: V}, ...]     default paper
    metrics:
      sample_rate_hz: HZ     how often the load is sampled for the metrics (default 20; the
                             nearest rate that divides rate_hz is taken)
    parameters:              what the runs set, by name (config.PARAMETERS or SWEEP_PARAMETERS):
      NAME: VALUE                          the same in every run
      NAME: {grid: [V, ...]}               an axis: the runs cover every combination of the axes
      NAME: {choice: [V, ...], weights: [W, ...]}   drawn per run (weights optional)
      NAME: {uniform: [LOW, HIGH]}         drawn per run (doubles only), and so on:
      NAME: {normal: [MEAN, STD]}
      NAME: {weibull: [SHAPE, SCALE]}      SCALE * numpy's weibull(SHAPE), as mean wind speeds are

Values are typed as in ROS parameter files: a double is written with a decimal point (1200.0).
The grid axes are taken in the order written, the last varying fastest; `runs` runs are made at
each point. Times of the cycle and of the gust count from the end of the warm-up.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from .. import config
from ..control.cycle import PAPER_CYCLE, RAMP_S, Move
from ..core.checks import NumberError, number
from ..core.params import JOINT_NAMES
from ..core.wind import EOG_PERIOD, TURBULENCE_CLASSES
from ..errors import ParameterError, SpecError
from ..scenarios.builtin import SCENARIOS

ParamSpec = config.ParamSpec

SWEEP_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(name='wind.mean', kind='double', default=0.0,
              description='Mean wind speed V at the anemometer, m/s, towards wind.direction.', low=0.0, high=100.0),
    ParamSpec(name='wind.turbulence', kind='string', default='none',
              description='IEC 61400-1 turbulence class of Kaimal turbulence about the mean, or none.',
              choices=('none', *TURBULENCE_CLASSES)),
    ParamSpec(name='wind.intensity', kind='double', default=0.0,
              description='Turbulence intensity I_ref instead of a class (0 = the class).', low=0.0, high=1.0),
    ParamSpec(name='wind.seed', kind='integer', default=-1,
              description="Seed of the turbulence (-1 = the run's seed).", low=-1, high=2**63 - 1),
    ParamSpec(name='wind.components', kind='integer', default=1,
              description='Turbulent components: 1 (u) or 3 (u, v, w).', low=1, high=3),
    ParamSpec(name='wind.record', kind='string', default='',
              description='A recorded wind instead of mean and turbulence: a TOA5 file or a CSV of time,speed or '
                          'time,u,v,w (relative to the spec).'),
    ParamSpec(name='wind.record_start', kind='double', default=0.0,
              description='Time in the record at the start of the run, s.', low=0.0, high=1.0e9),
    ParamSpec(name='wind.record_scale', kind='double', default=1.0,
              description='Factor on the recorded speeds.', low=0.0, high=100.0),
    ParamSpec(name='wind.record_mode', kind='string', default='speed',
              description="'speed' (the horizontal speed, along wind.direction) or 'vector' (the record's axes "
                          'turned so that its mean is along wind.direction).', choices=('speed', 'vector')),
    ParamSpec(name='gust.amplitude', kind='double', default=0.0,
              description='V_gust of an IEC extreme operating gust added to the wind, m/s '
                          '(peak +0.74 V_gust; 0 = none).',
              low=0.0, high=100.0),
    ParamSpec(name='gust.start', kind='double', default=0.0,
              description='When the gust begins, s.', low=-1.0e9, high=1.0e9),
    ParamSpec(name='gust.period', kind='double', default=EOG_PERIOD,
              description='Its period T, s.', low=1.0e-3, high=1.0e6),
    ParamSpec(name='cycle.speed_factor', kind='double', default=1.0,
              description="Factor on the cycle's speeds (the joints' limits still clamp them).", low=0.0, high=100.0),
)
"""Parameters of a sweep run that are not the node's: the wind, the gust and the cycle."""

SWEEP_SPECS: dict[str, ParamSpec] = {s.name: s for s in SWEEP_PARAMETERS}

_TOP_KEYS = ('name', 'seed', 'runs', 'duration', 'warmup', 'base', 'cycle', 'metrics', 'parameters')
_FORMS = ('grid', 'choice', 'uniform', 'normal', 'weibull')
_DISTRIBUTIONS = ('uniform', 'normal', 'weibull')
MAX_RUNS = 10_000_000
DEFAULT_SAMPLE_RATE_HZ = 20.0


# Forms of a parameter -----------------------------------------------------------------------


class Fixed(NamedTuple):
    """The same value in every run."""

    value: Any


class Grid(NamedTuple):
    """An axis of the grid."""

    values: tuple[Any, ...]


class Choice(NamedTuple):
    """One of the values, drawn per run with the given probabilities."""

    values: tuple[Any, ...]
    weights: tuple[float, ...] | None


class Distribution(NamedTuple):
    """A double drawn per run: kind 'uniform' (low, high), 'normal' (mean, std) or 'weibull' (shape, scale)."""

    kind: str
    args: tuple[float, float]


Form = Fixed | Grid | Choice | Distribution


def _form_json(form: Form) -> Any:
    if isinstance(form, Fixed):
        return form.value
    if isinstance(form, Grid):
        return {'grid': list(form.values)}
    if isinstance(form, Choice):
        out: dict[str, Any] = {'choice': list(form.values)}
        if form.weights is not None:
            out['weights'] = list(form.weights)
        return out
    return {form.kind: list(form.args)}


# The spec -------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A parsed and checked sweep spec (see the module doc).

    Attributes:
        name: Name of the sweep.
        source: Where it was read from (for messages).
        base_dir: Directory that relative paths in it are relative to.
        seed: Root seed.
        runs: Runs per grid point.
        duration: Measured sim time of a run, s.
        warmup: Warm-up before it, s.
        base: Every node parameter's value before a run's own (flat names).
        moves: The working cycle, times from the end of the warm-up.
        sample_rate_hz: Metrics sample rate asked for, Hz.
        parameters: (name, form) of each parameter the runs set, in the order written.
        record_digests: (path, sha256) of every wind record the runs may read.
    """

    name: str
    source: str
    base_dir: str
    seed: int
    runs: int
    duration: float
    warmup: float
    base: dict[str, Any]
    moves: tuple[Move, ...]
    sample_rate_hz: float
    parameters: tuple[tuple[str, Form], ...]
    record_digests: tuple[tuple[str, str], ...] = ()

    @property
    def axes(self) -> tuple[tuple[str, Grid], ...]:
        """Return the grid axes, in order."""
        return tuple((n, f) for n, f in self.parameters if isinstance(f, Grid))

    @property
    def points(self) -> int:
        """Return the number of grid points (1 without axes)."""
        return math.prod(len(f.values) for _, f in self.axes)

    @property
    def total(self) -> int:
        """Return the number of runs."""
        return self.points * self.runs

    @property
    def cycle_end(self) -> float:
        """Return when the last move ends, s from the end of the warm-up (0 without moves)."""
        return max((m.end for m in self.moves), default=0.0)

    def canonical(self) -> dict[str, Any]:
        """Return everything that decides the runs' results, as JSON-able data (not the name)."""
        return {
            'seed': self.seed,
            'runs': self.runs,
            'duration': self.duration,
            'warmup': self.warmup,
            'base': {k: self.base[k] for k in sorted(self.base)},
            'cycle': [list(m) for m in self.moves],
            'sample_rate_hz': self.sample_rate_hz,
            'parameters': [[n, _form_json(f)] for n, f in self.parameters],
            'records': [list(x) for x in self.record_digests],
        }

    @property
    def digest(self) -> str:
        """Return a SHA-256 of canonical(): two specs with the same digest make the same table."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(',', ':'))
        return hashlib.sha256(text.encode()).hexdigest()

    def kind_of(self, name: str) -> str:
        """Return the type ('double', 'string', ...) of a parameter the runs may set."""
        spec = config.SPECS.get(name) or SWEEP_SPECS[name]
        return spec.kind


# Parsing --------------------------------------------------------------------------------------


class _Ctx(NamedTuple):
    source: str

    def fail(self, where: str, text: str) -> SpecError:
        return SpecError(f'{self.source}: {where}: {text}')


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a sweep spec file.

    Raises:
        SpecError: The file is missing, not YAML, or invalid; the message names the key.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        msg = f'{path}: cannot read sweep spec: {exc.strerror or exc}'
        raise SpecError(msg) from None
    try:
        doc = config.load_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}' if mark is not None else ''
        msg = f'{path}: not valid YAML{where}'
        raise SpecError(msg) from None
    return parse_spec(doc, source=str(path), base_dir=path.resolve().parent, default_name=path.stem)


def parse_spec(
    doc: Any, *, source: str = '<spec>', base_dir: str | Path = '.', default_name: str = 'sweep'
) -> SweepSpec:
    """Check a sweep spec given as parsed YAML (see the module doc).

    Args:
        doc: The document.
        source: Where it came from, for messages.
        base_dir: Directory that relative paths are relative to.
        default_name: Name of the sweep if it gives none.

    Raises:
        SpecError: It is invalid; the message names the key.
    """
    ctx = _Ctx(source)
    base_dir = Path(base_dir)
    if not isinstance(doc, Mapping):
        msg = f'{source}: a sweep spec is a mapping (seed:, duration:, parameters: ...), got {type(doc).__name__}'
        raise SpecError(msg)
    for key in doc:
        if key not in _TOP_KEYS:
            raise ctx.fail(str(key), f'unknown key{_suggest(str(key), _TOP_KEYS)} (known: {", ".join(_TOP_KEYS)})')
    for key in ('seed', 'duration'):
        if key not in doc:
            raise ctx.fail(key, 'missing (required)')
    name = doc.get('name', default_name)
    if not isinstance(name, str) or not name.strip() or '/' in name:
        raise ctx.fail('name', f'must be a non-empty string without "/", got {name!r}')
    seed = _integer(ctx, 'seed', doc['seed'], 0, 2**63 - 1)
    runs = _integer(ctx, 'runs', doc.get('runs', 1), 1, MAX_RUNS)
    duration = _number(ctx, 'duration', doc['duration'], 0.0, 1.0e7, open_low=True)
    warmup = _number(ctx, 'warmup', doc.get('warmup', 0.0), 0.0, 1.0e7)
    base = _base(ctx, doc.get('base', {}) or {}, base_dir)
    moves = _cycle(ctx, doc.get('cycle', 'paper'))
    metrics = doc.get('metrics', {}) or {}
    if not isinstance(metrics, Mapping):
        raise ctx.fail('metrics', f'must be a mapping, got {metrics!r}')
    for key in metrics:
        if key != 'sample_rate_hz':
            raise ctx.fail(f'metrics.{key}', 'unknown key (known: sample_rate_hz)')
    rate = _number(ctx, 'metrics.sample_rate_hz', metrics.get('sample_rate_hz', DEFAULT_SAMPLE_RATE_HZ),
                   0.0, 1.0e6, open_low=True)
    parameters = _parameters(ctx, doc.get('parameters', {}) or {})
    names = [n for n, _ in parameters]
    if 'wind.turbulence' in names and 'wind.intensity' in names:
        raise ctx.fail('parameters', 'give wind.turbulence or wind.intensity, not both')
    if 'wind.record' in names:
        clash = [n for n in ('wind.mean', 'wind.turbulence', 'wind.intensity') if n in names]
        if clash:
            raise ctx.fail('parameters', f'wind.record replaces {", ".join(clash)}: give one or the other')
    end = max((m.end for m in moves), default=0.0)
    if moves and duration <= end:
        raise ctx.fail('duration', f'{duration!r} s must be longer than the cycle, whose last move ends at '
                       f'{end!r} s: the residual swing is measured after it')
    spec = SweepSpec(
        name=name.strip(), source=source, base_dir=str(base_dir), seed=seed, runs=runs,
        duration=duration, warmup=warmup, base=base, moves=moves, sample_rate_hz=rate,
        parameters=parameters, record_digests=_records(ctx, parameters, base_dir),
    )
    if spec.total > MAX_RUNS:
        raise ctx.fail('parameters', f'{spec.points} grid points x {runs} runs = {spec.total} runs: '
                       f'at most {MAX_RUNS}')
    _check_points(ctx, spec)
    return spec


def _suggest(word: str, known: Sequence[str]) -> str:
    close = difflib.get_close_matches(word, known, n=1)
    return f' (did you mean {close[0]!r}?)' if close else ''


def _integer(ctx: _Ctx, where: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ctx.fail(where, f'must be an integer, got {value!r}')
    if not low <= value <= high:
        raise ctx.fail(where, f'must be in [{low}, {high}], got {value!r}')
    return value


def _number(ctx: _Ctx, where: str, value: Any, low: float | None, high: float | None, *,
            open_low: bool = False) -> float:
    """Return value if it passes the package's check of numbers (None: the largest magnitude it takes)."""
    try:
        return number(where, value, low=low, high=high, low_open=open_low)
    except NumberError as exc:
        raise ctx.fail(where, exc.problem) from None


def _flatten(prefix: str, tree: Mapping[str, Any], out: dict[str, Any]) -> None:
    for key, value in tree.items():
        if isinstance(value, Mapping):
            _flatten(f'{prefix}{key}.', value, out)
        else:
            out[f'{prefix}{key}'] = value


def _base(ctx: _Ctx, base: Any, base_dir: Path) -> dict[str, Any]:
    if not isinstance(base, Mapping):
        raise ctx.fail('base', f'must be a mapping (scenario:, params:, set:), got {base!r}')
    for key in base:
        if key not in ('scenario', 'params', 'set'):
            raise ctx.fail(f'base.{key}', 'unknown key (known: scenario, params, set)')
    files: list[Path] = []
    if 'scenario' in base:
        scenario = base['scenario']
        if scenario not in SCENARIOS:
            raise ctx.fail('base.scenario', f'unknown scenario {scenario!r} (known: {", ".join(sorted(SCENARIOS))})')
        files.append(SCENARIOS[scenario].param_path())
    params = base.get('params', []) or []
    if isinstance(params, str):
        params = [params]
    if not isinstance(params, list) or not all(isinstance(p, str) for p in params):
        raise ctx.fail('base.params', f'must be a list of parameter file paths, got {params!r}')
    files += [base_dir / p for p in params]
    try:
        values = config.resolve(files)
    except ParameterError as exc:
        raise ctx.fail('base.params', str(exc)) from None
    overrides = base.get('set', {}) or {}
    if not isinstance(overrides, Mapping):
        raise ctx.fail('base.set', f'must be a mapping of parameter names to values, got {overrides!r}')
    flat: dict[str, Any] = {}
    _flatten('', overrides, flat)
    for name, value in flat.items():
        try:
            values[name] = config.check_value(name, value)
        except ParameterError as exc:
            raise ctx.fail(f'base.set.{name}', f'{exc}{_suggest(name, list(config.SPECS))}') from None
    try:
        config.to_sim_params(values)
    except ParameterError as exc:
        raise ctx.fail('base', str(exc)) from None
    return values


def _cycle(ctx: _Ctx, cycle: Any) -> tuple[Move, ...]:
    if cycle is None or cycle in ('none', []):
        return ()
    if cycle == 'paper':
        return PAPER_CYCLE
    if not isinstance(cycle, list):
        raise ctx.fail('cycle', f"must be 'paper', 'none' or a list of moves, got {cycle!r}")
    moves = []
    for i, item in enumerate(cycle):
        where = f'cycle[{i}]'
        if not isinstance(item, Mapping):
            raise ctx.fail(where, f'a move is a mapping {{joint, start, end, speed}}, got {item!r}')
        keys = ('joint', 'start', 'end', 'speed')
        for key in item:
            if key not in keys:
                raise ctx.fail(f'{where}.{key}', f'unknown key (known: {", ".join(keys)})')
        for key in keys:
            if key not in item:
                raise ctx.fail(f'{where}.{key}', 'missing')
        joint = item['joint']
        if joint not in JOINT_NAMES:
            raise ctx.fail(f'{where}.joint', f'unknown joint {joint!r} (known: {", ".join(JOINT_NAMES)})')
        start = _number(ctx, f'{where}.start', item['start'], 0.0, 1.0e7)
        end = _number(ctx, f'{where}.end', item['end'], 0.0, 1.0e7)
        if end - RAMP_S <= start:
            text = f'{end!r} s must be more than the {RAMP_S:g} s braking after start {start!r} s'
            raise ctx.fail(f'{where}.end', text)
        speed = _number(ctx, f'{where}.speed', item['speed'], -1.0e6, 1.0e6)
        moves.append(Move(joint, start, end, speed))
    return tuple(moves)


def _check_sweep_value(spec: ParamSpec, value: Any) -> Any:
    """Return value if it suits the sweep parameter spec (ROS typing rules); raise ParameterError."""
    kind = config.kind_of(value)  # the same typing rules as the node's parameters
    if kind != spec.kind:
        hint = ' (write it with a decimal point)' if spec.kind == 'double' and kind == 'integer' else ''
        msg = f'parameter {spec.name!r} must be a {spec.kind}, got {kind} {value!r}{hint}'
        raise ParameterError(msg)
    if spec.kind == 'double':
        config.check_double(spec, spec.name, value)
    if spec.kind == 'integer' and (
        (spec.low is not None and value < spec.low) or (spec.high is not None and value > spec.high)
    ):
        msg = f'parameter {spec.name!r} = {value!r} is outside [{spec.low!r}, {spec.high!r}]'
        raise ParameterError(msg)
    if spec.choices is not None and value not in spec.choices:
        msg = f'parameter {spec.name!r} must be one of {", ".join(spec.choices)}, got {value!r}'
        raise ParameterError(msg)
    if spec.name == 'wind.components' and value == 2:
        msg = f"parameter 'wind.components' must be 1 or 3, got {value!r}"
        raise ParameterError(msg)
    return value


def check_parameter(name: str, value: Any) -> Any:
    """Return value if it suits the parameter called name (a node or a sweep parameter).

    Raises:
        ParameterError: Unknown name, wrong type, out of range or not one of the choices.
    """
    if name in SWEEP_SPECS:
        return _check_sweep_value(SWEEP_SPECS[name], value)
    return config.check_value(name, value)


def _parameters(ctx: _Ctx, params: Any) -> tuple[tuple[str, Form], ...]:
    if not isinstance(params, Mapping):
        raise ctx.fail('parameters', f'must be a mapping of parameter names, got {params!r}')
    known = [*config.SPECS, *SWEEP_SPECS]
    out = []
    for name, entry in params.items():
        name = str(name)
        where = f'parameters.{name}'
        if name not in config.SPECS and name not in SWEEP_SPECS:
            if isinstance(entry, Mapping) and not set(entry) & {*_FORMS, 'weights'}:
                hint = ' (write flat names, e.g. load.mass:)'
            else:
                hint = _suggest(name, known)
            raise ctx.fail(where, f'unknown parameter{hint}')
        kind = (config.SPECS.get(name) or SWEEP_SPECS[name]).kind

        def check(value: Any, at: str, name: str = name) -> Any:
            try:
                return check_parameter(name, value)
            except ParameterError as exc:
                raise ctx.fail(at, str(exc)) from None

        out.append((name, _form(ctx, where, entry, kind, check)))
    return tuple(out)


def _form(ctx: _Ctx, where: str, entry: Any, kind: str, check: Any) -> Form:
    if not isinstance(entry, Mapping):
        return Fixed(check(entry, where))
    forms = [k for k in entry if k in _FORMS]
    extra = [k for k in entry if k not in _FORMS and k != 'weights']
    if extra:
        raise ctx.fail(f'{where}.{extra[0]}', f'unknown key (known: {", ".join(_FORMS)}, and weights with choice)')
    if len(forms) != 1:
        raise ctx.fail(where, f'give exactly one of {", ".join(_FORMS)}, got {sorted(entry) or "none"}')
    form = forms[0]
    arg = entry[form]
    at = f'{where}.{form}'
    if 'weights' in entry and form != 'choice':
        raise ctx.fail(f'{where}.weights', 'only a choice takes weights')
    if form in ('grid', 'choice'):
        if not isinstance(arg, list) or not arg:
            raise ctx.fail(at, f'must be a non-empty list of values, got {arg!r}')
        values = tuple(check(v, f'{at}[{i}]') for i, v in enumerate(arg))
        if form == 'grid':
            return Grid(values)
        weights = None
        if 'weights' in entry:
            w = entry['weights']
            if not isinstance(w, list) or len(w) != len(values):
                raise ctx.fail(f'{where}.weights', f'must be a list of {len(values)} numbers, got {w!r}')
            weights = tuple(_number(ctx, f'{where}.weights[{i}]', x, 0.0, None) for i, x in enumerate(w))
            total = sum(weights)
            if not total > 0.0:
                raise ctx.fail(f'{where}.weights', f'must not all be zero, got {w!r}')
            weights = tuple(x / total for x in weights)
        return Choice(values, weights)
    if kind != 'double':
        raise ctx.fail(at, f'draws doubles, but the parameter is a {kind}: use grid or choice')
    if not isinstance(arg, list) or len(arg) != 2:
        names = {'uniform': 'LOW, HIGH', 'normal': 'MEAN, STD', 'weibull': 'SHAPE, SCALE'}[form]
        raise ctx.fail(at, f'must be a list [{names}], got {arg!r}')
    a = _number(ctx, f'{at}[0]', arg[0], None, None)
    b = _number(ctx, f'{at}[1]', arg[1], None, None)
    if form == 'uniform':
        if a > b:
            raise ctx.fail(at, f'LOW {a!r} is above HIGH {b!r}')
        check(a, f'{at}[0]')
        check(b, f'{at}[1]')
    elif form == 'normal' and b < 0.0:
        raise ctx.fail(f'{at}[1]', f'STD must not be negative, got {b!r}')
    elif form == 'weibull' and not (a > 0.0 and b > 0.0):
        raise ctx.fail(at, f'SHAPE and SCALE must be positive, got {arg!r}')
    return Distribution(form, (a, b))


def _records(ctx: _Ctx, parameters: tuple[tuple[str, Form], ...], base_dir: Path) -> tuple[tuple[str, str], ...]:
    paths: list[str] = []
    for name, form in parameters:
        if name != 'wind.record':
            continue
        values = (form.value,) if isinstance(form, Fixed) else getattr(form, 'values', ())
        paths += [v for v in values if v]
    out = []
    for p in sorted(set(paths)):
        try:
            data = (base_dir / p).read_bytes()
        except OSError as exc:
            raise ctx.fail('parameters.wind.record', f'{p}: cannot read: {exc.strerror or exc}') from None
        out.append((p, hashlib.sha256(data).hexdigest()))
    return tuple(out)


# The grid points of a spec (runs.py builds the runs on them) ------------------------------

Values = tuple[tuple[str, Any], ...]
"""(name, value) of a run's or a grid point's parameters, in the spec's order."""


def point_indices(spec: SweepSpec, point: int) -> tuple[int, ...]:
    """Return the index along each grid axis of a grid point."""
    sizes = [len(f.values) for _, f in spec.axes]
    out = []
    for size in reversed(sizes):
        point, k = divmod(point, size)
        out.append(k)
    return tuple(reversed(out))


def point_values(spec: SweepSpec, point: int) -> Values:
    """Return (name, value) of the fixed and grid parameters at a grid point, in the spec's order."""
    indices = iter(point_indices(spec, point))
    out = []
    for name, form in spec.parameters:
        if isinstance(form, Fixed):
            out.append((name, form.value))
        elif isinstance(form, Grid):
            out.append((name, form.values[next(indices)]))
    return tuple(out)


def node_values(spec: SweepSpec, values: Values) -> dict[str, Any]:
    """Return the node's parameters of a run: the base with the run's own node parameters on top."""
    out = dict(spec.base)
    for name, value in values:
        if name in config.SPECS:
            out[name] = value
    return out


def _check_points(ctx: _Ctx, spec: SweepSpec) -> None:
    """Build the node parameters of every grid point once, so that a bad combination fails now."""
    for point in range(spec.points):
        values = point_values(spec, point)
        try:
            config.to_sim_params(node_values(spec, values))
        except ParameterError as exc:
            axes = ', '.join(f'{n}={v!r}' for n, v in values if n in dict(spec.axes))
            where = f'parameters (grid point {point}: {axes})' if axes else 'parameters'
            raise ctx.fail(where, str(exc)) from None
