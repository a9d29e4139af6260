"""Reading a numeric CSV table whose header names every column with its unit.

Format (the same for profiles and pedal curves)::

    # comment lines start with '#', blank lines are ignored
    time [s],clamp_load [N]
    0.0,400
    0.5,10000

Exactly one header line (the first line that is not a comment), then one row of
comma-separated finite numbers per line. Column order is free; the header must name one
of the column sets the caller accepts, each with its exact unit.
"""
import math
import re
from dataclasses import dataclass

import numpy as np

from clutch_driver_input.validation import ProfileError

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
                           f'for this format (see clutch_driver_input.limits)')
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
                               'of clutch_driver_input.limits.MAX_SAMPLES)')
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
