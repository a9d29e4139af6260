"""Engagement metrics of a run: lock-up, stick-slip, judder, heat, speed (no rclpy).

They are computed from a Series, per-topic columns of the driveline state, the clutch
contact and the clutch temperatures over time [s]; clutch_bag.engagement reads one from a
bag, clutch_bringup.coupled_metrics builds the same from an offline run, so a bag and the
simulation it came from are measured by the same code.

Definitions (also in ``inspect report --help`` and the README):

- lock-up time [s]: the time of every clutch contact whose ``state`` becomes LOCKED
  coming from SLIPPING_FORWARD or SLIPPING_BACKWARD; the *final* lock-up is the last one.
- stick-slip transitions: the number of ``state`` changes between LOCKED and either
  SLIPPING_* state (in both directions). A clean engagement has exactly one.
- judder index [rad/s^2]: RMS of the clutch-disc angular acceleration (the coordinate
  ``clutch_disc``), band-passed to 5-20 Hz (4th-order Butterworth, zero phase), over the
  ``JUDDER_WINDOW_S`` = 0.25 s before the final lock-up (before the end when it never
  locks). The band holds the 12.9 Hz slip-phase mode that the new lining's negative mu-v
  slope destabilises.
- energy balance [J]: the thermal network's heat_generated against heat_stored +
  heat_convected + heat_conducted_out; the residual is generated - (stored + convected +
  conducted out).

Memory: a few float64 per message (about 100 bytes per period).
"""
from array import array
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .friction import FrictionMode

LOCKED = int(FrictionMode.LOCKED)
SLIPPING = (int(FrictionMode.SLIPPING_FORWARD), int(FrictionMode.SLIPPING_BACKWARD))
DISC = 'clutch_disc'
FLYWHEEL = 'flywheel'
JUDDER_BAND_HZ = (5.0, 20.0)
JUDDER_WINDOW_S = 0.25
BODIES = ('disc', 'flywheel', 'pressure_plate')

#: the columns of a Series, per topic kind
SERIES_FIELDS = {
    'driveline_state': ('t', 'disc_angle', 'disc_speed', 'disc_acceleration',
                        'flywheel_speed', 'vehicle_speed'),
    'clutch_contact': ('t', 'state', 'friction_work', 'friction_torque', 'slip_speed'),
    'clutch_temperatures': ('t', 'disc', 'flywheel', 'pressure_plate', 'heat_generated',
                            'heat_stored', 'heat_convected', 'heat_conducted_out'),
}


@dataclass
class Series:
    """Per-topic columns (numpy arrays after :meth:`finish`), keyed as in SERIES_FIELDS."""

    columns: dict = field(default_factory=lambda: {
        topic: {name: array('d') for name in names} for topic, names in SERIES_FIELDS.items()})
    skipped: list = field(default_factory=list)     # one-line notes of what was skipped
    uses_log_time: bool = False

    def __getitem__(self, topic):
        return self.columns[topic]

    def count(self, topic):
        return len(self.columns[topic]['t'])

    def finish(self):
        for topic in self.columns.values():
            for name in topic:
                topic[name] = np.asarray(topic[name], dtype=float)
        return self


def lockup_times(t, state):
    """Stamps [s] where the state becomes LOCKED from a slipping state."""
    state = np.asarray(state).astype(int)
    previous, current = state[:-1], state[1:]
    into_lock = (current == LOCKED) & np.isin(previous, SLIPPING)
    return np.asarray(t)[1:][into_lock]


def stick_slip_transitions(state):
    """Number of state changes between LOCKED and a SLIPPING_* state (either direction)."""
    state = np.asarray(state).astype(int)
    previous, current = state[:-1], state[1:]
    lock_to_slip = (previous == LOCKED) & np.isin(current, SLIPPING)
    slip_to_lock = np.isin(previous, SLIPPING) & (current == LOCKED)
    return int(np.count_nonzero(lock_to_slip | slip_to_lock))


