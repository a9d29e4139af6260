"""The YAML form of a profile: samples (inline, or a CSV file beside it) plus options.

::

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
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from clutch_driver_input.interpolation import INTERPOLATIONS
from clutch_driver_input.pedal_curve import shipped_pedal_curve
from clutch_driver_input.repeat import Repeat
from clutch_driver_input.samples import (
    CLAMP_LOAD, DRIVER_CHANNELS, PEDAL_POSITION, PROFILE_COLUMN_SETS, Samples, check_samples,
    read_csv_samples)
from clutch_driver_input.table import parse_header, parse_number, read_text
from clutch_driver_input.validation import MAX_SAMPLES, MAX_YAML_BYTES, ProfileError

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
