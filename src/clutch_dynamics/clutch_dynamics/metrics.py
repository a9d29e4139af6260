"""Engagement metrics computed from a time series (offline runs and recorded logs alike).

Judder index (take-up judder is a 5-20 Hz torsional oscillation near full engagement,
paper Section 1): the RMS of the clutch-disc angular acceleration band-passed to
5-20 Hz (4th-order Butterworth, zero phase) over the window [t_lock - 0.3 s,
t_lock + 0.1 s] around the first lock-up, in rad/s^2. Without a lock-up, the window is
the last 0.4 s of the series.
"""
import numpy as np
from scipy.signal import butter, sosfiltfilt

JUDDER_BAND_HZ = (5.0, 20.0)
JUDDER_WINDOW_S = (-0.3, 0.1)
LOCKED = 2


def first_lock_time(t, mode):
    """Time [s] of the first sample in LOCKED mode, or NaN."""
    locked = np.flatnonzero(np.asarray(mode) == LOCKED)
    return float(np.asarray(t)[locked[0]]) if locked.size else float('nan')


def stick_slip_transitions(mode):
    """Number of changes between LOCKED and a slipping mode (both directions)."""
    locked = np.asarray(mode) == LOCKED
    return int(np.count_nonzero(locked[1:] != locked[:-1]))


def judder_index(t, disc_acceleration, mode):
    """RMS [rad/s^2] of the 5-20 Hz band of the disc acceleration around lock-up (module doc).

    t: shape (n,) uniformly sampled [s]; disc_acceleration: shape (n,) [rad/s^2];
    mode: shape (n,) friction modes (2 = LOCKED).
    """
    t = np.asarray(t, dtype=float)
    acc = np.asarray(disc_acceleration, dtype=float)
    dt = float(np.median(np.diff(t)))
    fs = 1.0 / dt
    if t.size < 64 or fs <= 2 * JUDDER_BAND_HZ[1]:
        raise ValueError('judder index needs >= 64 samples at > 40 Hz')
    sos = butter(4, JUDDER_BAND_HZ, btype='band', fs=fs, output='sos')
    band = sosfiltfilt(sos, acc)
    t_lock = first_lock_time(t, mode)
    if np.isnan(t_lock):
        window = t >= t[-1] - (JUDDER_WINDOW_S[1] - JUDDER_WINDOW_S[0])
    else:
        window = (t >= t_lock + JUDDER_WINDOW_S[0]) & (t <= t_lock + JUDDER_WINDOW_S[1])
    return float(np.sqrt(np.mean(band[window] ** 2)))
