"""The engagement series of a clutch-hil bag, for the metrics of
clutch_dynamics.engagement_metrics (lock-up, stick-slip, judder, heat, speed).

Time base: the header stamps, from the run's t = 0 (the stamp of its first
driveline_state, the initial state) [s]: simulated time for a lockstep bag, the system
clock minus the start for a realtime one; a bag whose stamps are all zero falls back to
the log (receive) time. One suite per report: a bag holding the suite topics of several
namespaces (two rigs) is refused unless one is chosen (`namespace`). No rclpy here.
"""
from array import array

import numpy as np

from clutch_bag.bag_reader import BagReader, DecodeError, MessageDecoder
from clutch_common.stamps import join_ns
from clutch_dynamics.engagement_metrics import DISC, FLYWHEEL, SERIES_FIELDS, Series

TYPES = {'clutch_msgs/msg/DrivelineState': 'driveline_state',
         'clutch_msgs/msg/ClutchContact': 'clutch_contact',
         'clutch_msgs/msg/ClutchTemperatures': 'clutch_temperatures'}


def _stamp_ns(msg):
    return join_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)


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
            by_namespace[ns] = [Series(), {topic: array('d') for topic in SERIES_FIELDS}, None]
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
    series, log_times, first_ns = by_namespace.get(chosen, [Series(), {t: [] for t in SERIES_FIELDS}, None])
    series.finish()
    if series.count('driveline_state') and first_ns:    # t = 0: the run's initial state
        origin = series['driveline_state']['t'][0]
        for kind in SERIES_FIELDS:
            series[kind]['t'] = series[kind]['t'] - origin
    if not first_ns and all(not np.any(series[k]['t']) for k in SERIES_FIELDS if series.count(k)):
        series.uses_log_time = True
        for kind in SERIES_FIELDS:
            series[kind]['t'] = np.asarray(log_times[kind], dtype=float)
    if undecodable:
        notes.add(f'{undecodable} message(s) could not be decoded')
    if reader.report.summary():
        notes.add(reader.report.summary())
    series.skipped = sorted(notes)
    return series
