"""Chosen message fields of one topic to CSV, streaming (one message in memory at a time).

Field paths: attribute names separated by dots, with an index per array either a number
or, for the DrivelineState arrays, a coordinate name:
``header.stamp.sec``, ``angular_velocity[2]``, ``angular_velocity[clutch_disc]``.
The first column ``time_s`` is the header stamp [s] (the log time when there is none).
No rclpy here.
"""
import csv
import re
from dataclasses import dataclass

from clutch_bag.bag_reader import BagReader, DecodeError, MessageDecoder

_PART = re.compile(r'^([A-Za-z_][A-Za-z0-9_]*)(?:\[([A-Za-z0-9_]+)\])?$')


class FieldPathError(ValueError):
    """A field path that is malformed or does not exist in a message."""


@dataclass(frozen=True)
class FieldPath:
    text: str
    parts: tuple         # ((attribute, index or None), ...)

    def value(self, msg):
        for attribute, index in self.parts:
            if not hasattr(msg, attribute):
                raise FieldPathError(f'{self.text}: no field {attribute!r}')
            container = msg
            msg = getattr(msg, attribute)
            if index is None:
                continue
            if not index.isdigit():
                names = list(getattr(container, 'inertia_names', []))
                if index not in names:
                    raise FieldPathError(f'{self.text}: no coordinate named {index!r} '
                                         f'(have {names})')
                index = names.index(index)
            index = int(index)
            if index >= len(msg):
                raise FieldPathError(f'{self.text}: index {index} out of range '
                                     f'(length {len(msg)})')
            msg = msg[index]
        return msg


def parse_field(text):
    parts = []
    for part in text.split('.'):
        match = _PART.match(part)
        if not match:
            raise FieldPathError(f'{text!r} is not a field path (e.g. vehicle_speed, '
                                 'angular_velocity[2], angular_velocity[clutch_disc])')
        parts.append((match.group(1), match.group(2)))
    return FieldPath(text, tuple(parts))


def normalize_topic(topic):
    return topic if topic.startswith('/') else '/' + topic


def export(bag, topic, fields, out, progress=True):
    """Write ``time_s`` and ``fields`` of every ``topic`` message of ``bag`` to ``out``.

    Returns (rows written, one-line note of what was skipped or '').
    """
    reader = BagReader(bag, progress=progress)
    decoder = MessageDecoder()
    topic = normalize_topic(topic)
    writer = csv.writer(out)
    writer.writerow(['time_s', *(f.text for f in fields)])
    rows = undecodable = 0
    for raw in reader.messages(topics={topic}):
        try:
            msg = decoder.decode(raw)
        except DecodeError:
            undecodable += 1
            continue
        header = getattr(msg, 'header', None)
        t = (header.stamp.sec + 1e-9 * header.stamp.nanosec if header is not None
             else raw.log_time_ns * 1e-9)
        writer.writerow([repr(t), *(_cell(f.value(msg)) for f in fields)])
        rows += 1
    if rows == 0 and topic not in {c.topic for c in reader.channels.values()}:
        raise FieldPathError(f'topic {topic} is not in the bag (topics: '
                             f'{sorted({c.topic for c in reader.channels.values()})})')
    notes = [reader.report.summary()] if reader.report.summary() else []
    if undecodable:
        notes.append(f'{undecodable} undecodable message(s) skipped')
    return rows, '; '.join(notes)


def _cell(value):
    return repr(float(value)) if isinstance(value, float) else str(value)
