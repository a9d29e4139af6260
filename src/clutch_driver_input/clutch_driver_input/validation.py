"""What a profile file may hold: its limits, its samples and their checks, and the one
exception of the profile loader.

Documented limits of profile files: a file beyond them is rejected, never half-read.
1 MS at 1 kHz is 1000 s of input, far beyond a take-off; the limits exist so that a wrong
file (a log, a binary) fails fast with a clear message instead of exhausting memory.

The checks of sample columns are shared by profiles and pedal curves; each failure is a
ProfileError naming the file and the line.
"""
from dataclasses import dataclass, field

import numpy as np

MAX_CSV_BYTES = 16 * 1024 * 1024        # CSV profile / pedal curve file size [byte]
MAX_YAML_BYTES = 1024 * 1024            # YAML profile file size [byte] (PyYAML is slow; put long tables in CSV)
MAX_SAMPLES = 1_000_000                 # samples of one profile, after expanding repeats
MAX_REPEAT_COUNT = 10_000               # engagements in one repeated sequence
MAX_CLAMP_LOAD_N = 1.0e6                # sanity bound on a clamp load [N] (a typo guard, not a clutch limit)


class ProfileError(ValueError):
    """A profile or pedal-curve file that cannot be played.

    Attributes: ``path`` (the file as given), ``line`` (1-based line of the problem, or
    None when the file could not be read at all) and ``problem`` (what is wrong, in words).
    ``str(error)`` is ``"path:line: problem"``, the form compilers use, so editors jump to it.
    """

    def __init__(self, path, line, problem):
        self.path = str(path)
        self.line = line
        self.problem = problem
        where = self.path if line is None else f'{self.path}:{line}'
        super().__init__(f'{where}: {problem}')


def first_violation(bad):
    """Index of the first True in a boolean array, or None."""
    indices = np.flatnonzero(bad)
    return int(indices[0]) if indices.size else None


def check_times(path, times_s, lines):
    """Times must be >= 0 and must not decrease; two equal times make a step (the later
    sample holds from that time on), three or more equal times are an error."""
    i = first_violation(times_s < 0.0)
    if i is not None:
        raise ProfileError(path, lines[i], f'time {times_s[i]:g} s is negative; profile time starts at 0 s')
    i = first_violation(np.diff(times_s) < 0.0)
    if i is not None:
        raise ProfileError(path, lines[i + 1], f'time {times_s[i + 1]:g} s is earlier than '
                           f'{times_s[i]:g} s on line {lines[i]}; time must not decrease')
    i = first_violation((times_s[2:] == times_s[1:-1]) & (times_s[1:-1] == times_s[:-2]))
    if i is not None:
        raise ProfileError(path, lines[i + 2], f'three samples at time {times_s[i]:g} s; '
                           'a step takes exactly two samples at one time')


def check_clamp_load(path, clamp_load_N, lines):
    i = first_violation(clamp_load_N < 0.0)
    if i is not None:
        raise ProfileError(path, lines[i], f'negative clamp load {clamp_load_N[i]:g} N; '
                           'clamp load must be >= 0 N (0 N = clutch open)')
    i = first_violation(clamp_load_N > MAX_CLAMP_LOAD_N)
    if i is not None:
        raise ProfileError(path, lines[i], f'clamp load {clamp_load_N[i]:g} N is above the '
                           f'sanity limit of {MAX_CLAMP_LOAD_N:g} N (is the unit right?)')


def check_pedal_position(path, pedal_position, lines):
    i = first_violation((pedal_position < 0.0) | (pedal_position > 1.0))
    if i is not None:
        raise ProfileError(path, lines[i], f'pedal position {pedal_position[i]:g} is outside '
                           '[0, 1] (0 = released, 1 = fully depressed)')


def check_brake_torque(path, brake_torque_Nm, lines):
    """A brake torque is >= 0 (NaN: not commanded)."""
    i = first_violation(brake_torque_Nm < 0.0)
    if i is not None:
        raise ProfileError(path, lines[i], f'negative brake torque {brake_torque_Nm[i]:g} N m; '
                           'a brake torque is >= 0 N m (0 = no braking)')


# ---- the samples of a profile -------------------------------------------------------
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
