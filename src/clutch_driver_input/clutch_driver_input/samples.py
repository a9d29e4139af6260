"""The sample table of a profile: time [s] and one signal, read from CSV and checked."""
from dataclasses import dataclass

import numpy as np

from clutch_driver_input.checks import check_clamp_load, check_pedal_position, check_times
from clutch_driver_input.limits import MAX_CSV_BYTES, MAX_SAMPLES
from clutch_driver_input.table import read_csv_table, read_text

CLAMP_LOAD = 'clamp_load'           # signal commanded directly [N]
PEDAL_POSITION = 'pedal_position'   # signal mapped through a pedal curve [1]
PROFILE_COLUMN_SETS = ((('time', 's'), (CLAMP_LOAD, 'N')),
                       (('time', 's'), (PEDAL_POSITION, '1')))
OPEN_CLUTCH = {CLAMP_LOAD: 0.0, PEDAL_POSITION: 1.0}   # signal value of a released clutch


@dataclass(frozen=True)
class Samples:
    """``times_s``, ``values`` (unit of ``signal``) and source ``lines``: ndarrays of shape (n,)."""

    path: str
    signal: str
    times_s: np.ndarray
    values: np.ndarray
    lines: np.ndarray


def check_samples(samples):
    """ProfileError at the first sample that breaks the rules of time or signal range."""
    check_times(samples.path, samples.times_s, samples.lines)
    if samples.signal == CLAMP_LOAD:
        check_clamp_load(samples.path, samples.values, samples.lines)
    else:
        check_pedal_position(samples.path, samples.values, samples.lines)
    return samples


def read_csv_samples(path):
    """Samples of a CSV profile (header ``time [s],clamp_load [N]`` or ``time [s],pedal_position [1]``)."""
    table = read_csv_table(path, read_text(path, MAX_CSV_BYTES), PROFILE_COLUMN_SETS, MAX_SAMPLES)
    signal = CLAMP_LOAD if CLAMP_LOAD in table.values else PEDAL_POSITION
    return check_samples(Samples(path=str(path), signal=signal, times_s=table.values['time'],
                                 values=table.values[signal], lines=table.lines))
