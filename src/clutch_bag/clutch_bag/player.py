"""player: publish a bag's messages with their recorded timing (not the profile player).

Publishes the recorded raw CDR bytes (never re-serialized) on the recorded topics, each
message at ``start + (log_time − first log_time − start_offset_s) / rate``; optional
``/clock`` (rosgraph_msgs/Clock) carrying the recorded log time, ``loop``, topic selection
by regex, QoS from the bag's ``offered_qos_profiles``. Every played topic's publisher is
created up front (from the summaries of the bag's files), and with ``wait_for_subscribers_s``
the first message waits (bounded) until the subscribers the graph knows of have matched. Reads
the bag as a stream (bag_reader.BagReader: a split bag plays as one, file after file), so
memory stays bounded and a damaged bag plays what is readable.

Run: ``install/clutch_bag/lib/clutch_bag/player --ros-args -p bag:=bags/run1 -p rate:=0.5``
"""
import re
import struct
import sys
import time

from mcap.exceptions import McapError
from mcap.reader import make_reader

from rcl_interfaces.msg import SetParametersResult
from rosgraph_msgs.msg import Clock

from clutch_bag import qos_ros, qos_yaml
from clutch_bag.bag_reader import BagError, BagReader
from clutch_bag.graph_topics import message_class
from clutch_common import cdr
from clutch_common.node_main import SuiteNode, run_nodes
from clutch_common.parameters import Parameter, ParameterTable, StartupError
from clutch_common.start_gate import StartGate
from clutch_common.stamps import NS_PER_S

PARAMETERS = ParameterTable(
    Parameter('bag', '', 'bag to play: rosbag2 directory or .mcap file (required)'),
    Parameter('rate', 1.0, 'playback speed factor [-] (2.0 = twice as fast)', 0.01, 100.0),
    Parameter('loop', False, 'play the bag again and again until interrupted'),
    Parameter('start_offset_s', 0.0, 'skip this much recorded time from the start of the bag [s]',
              0.0, 1e9),
    Parameter('topics_regex', '.*', 'play only topics whose name fully matches this regex'),
    Parameter('clock', False, 'publish /clock with the recorded log time'),
    Parameter('queue_depth', 1000, 'history depth of each publisher [messages]', 1, 100000),
    Parameter('wait_for_subscribers_s', 0.0, 'before the first message wait at most this long [s] '
              'until every subscription the graph knows of on the played topics has matched (and '
              'there is at least one); 0 = do not wait', 0.0, 3600.0),
)


