"""Sweep files: the axes of an operating map, their values, the outputs; checked whole
before any point runs.

A sweep file (YAML; the shipped example is share/clutch_bringup/config/sweeps/
engagement_map.yaml)::

    sweep:
      description: engagement time x lining state   # optional, free text
      scenario: engagement_new       # the base run: a shipped scenario or a .yaml path
                                     # (relative to this file)
      fixed: {duration_s: 0.8}       # optional: values set for every point (names as axes)
      axes:                          # name: [values]  or  {from: a, to: b, count: n}
        engagement_time_s: [0.3, 0.4, 0.5]
        lining_state: {from: 0.0, to: 1.0, count: 5}
      sampling: grid                 # grid (every combination, the default) | random |
                                     # latin_hypercube (scipy.stats.qmc)
      points: 20                     # random / latin_hypercube: how many points
      seed: 0                        # random / latin_hypercube (default 0)
      outputs: [final_lockup_s, judder_index_rad_s2]   # default DEFAULT_OUTPUTS
      map:                           # optional: drawn when the sweep is done (maps.py)
        x: engagement_time_s
        y: lining_state
        aggregate: max               # over the other axes: max | min | mean
        limits: {judder_index_rad_s2: 300.0, peak_disc_temperature_C: 21.0}

Axis names and what they change: axes.py. A grid point takes one value of every axis
(a range: count values from `from` to `to`, both included); a random or Latin-hypercube
point takes a range axis anywhere in [from, to] and a list axis at one of its values
(a Latin hypercube is stratified over the range, or over the list's indices). Points are numbered in order (the grid
with the last axis fastest); the same file always gives the same points.

Every problem raises SweepError: one line, `<file>: <axis or key>: <problem>`.
"""
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from clutch_bringup import scenario as scn
from clutch_bringup.sweep.axes import (LINING_STATE, AxisError, check, clamp_loads, configure, kind,
                                         unknown_name_problem, value_problem)
from clutch_bringup.coupled_metrics import OUTPUTS

SAMPLINGS = ('grid', 'random', 'latin_hypercube')
AGGREGATES = ('max', 'min', 'mean')
MAP_KEYS = ('x', 'y', 'aggregate', 'fixed', 'limits')
TOP_KEYS = ('description', 'scenario', 'fixed', 'axes', 'sampling', 'points', 'seed', 'outputs', 'map')
RANGE_KEYS = ('from', 'to', 'count')
DEFAULT_OUTPUTS = ('final_lockup_s', 'stick_slip_transitions', 'judder_index_rad_s2',
                   'peak_disc_temperature_C', 'final_disc_temperature_C',
                   'peak_flywheel_temperature_C', 'final_flywheel_temperature_C',
                   'peak_pressure_plate_temperature_C', 'final_pressure_plate_temperature_C',
                   'friction_work_J', 'energy_balance_residual_J')
MAX_POINTS = 1_000_000
#: the base scenario's fields that decide an offline run (what a resumed sweep must share)
RUN_FIELDS = ('lining', 'profile', 'duration_s', 'publish_rate_hz', 'thermal_coupling',
              'lining_temperature_C', 'dynamics', 'thermal')


class SweepError(ValueError):
    """A sweep that cannot run; str() is one line: file, axis or key, problem."""

    def __init__(self, path, key, problem):
        self.path, self.key, self.problem = path, key, problem
        super().__init__(f'{path}: {key}: {problem}' if key else f'{path}: {problem}')


@dataclass(frozen=True)
class MapSpec:
    """What to map: each output over axes x and y, the other axes fixed at a value (fixed)
    or aggregated (max / min / mean over them), and the operating region: the cells where
    every output of limits stays at or below its limit."""

    x: str
    y: str
    aggregate: str = 'max'
    fixed: dict = None          # {axis: value}
    limits: dict = None         # {output: largest value allowed}

    def problem(self, axes, outputs):
        """(key, problem) of the first thing wrong for these axes and outputs, or None."""
        for key in ('x', 'y'):
            if getattr(self, key) is None:
                return key, f'no axis given (the sweep file has no map.{key}: name one)'
            if getattr(self, key) not in axes:
                return key, f"{getattr(self, key)!r} is not an axis of the sweep (axes: {', '.join(axes)})"
        if self.x == self.y:
            return 'y', f'must differ from x ({self.x})'
        if self.aggregate not in AGGREGATES:
            return 'aggregate', f"must be one of {', '.join(AGGREGATES)}, got {self.aggregate!r}"
        for name in self.fixed or {}:
            if name not in axes or name in (self.x, self.y):
                return 'fixed', f'{name!r} is not one of the other axes of the sweep'
        for name, limit in (self.limits or {}).items():
            if name not in outputs:
                return 'limits', f"{name!r} is not an output of the sweep (outputs: {', '.join(outputs)})"
            if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not math.isfinite(limit):
                return 'limits', f'the limit of {name} must be a finite number, got {limit!r}'
        return None