def judder_index(t, acceleration, t_end, window_s=JUDDER_WINDOW_S, band_hz=JUDDER_BAND_HZ):
    """RMS [rad/s²] of ``acceleration`` band-passed to ``band_hz`` over (t_end − window_s, t_end].

    The filter runs over the whole record (zero phase) and the window is cut afterwards, so
    the window edges are not filter transients. None if the record is too short or too
    coarse (the band's upper edge must be below 0.8 × Nyquist).
    """
    t, acceleration = np.asarray(t), np.asarray(acceleration)
    if len(t) < 32:
        return None
    dt = float(np.median(np.diff(t)))
    if not dt > 0 or band_hz[1] >= 0.8 * 0.5 / dt:
        return None
    # scipy.signal is imported here, not with the module: it takes about 1 s, which every
    # `inspect` verb that computes no judder index (info, csv, recover) would pay
    from scipy.signal import sosfiltfilt
    sos = _band_pass(tuple(band_hz), 1.0 / dt)
    if len(t) <= 3 * 2 * len(sos) + 1:
        return None
    filtered = sosfiltfilt(sos, acceleration)
    window = (t > t_end - window_s) & (t <= t_end)
    if np.count_nonzero(window) < 2:
        return None
    return float(np.sqrt(np.mean(filtered[window] ** 2)))


@lru_cache(maxsize=16)
def _band_pass(band_hz, sample_rate_hz):
    """The 4th-order Butterworth band-pass of judder_index as second-order sections (designed
    once per band and rate: the design costs more than the filtering of a sweep point)."""
    from scipy.signal import butter
    sos = butter(4, band_hz, btype='bandpass', fs=sample_rate_hz, output='sos')
    return sos


def _last(column):
    return float(column[-1]) if len(column) else None


def report(series):
    """The engagement metrics of one bag's :class:`Series` as a flat dict (SI units)."""
    contact, state_t = series['clutch_contact'], series['clutch_contact']['t']
    drive, temps = series['driveline_state'], series['clutch_temperatures']
    locks = lockup_times(state_t, contact['state']) if len(state_t) else np.array([])
    final_lock = float(locks[-1]) if len(locks) else None
    result = {
        'duration_s': (float(state_t[-1] - state_t[0]) if len(state_t) > 1 else None),
        'lockup_times_s': [float(x) for x in locks],
        'final_lockup_s': final_lock,
        'stick_slip_transitions': (stick_slip_transitions(contact['state'])
                                   if len(state_t) else None),
        'judder_index_rad_s2': (judder_index(drive['t'], drive['disc_acceleration'],
                                             final_lock if final_lock is not None
                                             else float(drive['t'][-1]))
                                if len(drive['t']) else None),
        'friction_work_J': _last(contact['friction_work']),
        'final_vehicle_speed_m_s': _last(drive['vehicle_speed']),
    }
    for body in BODIES:
        result[f'peak_{body}_temperature_C'] = (float(np.max(temps[body]))
                                                if len(temps[body]) else None)
        result[f'final_{body}_temperature_C'] = _last(temps[body])
    for name in ('heat_generated', 'heat_stored', 'heat_convected', 'heat_conducted_out'):
        result[f'{name}_J'] = _last(temps[name])
    if len(temps['t']):
        result['energy_balance_residual_J'] = (
            result['heat_generated_J'] - result['heat_stored_J'] - result['heat_convected_J']
            - result['heat_conducted_out_J'])
    else:
        result['energy_balance_residual_J'] = None
    return result


def _format(value):
    if value is None:
        return 'n/a'
    if isinstance(value, list):
        return ', '.join(f'{v:.4f}' for v in value) if value else 'none'
    if isinstance(value, int):
        return str(value)
    return f'{value:.6g}'


def format_reports(reports, labels):
    """Reports side by side as text, one row per metric."""
    width = max(len(k) for k in reports[0])
    columns = [max(len(label), 12) for label in labels]
    lines = [' ' * width + '  ' + '  '.join(lab.rjust(w) for lab, w in zip(labels, columns))]
    for key in reports[0]:
        cells = [_format(r.get(key)).rjust(w) for r, w in zip(reports, columns)]
        lines.append(key.ljust(width) + '  ' + '  '.join(cells))
    return '\n'.join(lines)
