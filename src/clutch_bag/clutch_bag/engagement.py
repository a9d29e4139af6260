"""Engagement metrics of a clutch-hil bag: lock-up, stick–slip, judder, heat, speed.

Time base: the header stamps, from the run's t = 0 (the stamp of its first
driveline_state, the initial state) [s]: simulated time for a lockstep bag, the system
clock minus the start for a realtime one; a bag whose stamps are all zero falls back to
the log (receive) time. One suite per report: a bag holding the suite topics of several
namespaces (two rigs) is refused unless one is chosen (`namespace`).

Definitions (also in ``inspect report --help`` and the README):

- lock-up time [s]: the stamp of every ClutchContact whose ``state`` becomes LOCKED
  coming from SLIPPING_FORWARD or SLIPPING_BACKWARD; the *final* lock-up is the last one.
- stick–slip transitions: the number of ``state`` changes between LOCKED and either
  SLIPPING_* state (in both directions). A clean engagement has exactly one.
- judder index [rad/s²]: RMS of the clutch-disc angular acceleration
  (DrivelineState.angular_acceleration of the coordinate ``clutch_disc``), band-passed to
  5–20 Hz (4th-order Butterworth, zero phase), over the ``JUDDER_WINDOW_S`` = 0.25 s
  before the final lock-up (before the end of the bag when it never locks). The band holds
  the ≈ 12.9 Hz slip-phase mode that the new lining's negative μ–v slope destabilises.
- energy balance [J]: friction work (ClutchContact.friction_work, last value) against the
  thermal network's heat_generated = heat_stored + heat_convected + heat_conducted_out;
  the residual is generated − (stored + convected + conducted out).

Memory: the series kept are a few float64 per message (about 100 bytes per period),
not the messages. No rclpy here.
"""
from array import array
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import butter, sosfiltfilt

from clutch_bag.bag_reader import BagReader, DecodeError, MessageDecoder

STATE_OPEN, STATE_SLIPPING_FORWARD, STATE_LOCKED, STATE_SLIPPING_BACKWARD = 0, 1, 2, 3
SLIPPING = (STATE_SLIPPING_FORWARD, STATE_SLIPPING_BACKWARD)
DISC = 'clutch_disc'
FLYWHEEL = 'flywheel'
JUDDER_BAND_HZ = (5.0, 20.0)
JUDDER_WINDOW_S = 0.25
BODIES = ('disc', 'flywheel', 'pressure_plate')

_FIELDS = {
    'driveline_state': ('t', 'disc_angle', 'disc_speed', 'disc_acceleration',
                        'flywheel_speed', 'vehicle_speed'),
    'clutch_contact': ('t', 'state', 'friction_work', 'friction_torque', 'slip_speed'),
    'clutch_temperatures': ('t', 'disc', 'flywheel', 'pressure_plate', 'heat_generated',
                            'heat_stored', 'heat_convected', 'heat_conducted_out'),
}
TYPES = {'clutch_msgs/msg/DrivelineState': 'driveline_state',
         'clutch_msgs/msg/ClutchContact': 'clutch_contact',
         'clutch_msgs/msg/ClutchTemperatures': 'clutch_temperatures'}


@dataclass
class Series:
    """Per-topic columns (numpy arrays after :meth:`finish`), keyed as in _FIELDS."""

    columns: dict = field(default_factory=lambda: {
        topic: {name: array('d') for name in names} for topic, names in _FIELDS.items()})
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


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _append(columns, values):
    for name, value in zip(columns, values):
        columns[name].append(float(value))


def _coordinate(names, wanted, topic_skips):
    try:
        return list(names).index(wanted)
    except ValueError:
        topic_skips.add(f'driveline_state has no coordinate named {wanted!r}')
        return None


class AmbiguousBag(ValueError):
    """A bag with the suite topics of several namespaces and none chosen (one line)."""


def choose_namespace(bag, found, namespace):
    """The namespace to report on ('' = the root): the one given (normalised), or the bag's
    only one; AmbiguousBag otherwise."""
    if namespace is not None:
        wanted = '/' + namespace.strip('/') if namespace.strip('/') else ''
        if wanted not in found:
            raise AmbiguousBag(f'{bag}: no suite topics in namespace {wanted or "/"!r} '
                               f"(found: {', '.join(n or '/' for n in sorted(found)) or 'none'})")
        return wanted
    if len(found) > 1:
        raise AmbiguousBag(f"{bag}: the bag holds the suites of {', '.join(n or '/' for n in sorted(found))}; "
                           'choose one with --namespace')
    return next(iter(found), '')


