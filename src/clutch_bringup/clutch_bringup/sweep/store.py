"""A sweep's results directory: every finished point on disk at once, so that a killed sweep
resumes without losing or redoing one.

Layout of DIR::

    sweep.json          what the rows belong to: the sweep file, its fingerprint, sampling,
                        axes, outputs and map (what `sweep map` needs without the file)
    sweep.yaml          a copy of the sweep file as run
    parts/point-<n>.parquet   the rows of finished points (a Dask task's, from point n on;
                        one in --serial), written whole or not at all
    results.parquet     every row in point order (written when the run ends or is stopped)
    results.csv         the same as CSV (--csv)

A part is written to a temporary name in parts/, flushed to disk (fsync) and then renamed
to its final name (atomic on POSIX): a sweep killed at any instant leaves only complete
parts under the final names and at most a temporary file, which is ignored and removed.
The points done are the rows of results.parquet and the parts; consolidation merges the
parts into results.parquet (atomically, the same way) and then removes them.

Columns: point (int64), one per axis (float64, bool or string), one per output (float64;
stick_slip_transitions int64), error (string, '' for a point that ran), wall_time_s
(float64). A missing output (no lock-up, a failed point) is null.
"""
import dataclasses
import json
import os
import re
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq

from clutch_bringup.sweep.axes import BOOL_KEYS, TEXT_KEYS

PART = re.compile(r'point-(\d+)\.parquet')
INTEGER_OUTPUTS = ('stick_slip_transitions',)
MANIFEST = 'sweep.json'


class StoreError(RuntimeError):
    """A results directory that does not fit the sweep (message for the user)."""


def _axis_type(axis):
    if axis.name in BOOL_KEYS:
        return pa.bool_()
    return pa.string() if axis.name in TEXT_KEYS else pa.float64()


def schema(sweep):
    """The pyarrow schema of the sweep's rows (module doc)."""
    columns = [('point', pa.int64())] + [(axis.name, _axis_type(axis)) for axis in sweep.axes]
    columns += [(name, pa.int64() if name in INTEGER_OUTPUTS else pa.float64()) for name in sweep.outputs]
    return pa.schema(columns + [('error', pa.string()), ('wall_time_s', pa.float64())])


def read_manifest(directory):
    """The sweep.json of a results directory as a dict (StoreError if there is none)."""
    path = Path(directory) / MANIFEST
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise StoreError(f'{directory}: not a sweep results directory (no {MANIFEST})') from None
    except (OSError, ValueError) as error:
        raise StoreError(f'{path}: unreadable ({error})') from None


def _part_paths(directory):
    parts = Path(directory) / 'parts'
    return sorted(p for p in parts.glob('point-*.parquet') if PART.fullmatch(p.name))


def read_rows(directory):
    """Every row on disk (results.parquet and the parts) as a pyarrow Table in point order,
    each point once (a part merged just before a crash is also in results.parquet)."""
    directory = Path(directory)
    tables = [pq.read_table(p) for p in _part_paths(directory)]
    if (directory / 'results.parquet').exists():
        tables.append(pq.read_table(directory / 'results.parquet'))
    if not tables:
        return None
    table = pa.concat_tables(tables).sort_by('point')
    points = table['point'].to_pylist()
    return table.take([i for i, point in enumerate(points) if i == 0 or points[i - 1] != point])


def _fsync_directory(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_atomically(table, path, write):
    """write(table, temporary path), fsync it, rename it to path, fsync the directory."""
    temporary = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    write(table, temporary)
    with open(temporary, 'rb') as f:
        os.fsync(f.fileno())
    os.replace(temporary, path)
    _fsync_directory(path.parent)


class SweepStore:
    """The results directory of one sweep (module doc)."""

    def __init__(self, directory, sweep):
        self.directory = Path(directory)
        self.parts = self.directory / 'parts'
        self.results = self.directory / 'results.parquet'
        self.sweep = sweep
        self.schema = schema(sweep)

    def open(self, resume):
        """Create the directory, or (resume) check it holds this sweep's rows; returns the
        set of point numbers done. Without resume a directory with rows is refused (one of
        this sweep without a row yet, e.g. after an unreachable scheduler, is taken over)."""
        manifest = self.directory / MANIFEST
        if manifest.exists():
            same = read_manifest(self.directory).get('fingerprint') == self.sweep.fingerprint()
            if not resume and not (same and not self.done()):
                raise StoreError(f'{self.directory} already holds a sweep: add --resume to continue it, '
                                 'or choose another --output')
            if not same:
                raise StoreError(f'{self.directory} holds another sweep (its points, outputs or base run '
                                 f'differ from {self.sweep.path.name}): resume it with the file it was '
                                 'started with, or choose another --output')
        elif self.directory.exists() and any(self.directory.iterdir()):
            raise StoreError(f'{self.directory} exists and is not a sweep results directory')
        self.parts.mkdir(parents=True, exist_ok=True)
        for leftover in self.parts.glob('.*.tmp'):       # a part being written when killed
            leftover.unlink()
        if not manifest.exists():
            shutil.copyfile(self.sweep.path, self.directory / 'sweep.yaml')
            sweep = self.sweep
            text = json.dumps({
                'sweep': str(sweep.path), 'fingerprint': sweep.fingerprint(), 'sampling': sweep.sampling,
                'points': len(sweep.point_values()), 'axes': [axis.name for axis in sweep.axes],
                'outputs': list(sweep.outputs),
                'map': dataclasses.asdict(sweep.map) if sweep.map else None}, indent=2)
            _write_atomically(text, manifest, lambda t, p: p.write_text(t))
        return self.done()

    def done(self):
        """Point numbers with a row on disk."""
        done = set()
        for path in [*_part_paths(self.directory), self.results]:
            if path.exists():
                done.update(pq.read_table(path, columns=['point'])['point'].to_pylist())
        return done

    def write(self, rows):
        """Finished points' rows (a list: one task's), durably, as one part (module doc): a
        part per task, not per row, costs the sweep process 1.7 ms of CPU (two fsyncs and
        a parquet file) per task instead of per point."""
        table = pa.Table.from_pylist(rows, schema=self.schema)
        _write_atomically(table, self.parts / f"point-{rows[0]['point']:07d}.parquet", pq.write_table)

    def consolidate(self, csv=False):
        """Merge the parts into results.parquet (and write results.csv); returns the Table."""
        parts = _part_paths(self.directory)
        table = read_rows(self.directory)
        if table is None:
            table = self.schema.empty_table()
        _write_atomically(table, self.results, pq.write_table)
        if csv:
            _write_atomically(table, self.directory / 'results.csv', pa_csv.write_csv)
        for part in parts:
            part.unlink()
        return table
