"""The sample table of a profile: time [s], one clutch signal and optional driver channels
(engine torque demand, service brake torque), read from CSV and checked."""
from dataclasses import dataclass, field

import numpy as np

from clutch_driver_input.table import read_csv_table, read_text
from clutch_driver_input.validation import (MAX_CSV_BYTES, MAX_SAMPLES, check_brake_torque,
                                            check_clamp_load, check_pedal_position, check_times)

CLAMP_LOAD = 'clamp_load'           # signal commanded directly [N]
PEDAL_POSITION = 'pedal_position'   # signal mapped through a pedal curve [1]
PROFILE_COLUMN_SETS = ((('time', 's'), (CLAMP_LOAD, 'N')),
                       (('time', 's'), (PEDAL_POSITION, '1')))
OPEN_CLUTCH = {CLAMP_LOAD: 0.0, PEDAL_POSITION: 1.0}   # signal value of a released clutch
#: optional columns beside the clutch signal: what the driver does with the engine and the
#: brake (ClampLoad.engine_torque_demand / brake_torque); NaN in a channel = not commanded
ENGINE_TORQUE_DEMAND = 'engine_torque_demand'   # [N m]
BRAKE_TORQUE = 'brake_torque'                   # [N m], >= 0
DRIVER_CHANNELS = ((ENGINE_TORQUE_DEMAND, 'N m'), (BRAKE_TORQUE, 'N m'))


@dataclass(frozen=True)
class Samples:
    """``times_s``, ``values`` (unit of ``signal``), the driver ``channels`` ({name: values},
    NaN = not commanded) and source ``lines``: ndarrays of shape (n,)."""

    path: str
    signal: str
    times_s: np.ndarray
    values: np.ndarray
    lines: np.ndarray
    channels: dict = field(default_factory=dict)


def check_samples(samples):
    """ProfileError at the first sample that breaks the rules of time or signal range."""
    check_times(samples.path, samples.times_s, samples.lines)
    if samples.signal == CLAMP_LOAD:
        check_clamp_load(samples.path, samples.values, samples.lines)
    else:
        check_pedal_position(samples.path, samples.values, samples.lines)
    if BRAKE_TORQUE in samples.channels:
        check_brake_torque(samples.path, samples.channels[BRAKE_TORQUE], samples.lines)
    return samples


def read_csv_samples(path):
    """Samples of a CSV profile (header ``time [s],clamp_load [N]`` or ``time [s],pedal_position [1]``)."""
    table = read_csv_table(path, read_text(path, MAX_CSV_BYTES), PROFILE_COLUMN_SETS, MAX_SAMPLES,
                           optional=DRIVER_CHANNELS)
    signal = CLAMP_LOAD if CLAMP_LOAD in table.values else PEDAL_POSITION
    channels = {name: table.values[name] for name, _ in DRIVER_CHANNELS if name in table.values}
    return check_samples(Samples(path=str(path), signal=signal, times_s=table.values['time'],
                                 values=table.values[signal], lines=table.lines, channels=channels))