def collect(bag, progress=True, namespace=None):
    """Stream ``bag`` once and keep the columns the report and the plots need (of the suite
    in `namespace`, or of the bag's only suite; AmbiguousBag if it holds several)."""
    reader = BagReader(bag, progress=progress)
    decoder = MessageDecoder()
    by_namespace = {}               # namespace -> (Series, log times, first stamp [ns])
    notes = set()
    undecodable = 0
    for raw in reader.messages():
        kind = TYPES.get(raw.channel.type_name)
        if kind is None:
            continue
        ns = raw.channel.topic.rsplit('/', 1)[0]
        if ns not in by_namespace:
            by_namespace[ns] = [Series(), {topic: array('d') for topic in _FIELDS}, None]
        entry = by_namespace[ns]
        series, log_times = entry[0], entry[1]
        try:
            msg = decoder.decode(raw)
        except DecodeError as error:
            undecodable += 1
            notes.add(str(error))
            continue
        columns = series[kind]
        log_times[kind].append(raw.log_time_ns * 1e-9)
        stamp_ns = _stamp_ns(msg)
        if entry[2] is None:        # stamps are kept relative to the first one, exactly
            entry[2] = stamp_ns
        t = (stamp_ns - entry[2]) * 1e-9
        if kind == 'driveline_state':
            disc = _coordinate(msg.inertia_names, DISC, notes)
            flywheel = _coordinate(msg.inertia_names, FLYWHEEL, notes)
            if disc is None:
                log_times[kind].pop()
                continue
            _append(columns, (t, msg.angle[disc], msg.angular_velocity[disc],
                              msg.angular_acceleration[disc],
                              msg.angular_velocity[flywheel] if flywheel is not None
                              else np.nan, msg.vehicle_speed))
        elif kind == 'clutch_contact':
            _append(columns, (t, msg.state, msg.friction_work,
                              msg.friction_torque, msg.slip_speed))
        else:
            _append(columns, (t, msg.disc_temperature, msg.flywheel_temperature,
                              msg.pressure_plate_temperature, msg.heat_generated,
                              msg.heat_stored, msg.heat_convected, msg.heat_conducted_out))
    chosen = choose_namespace(bag, by_namespace, namespace)
    series, log_times, first_ns = by_namespace.get(chosen, [Series(), {t: [] for t in _FIELDS}, None])
    series.finish()
    if series.count('driveline_state') and first_ns:    # t = 0: the run's initial state
        origin = series['driveline_state']['t'][0]
        for kind in _FIELDS:
            series[kind]['t'] = series[kind]['t'] - origin
    if not first_ns and all(not np.any(series[k]['t']) for k in _FIELDS if series.count(k)):
        series.uses_log_time = True
        for kind in _FIELDS:
            series[kind]['t'] = np.asarray(log_times[kind], dtype=float)
    if undecodable:
        notes.add(f'{undecodable} message(s) could not be decoded')
    if reader.report.summary():
        notes.add(reader.report.summary())
    series.skipped = sorted(notes)
    return series


def lockup_times(t, state):
    """Stamps [s] where the state becomes LOCKED from a slipping state."""
    state = np.asarray(state).astype(int)
    previous, current = state[:-1], state[1:]
    into_lock = (current == STATE_LOCKED) & np.isin(previous, SLIPPING)
    return np.asarray(t)[1:][into_lock]


def stick_slip_transitions(state):
    """Number of state changes between LOCKED and a SLIPPING_* state (either direction)."""
    state = np.asarray(state).astype(int)
    previous, current = state[:-1], state[1:]
    lock_to_slip = (previous == STATE_LOCKED) & np.isin(current, SLIPPING)
    slip_to_lock = np.isin(previous, SLIPPING) & (current == STATE_LOCKED)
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
    sos = butter(4, band_hz, btype='bandpass', fs=1.0 / dt, output='sos')
    if len(t) <= 3 * 2 * len(sos) + 1:
        return None
    filtered = sosfiltfilt(sos, acceleration)
    window = (t > t_end - window_s) & (t <= t_end)
    if np.count_nonzero(window) < 2:
        return None
    return float(np.sqrt(np.mean(filtered[window] ** 2)))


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
