"""Consecutive engagements: one engagement's samples repeated as a cycle.

One cycle is: **engage** (the profile's samples, which start at 0 s and end at T),
**hold** the last value for ``hold_s``, **release** linearly to the open clutch (0 N, or
pedal 1) over ``release_s``, then **dwell** with the clutch open for ``dwell_s`` (the time
the powertrain is given to re-synchronise: engine back to idle, slip re-established,
before the next engagement starts). Cycle period P = T + hold_s + release_s + dwell_s;
cycle k occupies [k·P, (k+1)·P); after the last cycle the clutch stays open. The next
engagement starts with a step from the open clutch to its first sample.
"""
from dataclasses import dataclass

import numpy as np

from clutch_driver_input.errors import ProfileError
from clutch_driver_input.limits import MAX_REPEAT_COUNT, MAX_SAMPLES
from clutch_driver_input.samples import OPEN_CLUTCH, Samples, check_samples


@dataclass(frozen=True)
class Repeat:
    """count [-] >= 1, hold_s >= 0, release_s > 0, dwell_s > 0 [s]; ``path`` and ``line``
    where it was given (for error messages)."""

    count: int
    hold_s: float
    release_s: float
    dwell_s: float
    path: str = '<repeat>'
    line: int = 1

    def check(self):
        path = self.path
        if not 1 <= self.count <= MAX_REPEAT_COUNT:
            raise ProfileError(path, self.line, f'repeat count {self.count} is outside 1..{MAX_REPEAT_COUNT}')
        if self.hold_s < 0.0 or self.release_s <= 0.0 or self.dwell_s <= 0.0:
            raise ProfileError(path, self.line, 'repeat needs hold [s] >= 0, release [s] > 0 and '
                               f'dwell [s] > 0 (got {self.hold_s:g}, {self.release_s:g}, {self.dwell_s:g})')


def expand(samples, repeat):
    """Samples of ``repeat.count`` consecutive cycles of ``samples`` (see module docstring)."""
    repeat.check()
    if samples.times_s[0] != 0.0:
        raise ProfileError(samples.path, samples.lines[0], 'a repeated engagement must start at time 0 s '
                           f'(starts at {samples.times_s[0]:g} s)')
    end = samples.times_s[-1]
    last, open_value = samples.values[-1], OPEN_CLUTCH[samples.signal]
    tail_t = [end + repeat.hold_s] if repeat.hold_s > 0.0 else []
    tail_t += [end + repeat.hold_s + repeat.release_s, end + repeat.hold_s + repeat.release_s + repeat.dwell_s]
    tail_v = [last] * (len(tail_t) - 2) + [open_value, open_value]
    cycle_t = np.concatenate([samples.times_s, tail_t])
    cycle_v = np.concatenate([samples.values, tail_v])
    cycle_lines = np.concatenate([samples.lines, [samples.lines[-1]] * len(tail_t)])
    if cycle_t.size * repeat.count > MAX_SAMPLES:
        raise ProfileError(repeat.path, repeat.line, f'{repeat.count} repeats of {cycle_t.size} samples '
                           f'exceed the limit of {MAX_SAMPLES} samples')
    starts_s = np.arange(repeat.count + 1) * cycle_t[-1]       # k·P, computed once for every k
    times_s = (np.tile(cycle_t, repeat.count) + np.repeat(starts_s[:-1], cycle_t.size)).reshape(repeat.count, -1)
    times_s[:, -1] = starts_s[1:]          # the dwell ends exactly where the next cycle starts
    return check_samples(Samples(path=samples.path, signal=samples.signal, times_s=times_s.ravel(),
                                 values=np.tile(cycle_v, repeat.count),
                                 lines=np.tile(cycle_lines, repeat.count)))
