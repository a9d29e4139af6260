"""Reading profile files into checked samples (CSV tables, the YAML form) and pedal-curve
files into a PedalCurve.

The one reading path of a profile (``profiles.load_profile`` calls it): the file's text
(size-limited, UTF-8) -> a CSV table with a unit header or a YAML description -> the
``Samples`` checked by ``validation``. Every problem is a ProfileError naming file and line.

CSV (the same format for profiles and pedal curves)::

    # comment lines start with '#', blank lines are ignored
    time [s],clamp_load [N]
    0.0,400
    0.5,10000

Exactly one header line (the first line that is not a comment), then one row of
comma-separated finite numbers per line. Column order is free; the header must name one
of the column sets the caller accepts, each with its exact unit. A profile's header is
``time [s],clamp_load [N]`` or ``time [s],pedal_position [1]``, optionally with the driver
channels ``engine_torque_demand [N m]`` and ``brake_torque [N m]`` (NaN = not commanded).

YAML: samples (inline, or a CSV file beside it) plus options::

    description: one engagement of Fig. 2, repeated as in Fig. 8   # optional, free text
    source: where the numbers come from                            # optional, free text
    interpolation: linear              # or 'previous' (zero-order hold); default linear
    samples_file: gkinis2019_fig2.csv  # a CSV profile, relative to this file ...
    columns: ['time [s]', 'clamp_load [N]']  # ... or inline samples: the CSV header's columns
                                          #     (quoted: [ ] inside [ ] is YAML syntax)
    samples:                              #     and one [time, value] pair per sample
      - [0.0, 400]
      - [0.5, 10000]
    pedal_curve: diaphragm_spring_10kN  # pedal profiles only: shipped curve name or CSV path
    repeat:                             # optional: consecutive engagements (see repeat.py)
      count: 20
      hold [s]: 0.0
      release [s]: 0.1
      dwell [s]: 0.9
      between:                          # optional: driver channels from release to dwell end
        engine_torque_demand [N m]: -40.0
        brake_torque [N m]: 8000.0

Samples may carry the optional driver channels as columns too ('engine_torque_demand [N m]',
'brake_torque [N m]'; NaN or absent = not commanded).

Errors (unknown keys, wrong types, YAML syntax) are ProfileErrors naming the line.
"""
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from clutch_driver_input.interpolation import INTERPOLATIONS
from clutch_driver_input.pedal_curve import PEDAL_CURVE_COLUMNS, PedalCurve, shipped_pedal_curve
from clutch_driver_input.repeat import Repeat
from clutch_driver_input.validation import (
    CLAMP_LOAD, DRIVER_CHANNELS, MAX_CSV_BYTES, MAX_SAMPLES, MAX_YAML_BYTES, PEDAL_POSITION,
    PROFILE_COLUMN_SETS, ProfileError, Samples, check_clamp_load, check_pedal_position,
    check_samples, first_violation)

# ---- text and CSV tables ------------------------------------------------------------
_HEADER_CELL = re.compile(r'^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*$')


@dataclass(frozen=True)
class Table:
    """Columns of a CSV file: ``values[name]`` is an ndarray of shape (n,), ``lines`` the
    1-based line number of each row (for error messages)."""

    values: dict
    lines: np.ndarray


def read_text(path, max_bytes):
    """The file's text, or ProfileError naming the line where it stops being readable."""
    try:
        with open(path, 'rb') as f:
            data = f.read(max_bytes + 1)
    except OSError as error:
        raise ProfileError(path, None, f'cannot read the file: {error.strerror or error}') from None
    if len(data) > max_bytes:
        line = data.count(b'\n', 0, max_bytes) + 1
        raise ProfileError(path, line, f'file exceeds the size limit of {max_bytes} bytes '
                           f'for this format (clutch_driver_input.validation)')
    try:
        return data.decode('utf-8')
    except UnicodeDecodeError as error:
        line = data.count(b'\n', 0, error.start) + 1
        raise ProfileError(path, line, f'not UTF-8 text (byte 0x{data[error.start]:02x}); '
                           'is this a profile file?') from None


def describe_columns(column_set):
    return ','.join(f'{name} [{unit}]' for name, unit in column_set)


