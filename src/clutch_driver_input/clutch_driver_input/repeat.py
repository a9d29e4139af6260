"""Consecutive engagements: one engagement's samples repeated as a cycle.

One cycle is: **engage** (the profile's samples, which start at 0 s and end at T),
**hold** the last value for ``hold_s``, **release** linearly to the open clutch (0 N, or
pedal 1) over ``release_s``, then **dwell** with the clutch open for ``dwell_s`` (the time
the powertrain is given to re-synchronise: engine back to idle, slip re-established,
before the next engagement starts). Cycle period P = T + hold_s + release_s + dwell_s;
cycle k occupies [k·P, (k+1)·P); after the last cycle the clutch stays open. The next
engagement starts with a step from the open clutch to its first sample. The driver
channels follow the samples through engage and hold; ``between`` ({channel: value}) sets
them from the start of the release to the end of the dwell (e.g. closed throttle and the
brake on, so that the vehicle stops and the engine returns to idle), as steps.
"""
from dataclasses import dataclass, field

import numpy as np

from clutch_driver_input.validation import (MAX_REPEAT_COUNT, MAX_SAMPLES, OPEN_CLUTCH, ProfileError,
                                            Samples, check_samples)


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
    between: dict = field(default_factory=dict)     # {channel name: value} release + dwell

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
    release_start = end + repeat.hold_s
    names = sorted(set(samples.channels) | set(repeat.between))
    n = samples.times_s.size
    channels = {name: samples.channels.get(name, np.full(n, np.nan)) for name in names}
    # the tail: (hold end,) release start again with the between-engagement channels (a
    # step, when there are any), release end, dwell end
    tail = [(release_start, last, 'engaged')] if repeat.hold_s > 0.0 else []
    if repeat.between:
        tail.append((release_start, last, 'between'))
    tail += [(release_start + repeat.release_s, open_value, 'between'),
             (release_start + repeat.release_s + repeat.dwell_s, open_value, 'between')]
    cycle_t = np.concatenate([samples.times_s, [t for t, _, _ in tail]])
    cycle_v = np.concatenate([samples.values, [v for _, v, _ in tail]])
    cycle_channels = {name: np.concatenate([values, [
        values[-1] if phase == 'engaged' or name not in repeat.between else repeat.between[name]
        for _, _, phase in tail]]) for name, values in channels.items()}
    cycle_lines = np.concatenate([samples.lines, [repeat.line if phase == 'between' else samples.lines[-1]
                                                  for _, _, phase in tail]])
    if cycle_t.size * repeat.count > MAX_SAMPLES:
        raise ProfileError(repeat.path, repeat.line, f'{repeat.count} repeats of {cycle_t.size} samples '
                           f'exceed the limit of {MAX_SAMPLES} samples')
    starts_s = np.arange(repeat.count + 1) * cycle_t[-1]       # k·P, computed once for every k
    times_s = (np.tile(cycle_t, repeat.count) + np.repeat(starts_s[:-1], cycle_t.size)).reshape(repeat.count, -1)
    times_s[:, -1] = starts_s[1:]          # the dwell ends exactly where the next cycle starts
    return check_samples(Samples(path=samples.path, signal=samples.signal, times_s=times_s.ravel(),
                                 values=np.tile(cycle_v, repeat.count),
                                 lines=np.tile(cycle_lines, repeat.count),
                                 channels={name: np.tile(values, repeat.count)
                                           for name, values in cycle_channels.items()}))