class Player(SuiteNode):
    """Plays one bag with its recorded timing: each message at its own steady-clock deadline."""

    NODE_NAME = 'player'
    PARAMETERS = PARAMETERS

    def __init__(self):
        super().__init__(self.NODE_NAME)
        p = PARAMETERS.declare(self)
        self.add_on_set_parameters_callback(self.parameters_callback)
        if not p['bag']:
            raise StartupError('parameter bag is required (-p bag:=PATH)')
        try:
            self.topics_regex = re.compile(p['topics_regex'])
        except re.error as error:
            raise StartupError(f"topics_regex {p['topics_regex']!r} is not a valid regex: {error}") from None
        self.bag = p['bag']
        try:
            BagReader(self.bag)          # fails now, with a clear message, if it is not a bag
            topics = summary_topics(self.bag)
        except BagError as error:
            raise StartupError(str(error)) from None
        self.rate = p['rate']
        self.loop = p['loop']
        self.depth = p['queue_depth']
        self.start_offset_ns = round(p['start_offset_s'] * NS_PER_S)
        self.clock_publisher = self.create_publisher(Clock, '/clock', 10) if p['clock'] else None
        self.publishers_by_topic = {}
        self.published = 0
        self.skipped_topics = {}
        for topic, type_name, metadata in topics:
            self._publisher(topic, type_name, metadata)
        self.start_gate = StartGate(self, self.publishers_by_topic.values())
        self.wait_deadline_ns = time.monotonic_ns() + round(p['wait_for_subscribers_s'] * NS_PER_S)
        self.waiting = p['wait_for_subscribers_s'] > 0
        self.pass_ = None           # (message iterator, reader) of the pass being played
        self.pending = None         # the next message and its publisher
        self.first_ns = self.wall_start_ns = None

    def parameters_callback(self, parameters):
        return SetParametersResult(
            successful=False, reason='player parameters are read-only once playing')

    def _publisher(self, topic, type_name, metadata):
        """The publisher of a recorded topic (created once; None if not played)."""
        if topic in self.publishers_by_topic:
            return self.publishers_by_topic[topic]
        publisher = None
        if self.topics_regex.fullmatch(topic):
            try:
                msg_type = message_class(type_name)
            except (ImportError, AttributeError, ValueError) as error:
                self.skipped_topics[topic] = f'type {type_name}: {error}'
                self.get_logger().warning(f'not playing {topic}: type {type_name} is not installed')
            else:
                profiles = qos_yaml.load_profiles(metadata.get('offered_qos_profiles'))
                publisher = self.create_publisher(
                    msg_type, topic, qos_ros.playback_profile(profiles, self.depth))
        self.publishers_by_topic[topic] = publisher
        return publisher

    def still_waiting(self, now_ns):
        """wait_for_subscribers_s: True until every known subscription has matched (bounded)."""
        if not self.waiting:
            return False
        unmatched = self.start_gate.unmatched()
        if self.start_gate.any_subscribed() and not unmatched:
            self.waiting = False
        elif now_ns >= self.wait_deadline_ns:
            self.waiting = False
            self.get_logger().warning(
                f"wait_for_subscribers_s = {self.get_parameter('wait_for_subscribers_s').value} s "
                f"passed with {', '.join(unmatched) or 'no subscriber'}; playing")
        return self.waiting

    def _next_message(self):
        """The next playable message of the bag (a new pass when looping), or None at the end."""
        while True:
            if self.pass_ is None:
                reader = BagReader(self.bag, progress=False)
                self.pass_ = (reader.messages(), reader)
                self.first_ns = self.wall_start_ns = None
            raw = next(self.pass_[0], None)
            if raw is None:
                skipped = self.pass_[1].report.summary()
                if skipped:
                    self.get_logger().warning(f'{self.bag}: {skipped}')
                self.pass_ = None
                if not self.loop or not self.published:
                    return None
                continue
            if self.first_ns is None:
                self.first_ns = raw.log_time_ns
            if raw.log_time_ns - self.first_ns < self.start_offset_ns:
                continue
            channel = raw.channel
            publisher = self._publisher(channel.topic, channel.type_name, channel.metadata)
            if publisher is not None:
                return raw, publisher

    def deadline_ns(self):
        if self.done:
            return None
        now = time.monotonic_ns()
        if self.still_waiting(now):
            return now + 20_000_000          # look at the graph again in 20 ms
        if self.pending is None:
            self.pending = self._next_message()
            if self.pending is None:
                self.get_logger().info(f'played {self.published} messages from {self.bag}')
                self.end()
                return None
        if self.wall_start_ns is None:
            self.wall_start_ns = now
        offset_ns = self.pending[0].log_time_ns - self.first_ns - self.start_offset_ns
        return self.wall_start_ns + round(offset_ns / self.rate)

    def deadline_callback(self, now_ns):
        """Publish the pending message (its deadline has come)."""
        if self.pending is None or self.waiting:
            return
        raw, publisher = self.pending
        self.pending = None
        if self.clock_publisher is not None:
            self.clock_publisher.publish(cdr.write_clock(raw.log_time_ns))
        publisher.publish(raw.data)
        self.published += 1


def summary_topics(bag):
    """(topic, type name, channel metadata) of every topic in the MCAP summaries of the bag's
    files (every file of a split bag; a file without one, e.g. a recorder's file cut short by
    a kill, adds nothing: publishers of topics only it holds are created as its messages are
    read), once per topic."""
    topics = {}
    for path in BagReader(bag, progress=False).files:
        with open(path, 'rb') as stream:
            try:
                summary = make_reader(stream).get_summary()
            except (McapError, OSError, ValueError, EOFError, KeyError, struct.error):
                summary = None      # damaged: BagReader scans what is readable
        if summary is None:
            continue
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            topics.setdefault(channel.topic, (channel.topic, schema.name if schema else '',
                                              dict(channel.metadata)))
    return list(topics.values())


def main(args=None):
    return run_nodes([Player], args, prog='player', description=__doc__,
                     epilog='example: player --ros-args -p bag:=bags/run1 -p rate:=0.5 '
                            '-p wait_for_subscribers_s:=2')


if __name__ == '__main__':
    sys.exit(main())