def parse_header(path, line_number, line, column_sets, optional=()):
    """The column names of a header that names one of column_sets, plus any of the optional
    (name, unit) columns."""
    expected = ' or '.join(f"'{describe_columns(s)}'" for s in column_sets)
    if optional:
        expected += f", optionally with {describe_columns(optional)}"
    units = {name: unit for s in list(column_sets) + [optional] for name, unit in s}
    names = []
    for cell in line.split(','):
        match = _HEADER_CELL.match(cell)
        if match is None:
            raise ProfileError(path, line_number, f"header cell '{cell.strip()}' is not "
                               f"'name [unit]'; expected the header {expected}")
        name, unit = match.group(1), match.group(2)
        if name not in units:
            raise ProfileError(path, line_number, f"unknown column '{name}'; expected the header {expected}")
        if unit is None:
            raise ProfileError(path, line_number, f"column '{name}' has no unit; "
                               f"expected '{name} [{units[name]}]'")
        if unit.strip() != units[name]:
            raise ProfileError(path, line_number, f"column '{name}' in unknown unit [{unit}]; "
                               f"expected '{name} [{units[name]}]'")
        if name in names:
            raise ProfileError(path, line_number, f"column '{name}' appears twice")
        names.append(name)
    given = set(names) - {name for name, _ in optional}
    for column_set in column_sets:
        if given == {name for name, _ in column_set}:
            return names
    raise ProfileError(path, line_number, f"header '{line.strip()}' has the wrong columns; "
                       f"expected {expected}")


def parse_number(path, line_number, text, what):
    """A finite float from text, or ProfileError saying what the text was meant to be."""
    try:
        value = float(text)
    except ValueError:
        raise ProfileError(path, line_number, f"{what}: '{text.strip()[:40]}' is not a number") from None
    if not math.isfinite(value):
        raise ProfileError(path, line_number, f'{what} is {value}; values must be finite')
    return value


def read_csv_table(path, text, column_sets, max_rows, optional=()):
    """Parse CSV text into a Table whose header is one of ``column_sets`` (plus any of the
    ``optional`` (name, unit) columns).

    column_sets : sequence of tuples of (name, unit), e.g.
        ``[(('time', 's'), ('clamp_load', 'N')), (('time', 's'), ('pedal_position', '1'))]``.
    Raises ProfileError (file, line, problem) on the first problem found.
    """
    names = None
    rows = []
    lines = []
    for line_number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith('#'):
            continue
        if names is None:
            names = parse_header(path, line_number, line, column_sets, optional)
            header = stripped
            continue
        cells = line.split(',')
        if len(cells) != len(names):
            raise ProfileError(path, line_number, f'expected {len(names)} values '
                               f'({", ".join(names)}), found {len(cells)}')
        if len(rows) >= max_rows:
            raise ProfileError(path, line_number, f'more than {max_rows} samples (the limit '
                               'of clutch_driver_input.validation.MAX_SAMPLES)')
        rows.append([parse_number(path, line_number, cell, name) for cell, name in zip(cells, names)])
        lines.append(line_number)
    if names is None:
        raise ProfileError(path, 1, 'empty file: no header line such as '
                           f"'{describe_columns(column_sets[0])}'")
    if not rows:
        raise ProfileError(path, len(text.splitlines()) or 1, f"no samples after the header '{header}'")
    array = np.array(rows, dtype=float).reshape(len(rows), len(names))
    return Table(values={name: array[:, i].copy() for i, name in enumerate(names)},
                 lines=np.array(lines, dtype=np.int64))


# ---- CSV profiles ------------------------------------------------------------------
def read_csv_samples(path):
    """Samples of a CSV profile (header ``time [s],clamp_load [N]`` or ``time [s],pedal_position [1]``)."""
    table = read_csv_table(path, read_text(path, MAX_CSV_BYTES), PROFILE_COLUMN_SETS, MAX_SAMPLES,
                           optional=DRIVER_CHANNELS)
    signal = CLAMP_LOAD if CLAMP_LOAD in table.values else PEDAL_POSITION
    channels = {name: table.values[name] for name, _ in DRIVER_CHANNELS if name in table.values}
    return check_samples(Samples(path=str(path), signal=signal, times_s=table.values['time'],
                                 values=table.values[signal], lines=table.lines, channels=channels))


