"""A sweep's rows as a map over two axes, and the operating region inside given limits.

A grid sweep becomes cells: every (x, y) pair of axis values is one cell, whose value of an
output is that output aggregated (max, min or mean, NaN ignored) over the rows of the cell,
i.e. over the other axes (after keeping only the rows at the MapSpec's fixed values).
With max the region is the worst case over the other axes: a cell is inside when the
limit holds for every combination of them. A random or Latin-hypercube sweep stays as its
points. The operating region is where every output named in the limits is at or below
its limit; a cell or point without a value of such an output (failed, never locked) is
outside. Rows with an error are left out. No plotting here (maps.py draws).
"""
from dataclasses import dataclass

import numpy as np


@dataclass
class MapData:
    """grid: x_values (nx,), y_values (ny,) sorted, outputs[name] shape (ny, nx);
    points: x_values, y_values, outputs[name] shape (n,), one entry per row."""

    x: str
    y: str
    grid: bool
    x_values: np.ndarray
    y_values: np.ndarray
    outputs: dict
    rows: int                  # rows mapped (after the fixed values, without errors)

    def region(self, limits):
        """Boolean mask (the outputs' shape): every output of limits <= its limit."""
        inside = np.ones(next(iter(self.outputs.values())).shape, dtype=bool)
        for name, limit in limits.items():
            with np.errstate(invalid='ignore'):
                inside &= self.outputs[name] <= limit        # NaN compares False: outside
        return inside


class MapInputError(ValueError):
    """Rows that cannot be mapped as asked (message for the user)."""


def _floats(column):
    return np.array([np.nan if v is None else float(v) for v in column])


def _selected(columns, spec):
    """Indices of the rows without an error and at the spec's fixed values."""
    keep = np.array([not error for error in columns['error']], dtype=bool)
    for name, value in (spec.fixed or {}).items():
        keep &= np.array([v == value for v in columns[name]], dtype=bool)
    return np.flatnonzero(keep)


def _aggregate(cells, values, shape, how):
    """Per cell, how ('max' | 'min' | 'mean') of the finite values; NaN where none."""
    finite = np.isfinite(values)
    count = np.zeros(shape)
    np.add.at(count, cells, finite)
    if how == 'mean':
        total = np.zeros(shape)
        np.add.at(total, cells, np.where(finite, values, 0.0))
        with np.errstate(invalid='ignore', divide='ignore'):
            result = total / count
    else:
        result = np.full(shape, -np.inf if how == 'max' else np.inf)
        (np.fmax if how == 'max' else np.fmin).at(result, cells, values)
    result[count == 0] = np.nan
    return result


def map_data(columns, spec, outputs, grid):
    """MapData of rows (columns: {name: list}) for spec (file.MapSpec); grid: the sweep was
    sampled on a grid (cells) rather than at random (points)."""
    rows = _selected(columns, spec)
    x = [columns[spec.x][i] for i in rows]
    y = [columns[spec.y][i] for i in rows]
    values = {name: _floats(columns[name])[rows] for name in outputs}
    if not grid:
        return MapData(spec.x, spec.y, False, np.array(x), np.array(y), values, len(rows))
    x_values, y_values = sorted(set(x)), sorted(set(y))
    x_index = {v: i for i, v in enumerate(x_values)}
    y_index = {v: i for i, v in enumerate(y_values)}
    cells = (np.array([y_index[v] for v in y], dtype=int), np.array([x_index[v] for v in x], dtype=int))
    shape = (len(y_values), len(x_values))
    return MapData(spec.x, spec.y, True, np.array(x_values), np.array(y_values),
                   {name: _aggregate(cells, v, shape, spec.aggregate) for name, v in values.items()},
                   len(rows))


def _text(value):
    return f'{value:g}' if isinstance(value, (float, np.floating)) else str(value)


def _runs(values, inside):
    """'a-b, c' for the runs of consecutive values inside."""
    runs, start = [], None
    for i, flag in enumerate(list(inside) + [False]):
        if flag and start is None:
            start = i
        elif not flag and start is not None:
            first, last = values[start], values[i - 1]
            runs.append(_text(first) if start == i - 1 else f'{_text(first)}-{_text(last)}')
            start = None
    return ', '.join(runs) or 'none'


def region_lines(data, spec):
    """The operating region of data under spec.limits as lines of text (ranges)."""
    limits = ', '.join(f'{name} <= {limit:g}' for name, limit in spec.limits.items())
    inside = data.region(spec.limits)
    where = ', '.join(f'{k} = {_text(v)}' for k, v in (spec.fixed or {}).items())
    if not data.grid:
        over = 'each point' + (f', {where}' if where else '')
        head = f'operating region ({limits}; {over}): {int(inside.sum())} of {inside.size} points'
        if not inside.any():
            return [head]
        spans = [f'{name} {_text(values[inside].min())}-{_text(values[inside].max())}'
                 for name, values in ((data.x, data.x_values), (data.y, data.y_values))]
        return [head, '  inside points span ' + ', '.join(spans) + ' (the region need not be a box)']
    over = f'{spec.aggregate} over the other axes' + (f', {where}' if where else '')
    lines = [f'operating region ({limits}; {over}): {int(inside.sum())} of {inside.size} '
             f'({data.y}, {data.x}) cells']
    for j, y in enumerate(data.y_values):
        lines.append(f'  {data.y} = {_text(y)}: {data.x} {_runs(data.x_values, inside[j])}')
    if inside.any():
        columns, rows = inside.any(axis=0), inside.any(axis=1)
        lines.append(f'  overall: {data.x} {_runs(data.x_values, columns)}; '
                     f'{data.y} {_runs(data.y_values, rows)}')
    return lines
