"""``ros2 bag info``-style summary of a bag, from one streaming pass (works without
metadata.yaml and on damaged bags). No rclpy here."""
from dataclasses import dataclass, field
from datetime import datetime, timezone

from clutch_bag import rig_nodes
from clutch_bag.bag_reader import BagReader, DecodeError, MessageDecoder


@dataclass
class TopicSummary:
    topic: str
    type_name: str
    serialization_format: str
    count: int = 0
    first_ns: int = None
    last_ns: int = None

    @property
    def rate_hz(self):
        if self.count < 2 or self.last_ns == self.first_ns:
            return None
        return (self.count - 1) / ((self.last_ns - self.first_ns) * 1e-9)


@dataclass
class BagSummary:
    path: str
    files: list
    size_bytes: int
    storage: str
    topics: dict = field(default_factory=dict)   # channel id -> TopicSummary
    skipped: str = ''
    #: nodes named by the shared topics' messages (rig_nodes): fully qualified name -> topics
    nodes: dict = field(default_factory=dict)

    @property
    def count(self):
        return sum(t.count for t in self.topics.values())

    @property
    def start_ns(self):
        return min((t.first_ns for t in self.topics.values() if t.count), default=None)

    @property
    def end_ns(self):
        return max((t.last_ns for t in self.topics.values() if t.count), default=None)


def summarize(bag, progress=True):
    reader = BagReader(bag, progress=progress)
    summary = BagSummary(str(bag), reader.report.files, reader.size_bytes, 'mcap')
    decoder = MessageDecoder()
    for raw in reader.messages():
        if rig_nodes.SHARED_TOPICS.get(raw.channel.topic) == raw.channel.type_name:
            try:
                for node in rig_nodes.message_nodes(raw.channel.topic, decoder.decode(raw)):
                    if node:
                        summary.nodes.setdefault(node, set()).add(raw.channel.topic)
            except DecodeError:
                pass
        topic = summary.topics.get(raw.channel.id)
        if topic is None:
            topic = summary.topics[raw.channel.id] = TopicSummary(
                raw.channel.topic, raw.channel.type_name or '(no schema)',
                raw.channel.message_encoding)
        topic.count += 1
        topic.first_ns = raw.log_time_ns if topic.first_ns is None else topic.first_ns
        topic.last_ns = raw.log_time_ns
    for channel in reader.channels.values():     # topics without messages are listed too
        summary.topics.setdefault(channel.id, TopicSummary(
            channel.topic, channel.type_name or '(no schema)', channel.message_encoding))
    summary.skipped = reader.report.summary()
    return summary


def _time(ns):
    if ns is None:
        return 'n/a'
    stamp = datetime.fromtimestamp(ns * 1e-9, tz=timezone.utc)
    return f'{stamp:%b %d %Y %H:%M:%S.%f}'[:-3] + f' UTC ({ns * 1e-9:.9f})'


def _size(n):
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if n < 1024 or unit == 'GiB':
            return f'{n:.1f} {unit}' if unit != 'B' else f'{n} B'
        n /= 1024.0


def format_summary(s):
    duration = ((s.end_ns - s.start_ns) * 1e-9) if s.start_ns is not None else 0.0
    lines = [f'Files:             {s.files[0]}', *(f'                   {f}' for f in s.files[1:]),
             f'Bag size:          {_size(s.size_bytes)}',
             f'Storage id:        {s.storage}',
             f'Duration:          {duration:.9f}s',
             f'Start:             {_time(s.start_ns)}',
             f'End:               {_time(s.end_ns)}',
             f'Messages:          {s.count}',
             'Topic information:']
    for t in sorted(s.topics.values(), key=lambda t: t.topic):
        rate = f'{t.rate_hz:.1f} Hz' if t.rate_hz else 'n/a'
        lines.append(f'  Topic: {t.topic} | Type: {t.type_name} | Count: {t.count} | '
                     f'Rate: {rate} | Serialization Format: {t.serialization_format}')
    if s.nodes:
        lines.append('Nodes (named on /diagnostics, /rosout, /parameter_events):')
        lines += [f'  {node} ({", ".join(sorted(topics))})' for node, topics in sorted(s.nodes.items())]
    return '\n'.join(lines)