# ---- pedal curves ------------------------------------------------------------------
def load_pedal_curve(path):
    """Read and check a pedal-curve CSV; ProfileError names file, line and problem."""
    table = read_csv_table(path, read_text(path, MAX_CSV_BYTES), [PEDAL_CURVE_COLUMNS], MAX_SAMPLES)
    pedal, load, lines = table.values['pedal_position'], table.values['clamp_load'], table.lines
    check_pedal_position(path, pedal, lines)
    check_clamp_load(path, load, lines)
    if pedal.size < 2 or pedal[0] != 0.0 or pedal[-1] != 1.0:
        raise ProfileError(path, lines[-1], 'a pedal curve must run from pedal position 0 to 1 '
                           f'(found {pedal[0]:g} to {pedal[-1]:g})')
    i = first_violation(np.diff(pedal) <= 0.0)
    if i is not None:
        raise ProfileError(path, lines[i + 1], 'pedal positions must strictly increase')
    i = first_violation(np.diff(load) > 0.0)
    if i is not None:
        raise ProfileError(path, lines[i + 1], 'clamp load must not rise with pedal travel '
                           '(depressing the pedal unloads the diaphragm spring)')
    return PedalCurve(path=str(path), pedal_position=pedal, clamp_load_N=load)


# ---- YAML profiles -----------------------------------------------------------------
TOP_KEYS = ('description', 'source', 'interpolation', 'samples_file', 'columns', 'samples',
            'pedal_curve', 'repeat')
REPEAT_KEYS = ('count', 'hold [s]', 'release [s]', 'dwell [s]', 'between')
BETWEEN_KEYS = tuple(f'{name} [{unit}]' for name, unit in DRIVER_CHANNELS)


@dataclass(frozen=True)
class YamlProfile:
    """What a YAML profile file says, checked; ``repeat`` not yet applied."""

    samples: Samples
    interpolation: str
    pedal_curve_path: object   # Path, or None for the default curve
    description: str
    repeat: object             # Repeat or None


def _line(node):
    return node.start_mark.line + 1


def _compose(path, text):
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        raise ProfileError(path, mark.line + 1 if mark else 1,
                           f'YAML syntax error: {error.problem or error.context}') from None
    except yaml.YAMLError as error:   # ReaderError: a character YAML does not allow
        position = getattr(error, 'position', 0) or 0
        raise ProfileError(path, text.count('\n', 0, position) + 1, f'not a YAML text: {error}') from None
    except RecursionError:
        raise ProfileError(path, 1, 'YAML nested too deeply for a profile') from None


def _mapping(path, node, keys, what):
    """{key: value node} of a YAML mapping whose keys are all in ``keys``."""
    if not isinstance(node, yaml.MappingNode):
        raise ProfileError(path, _line(node), f'{what} must be a mapping with keys {", ".join(keys)}')
    result = {}
    for key_node, value_node in node.value:
        key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
        if key not in keys:
            raise ProfileError(path, _line(key_node), f"unknown key '{str(key)[:40]}' in {what}; "
                               f'expected one of: {", ".join(keys)}')
        if key in result:
            raise ProfileError(path, _line(key_node), f"key '{key}' given twice")
        result[key] = value_node
    return result


def _text(path, node, what):
    if not isinstance(node, yaml.ScalarNode):
        raise ProfileError(path, _line(node), f'{what} must be a single value')
    return node.value


def _number(path, node, what):
    return parse_number(path, _line(node), _text(path, node, what), what)


def _inline_samples(path, columns_node, samples_node):
    if not isinstance(columns_node, yaml.SequenceNode):
        raise ProfileError(path, _line(columns_node), "columns must be a list such as ['time [s]', 'clamp_load [N]']")
    cells = [_text(path, cell, 'a column name') for cell in columns_node.value]
    names = parse_header(path, _line(columns_node), ','.join(cells), PROFILE_COLUMN_SETS,
                         DRIVER_CHANNELS)
    if not isinstance(samples_node, yaml.SequenceNode) or not samples_node.value:
        raise ProfileError(path, _line(samples_node), 'samples must be a non-empty list of [time, value] pairs')
    if len(samples_node.value) > MAX_SAMPLES:
        raise ProfileError(path, _line(samples_node.value[MAX_SAMPLES]), f'more than {MAX_SAMPLES} samples')
    rows, lines = [], []
    for item in samples_node.value:
        if not isinstance(item, yaml.SequenceNode) or len(item.value) != len(names):
            raise ProfileError(path, _line(item), f'a sample is a list of {len(names)} numbers '
                               f'[{", ".join(cells)}]')
        rows.append([_number(path, cell, name) for cell, name in zip(item.value, names)])
        lines.append(_line(item))
    array = np.array(rows, dtype=float)
    signal = CLAMP_LOAD if CLAMP_LOAD in names else PEDAL_POSITION
    channels = {name: array[:, names.index(name)].copy() for name, _ in DRIVER_CHANNELS if name in names}
    return check_samples(Samples(path=str(path), signal=signal, times_s=array[:, names.index('time')].copy(),
                                 values=array[:, names.index(signal)].copy(), lines=np.array(lines),
                                 channels=channels))