@dataclass(frozen=True)
class Axis:
    """One axis: grid values, and for a range its bounds (random / latin_hypercube)."""

    name: str
    values: tuple                # grid values; a range: count values from low to high (a
                                 # range without count, for random sampling: its two ends)
    low: float = None            # a range's `from`
    high: float = None           # a range's `to`

    @property
    def is_range(self):
        return self.low is not None


@dataclass(frozen=True)
class Sweep:
    """A loaded, checked sweep file (module doc)."""

    path: Path
    description: str
    base: scn.Scenario
    fixed: dict
    axes: tuple
    sampling: str
    points: int
    seed: int
    outputs: tuple
    map: MapSpec

    @property
    def name(self):
        return self.path.stem

    def point_values(self):
        """[{axis name: value}] of every point, in point order."""
        names = [axis.name for axis in self.axes]
        if self.sampling == 'grid':
            return [dict(zip(names, combination))
                    for combination in itertools.product(*(axis.values for axis in self.axes))]
        if self.sampling == 'random':
            unit = np.random.default_rng(self.seed).random((self.points, len(self.axes)))
        else:
            from scipy.stats import qmc      # only here: scipy.stats takes half a second to import
            unit = qmc.LatinHypercube(d=len(self.axes), rng=self.seed).random(self.points)
        return [{axis.name: _sample(axis, u) for axis, u in zip(self.axes, row)} for row in unit]

    def fingerprint(self):
        """sha256 of what decides the rows: the base run, fixed values, points and outputs."""
        base = {key: getattr(self.base, key) for key in RUN_FIELDS}
        text = json.dumps({'base': base, 'fixed': self.fixed, 'points': self.point_values(),
                           'outputs': self.outputs}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def _sample(axis, u):
    """The value of axis at the unit-interval coordinate u in [0, 1)."""
    if axis.is_range:
        return float(axis.low + u * (axis.high - axis.low))
    return axis.values[min(int(u * len(axis.values)), len(axis.values) - 1)]


def shipped_sweeps():
    """Names of the sweep files shipped with clutch_bringup (config/sweeps/)."""
    return sorted(p.stem for p in (scn.config_dir() / 'sweeps').glob('*.yaml'))


def resolve(name_or_path):
    """Path of a sweep given as a file path or the name of a shipped one ('engagement_map')."""
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.exists():
        return path
    shipped = scn.config_dir() / 'sweeps' / f'{name_or_path}.yaml'
    if shipped.is_file():
        return shipped
    raise SweepError(name_or_path, '', 'no such file and no shipped sweep of that name '
                     f"(shipped: {', '.join(shipped_sweeps())})")


def _read(path):
    values = scn.read_section(path, 'sweep', SweepError)
    unknown = sorted(set(values) - set(TOP_KEYS), key=str)
    if unknown:
        raise SweepError(path, unknown[0], f"unknown key (known: {', '.join(TOP_KEYS)})")
    return values


def _base_scenario(path, value):
    if not isinstance(value, str) or not value:
        raise SweepError(path, 'scenario', f'must be a shipped scenario name or a .yaml path, got {value!r}')
    if Path(value).suffix in ('.yaml', '.yml') and not Path(value).is_absolute():
        value = str(path.parent / value)
    try:
        return scn.load_scenario(value)
    except scn.ScenarioError as error:
        raise SweepError(path, 'scenario', str(error)) from None


def _integer(path, key, value, low, high):
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise SweepError(path, key, f'must be an integer in [{low}, {high}], got {value!r}')
    return value


def _axis(path, name, spec, sampling):
    """An Axis from its file entry (a list of values or a {from, to, count} range)."""
    if kind(name) is None:
        raise SweepError(path, name, unknown_name_problem(name))
    if isinstance(spec, dict):
        return _range_axis(path, name, spec, sampling)
    if not isinstance(spec, list):
        raise SweepError(path, name, f'must be a list of values or {{from, to, count}}, got {spec!r}')
    if not spec:
        raise SweepError(path, name, 'the axis has no values')
    for value in spec:
        problem = value_problem(name, value)
        if problem:
            raise SweepError(path, name, problem)
    if len(set(map(repr, spec))) != len(spec):
        raise SweepError(path, name, f'a value is given twice: {spec!r}')
    return Axis(name, tuple(spec))


def _range_axis(path, name, spec, sampling):
    unknown = sorted(set(spec) - set(RANGE_KEYS), key=str)
    if unknown or 'from' not in spec or 'to' not in spec:
        raise SweepError(path, name, f'a range is {{from: a, to: b, count: n}}, got {spec!r}')
    low, high = spec['from'], spec['to']
    for bound in (low, high):
        problem = value_problem(name, bound)
        if problem or isinstance(bound, (str, bool)):
            raise SweepError(path, name, problem or f'a range needs numbers, got {bound!r}')
    if not low < high:
        raise SweepError(path, name, f'from must be below to, got from {low!r}, to {high!r}')
    if 'count' in spec:
        count = _integer(path, f'{name}.count', spec['count'], 2, MAX_POINTS)
        values = tuple(float(v) for v in np.linspace(low, high, count))
    elif sampling == 'grid':
        raise SweepError(path, name, 'a range needs count for grid sampling')
    else:
        values = (float(low), float(high))
    return Axis(name, values, float(low), float(high))


def _names(path, key, value, known):
    if not isinstance(value, list) or not value:
        raise SweepError(path, key, f'must be a non-empty list, got {value!r}')
    for name in value:
        if name not in known:
            raise SweepError(path, key, f"unknown output {name!r} (known: {', '.join(known)})")
    return tuple(value)


def _check_point(sweep, values, key_of):
    """Configure, check and load the profile of one point (runs nothing); an AxisError
    becomes the SweepError of key_of(error)."""
    try:
        config = configure(sweep.base, {**sweep.fixed, **values})
        check(config)
        clamp_loads(config)
    except AxisError as error:
        key = key_of(error)
        problem = error.problem.removeprefix(f'{error.axis}: ')      # the loaders name the field too
        raise SweepError(sweep.path, key, problem) from None


def _check_values(sweep):
    """The base with the fixed values, then every axis value on it alone (a range sampled
    at random: its two ends), must be a run the model takes."""
    _check_point(sweep, {}, lambda error: f'fixed.{error.axis}' if error.axis in sweep.fixed else 'scenario')
    for axis in sweep.axes:
        for value in axis.values:
            _check_point(sweep, {axis.name: value}, lambda error: axis.name)


def _map_spec(path, spec, axes, outputs):
    if not isinstance(spec, dict):
        raise SweepError(path, 'map', f'must be a mapping ({", ".join(MAP_KEYS)}), got {spec!r}')
    unknown = sorted(set(spec) - set(MAP_KEYS), key=str)
    if unknown:
        raise SweepError(path, f'map.{unknown[0]}', f"unknown key (known: {', '.join(MAP_KEYS)})")
    for key in ('fixed', 'limits'):
        if not isinstance(spec.get(key) or {}, dict):
            raise SweepError(path, f'map.{key}', f'must be a mapping, got {spec[key]!r}')
    map_spec = MapSpec(spec.get('x'), spec.get('y'), spec.get('aggregate', 'max'),
                       dict(spec.get('fixed') or {}), dict(spec.get('limits') or {}))
    problem = map_spec.problem(axes, outputs)
    if problem:
        raise SweepError(path, f'map.{problem[0]}', problem[1])
    return map_spec


def load_sweep(path):
    """Read and check a sweep file; every problem is one SweepError (module doc)."""
    path = resolve(path).resolve()
    values = _read(path)
    description = values.get('description', '')
    base = _base_scenario(path, values.get('scenario', 'engagement_new'))
    fixed = values.get('fixed') or {}
    if not isinstance(fixed, dict):
        raise SweepError(path, 'fixed', f'must be a mapping of names to values, got {fixed!r}')
    for name, value in fixed.items():
        problem = (unknown_name_problem(name) if kind(name) is None
                   else value_problem(name, value))
        if problem:
            raise SweepError(path, f'fixed.{name}', problem)
    axes_spec = values.get('axes')
    if not isinstance(axes_spec, dict) or not axes_spec:
        raise SweepError(path, 'axes', f'must be a non-empty mapping of axis names to values, got {axes_spec!r}')
    sampling = values.get('sampling', 'grid')
    if sampling not in SAMPLINGS:
        raise SweepError(path, 'sampling', f"must be one of {', '.join(SAMPLINGS)}, got {sampling!r}")
    axes = []
    for name, spec in axes_spec.items():
        if name in fixed:
            raise SweepError(path, name, 'is both an axis and fixed')
        axes.append(_axis(path, str(name), spec, sampling))
    names = {axis.name for axis in axes} | set(fixed)
    if {LINING_STATE, 'lining'} <= names:
        raise SweepError(path, LINING_STATE, 'lining_state and lining both set the lining: use one')
    if sampling == 'grid':
        points = math.prod(len(axis.values) for axis in axes)
        if points > MAX_POINTS:
            raise SweepError(path, 'axes', f'the grid has {points} points, more than {MAX_POINTS}')
        if 'points' in values:
            raise SweepError(path, 'points', 'is for random / latin_hypercube sampling (a grid has every combination)')
    elif 'points' not in values:
        raise SweepError(path, 'points', f'{sampling} sampling needs the number of points')
    else:
        points = _integer(path, 'points', values['points'], 1, MAX_POINTS)
    seed = _integer(path, 'seed', values.get('seed', 0), 0, 2 ** 32 - 1)
    outputs = _names(path, 'outputs', values['outputs'], OUTPUTS) if 'outputs' in values else DEFAULT_OUTPUTS
    map_spec = _map_spec(path, values['map'], [a.name for a in axes], outputs) if 'map' in values else None
    sweep = Sweep(path, str(description), base, dict(fixed), tuple(axes), sampling, points, seed, outputs, map_spec)
    _check_values(sweep)
    return sweep
