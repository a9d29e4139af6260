"""Interpolation of a sampled signal: the played value is a pure function of (samples, t).

Times are non-decreasing; two samples at one time make a step, and at the step time the
value is the later sample's (right-continuous). Before the first sample the first value
holds, after the last sample the last value holds.
"""
from bisect import bisect_right
import math

import numpy as np

INTERPOLATIONS = ('linear', 'previous')


def interpolate(times_s, values, t_s, mode='linear'):
    """Values at times ``t_s`` (ndarray of any shape, finite) [s].

    mode 'linear': straight line between neighbouring samples; 'previous': zero-order hold
    of the last sample at or before t. Returns an ndarray of the shape of ``t_s``.
    """
    t = np.asarray(t_s, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ValueError('profile times t_s must be finite')
    last = times_s.size - 1
    i = np.clip(np.searchsorted(times_s, t, side='right') - 1, 0, last)   # last sample <= t
    if mode == 'previous':
        return values[i]
    j = np.minimum(i + 1, last)
    span = times_s[j] - times_s[i]
    with np.errstate(divide='ignore', invalid='ignore'):
        fraction = np.where(span > 0.0, (t - times_s[i]) / np.where(span > 0.0, span, 1.0), 0.0)
    fraction = np.clip(fraction, 0.0, 1.0)
    return values[i] + fraction * (values[j] - values[i])


def interpolate_scalar(times_s, values, t_s, mode='linear'):
    """interpolate() at one time t_s [s] with Python floats (times_s, values: lists): the same
    IEEE arithmetic as the array version, so the same bits, at a tenth of its cost (the
    profile player calls it once per period)."""
    if not math.isfinite(t_s):
        raise ValueError('profile times t_s must be finite')
    last = len(times_s) - 1
    i = min(max(bisect_right(times_s, t_s) - 1, 0), last)
    if mode == 'previous':
        return values[i]
    j = min(i + 1, last)
    span = times_s[j] - times_s[i]
    fraction = min(max((t_s - times_s[i]) / span, 0.0), 1.0) if span > 0.0 else 0.0
    return values[i] + fraction * (values[j] - values[i])