def _repeat(path, node):
    fields = _mapping(path, node, REPEAT_KEYS, 'repeat')
    for key in ('count', 'release [s]', 'dwell [s]'):
        if key not in fields:
            raise ProfileError(path, _line(node), f"repeat needs '{key}'")
    count_text = _text(path, fields['count'], 'repeat count')
    if not count_text.strip().isdigit():
        raise ProfileError(path, _line(fields['count']), f"repeat count '{count_text[:40]}' is not a whole number")
    hold_s = _number(path, fields['hold [s]'], 'hold [s]') if 'hold [s]' in fields else 0.0
    between = {}
    if 'between' in fields:
        for key, value_node in _mapping(path, fields['between'], BETWEEN_KEYS, 'repeat: between').items():
            between[key.split(' [')[0]] = _number(path, value_node, key)
    repeat = Repeat(count=int(count_text), hold_s=hold_s,
                    release_s=_number(path, fields['release [s]'], 'release [s]'),
                    dwell_s=_number(path, fields['dwell [s]'], 'dwell [s]'), path=str(path), line=_line(node),
                    between=between)
    repeat.check()
    return repeat


def _beside(path, name):
    return Path(path).resolve().parent / name


def read_yaml_profile(path):
    """Parse and check a YAML profile; ProfileError names file, line and problem."""
    root = _compose(path, read_text(path, MAX_YAML_BYTES))
    if root is None:
        raise ProfileError(path, 1, 'empty file: a YAML profile needs samples_file or columns and samples')
    fields = _mapping(path, root, TOP_KEYS, 'a YAML profile')
    if 'samples_file' in fields:
        if 'samples' in fields or 'columns' in fields:
            raise ProfileError(path, _line(fields['samples_file']), 'give samples_file or samples, not both')
        name = _text(path, fields['samples_file'], 'samples_file')
        if not name.lower().endswith('.csv'):
            raise ProfileError(path, _line(fields['samples_file']), f"samples_file '{name[:60]}' must be a .csv file")
        samples = read_csv_samples(_beside(path, name))
    elif 'samples' in fields and 'columns' in fields:
        samples = _inline_samples(path, fields['columns'], fields['samples'])
    else:
        raise ProfileError(path, _line(root), 'a YAML profile needs samples_file, or columns and samples')
    interpolation = 'linear'
    if 'interpolation' in fields:
        interpolation = _text(path, fields['interpolation'], 'interpolation')
        if interpolation not in INTERPOLATIONS:
            raise ProfileError(path, _line(fields['interpolation']), f"interpolation '{interpolation[:40]}' "
                               f'is unknown; expected one of: {", ".join(INTERPOLATIONS)}')
    curve_path = None
    if 'pedal_curve' in fields:
        node = fields['pedal_curve']
        if samples.signal != PEDAL_POSITION:
            raise ProfileError(path, _line(node), 'pedal_curve applies only to pedal_position samples')
        curve = _text(path, node, 'pedal_curve')
        try:
            curve_path = _beside(path, curve) if curve.lower().endswith('.csv') else shipped_pedal_curve(curve)
        except ValueError as error:
            raise ProfileError(path, _line(node), str(error)) from None
    description = _text(path, fields['description'], 'description') if 'description' in fields else ''
    repeat = _repeat(path, fields['repeat']) if 'repeat' in fields else None
    return YamlProfile(samples=samples, interpolation=interpolation, pedal_curve_path=curve_path,
                       description=description, repeat=repeat)
