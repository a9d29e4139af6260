"""player: publish a bag's messages with their recorded timing (not the profile player).

Publishes the recorded raw CDR bytes (never re-serialized) on the recorded topics, each
message at ``start + (log_time − first log_time − start_offset_s) / rate``; optional
``/clock`` (rosgraph_msgs/Clock) carrying the recorded log time, ``loop``, topic selection
by regex, QoS from the bag's ``offered_qos_profiles``. Every played topic's publisher is
created up front (from the bag's summary), and with ``wait_for_subscribers_s`` the first
message waits (bounded) until the subscribers the graph knows of have matched. Reads the bag as a stream
(bag_reader.BagReader), so memory stays bounded and a damaged bag plays what is readable.

Run: ``install/clutch_bag/lib/clutch_bag/player --ros-args -p bag:=bags/run1 -p rate:=0.5``
"""
import re
import struct
import sys
import time

from mcap.exceptions import McapError
from mcap.reader import make_reader

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from clutch_bag import qos_ros, qos_yaml
from clutch_bag.bag_reader import BagError, BagReader
from clutch_bag.recorder import declare_parameters, message_class, parse_command_line

_NS_PER_S = 1_000_000_000
WAIT_POLL_S = 0.02          # wait_for_subscribers_s: graph polling period [s]
#: name: (default, description, read_only, range) -- the one list for declaring and --help
PARAMETERS = {
    'bag': ('', 'Bag to play: rosbag2 directory or .mcap file (required).', True, None),
    'rate': (1.0, 'Playback speed factor [-] (2.0 = twice as fast).', True,
             FloatingPointRange(from_value=0.01, to_value=100.0)),
    'loop': (False, 'Play the bag again and again until interrupted.', True, None),
    'start_offset_s': (0.0, 'Skip this much recorded time from the start of the bag [s].', True,
                       FloatingPointRange(from_value=0.0, to_value=1e9)),
    'topics_regex': ('.*', 'Play only topics whose name fully matches this regex.', True, None),
    'clock': (False, 'Publish /clock with the recorded log time.', True, None),
    'queue_depth': (1000, 'History depth of each publisher [messages].', True,
                    IntegerRange(from_value=1, to_value=100000)),
    'wait_for_subscribers_s': (0.0, 'Before the first message wait at most this long [s] until '
                               'every subscription the graph knows of on the played topics has '
                               'matched (and there is at least one); 0 = do not wait.', True,
                               FloatingPointRange(from_value=0.0, to_value=3600.0)),
}


class Player(Node):
    """Plays one bag; ``play()`` blocks until done (or the context shuts down)."""

    def __init__(self):
        super().__init__('player')
        declare_parameters(self, PARAMETERS)
        self.add_on_set_parameters_callback(self.parameters_callback)
        bag = self.get_parameter('bag').value
        if not bag:
            raise BagError('parameter bag is required (-p bag:=PATH)')
        pattern = self.get_parameter('topics_regex').value
        try:
            self.topics_regex = re.compile(pattern)
        except re.error as error:
            raise BagError(f'topics_regex {pattern!r} is not a valid regex: {error}') from error
        self.bag = bag
        BagReader(bag)              # fails now, with a clear message, if it is not a bag
        self.rate = self.get_parameter('rate').value
        self.depth = self.get_parameter('queue_depth').value
        self.start_offset_ns = round(self.get_parameter('start_offset_s').value * _NS_PER_S)
        self.clock_publisher = (self.create_publisher(Clock, '/clock', 10)
                                if self.get_parameter('clock').value else None)
        self.publishers_by_topic = {}
        self.published = 0
        self.skipped_topics = {}
        for topic, type_name, metadata in summary_topics(bag):
            self._publisher(topic, type_name, metadata)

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

    def unmatched_subscriptions(self):
        """(subscriptions the graph knows of on the played topics, how many are not matched)."""
        known = unmatched = 0
        for publisher in self.publishers_by_topic.values():
            if publisher is None:
                continue
            count = len(self.get_subscriptions_info_by_topic(publisher.topic_name))
            known += count
            unmatched += max(0, count - publisher.get_subscription_count())
        return known, unmatched

    def wait_for_subscribers(self):
        """Bounded by wait_for_subscribers_s: until every known subscription has matched."""
        timeout_s = self.get_parameter('wait_for_subscribers_s').value
        deadline = time.monotonic() + timeout_s
        while timeout_s > 0 and rclpy.ok() and time.monotonic() < deadline:
            known, unmatched = self.unmatched_subscriptions()
            if known and not unmatched:
                return
            time.sleep(WAIT_POLL_S)
        if timeout_s > 0:
            known, unmatched = self.unmatched_subscriptions()
            self.get_logger().warning(f'wait_for_subscribers_s = {timeout_s} s passed with '
                                      f'{unmatched} of {known} subscriptions not matched; playing')

    def play_once(self):
        """Publish the bag once with its timing; returns the scan's note of what was skipped."""
        reader = BagReader(self.bag, progress=False)
        first_ns = None
        wall_start = None
        for raw in reader.messages():
            if not rclpy.ok():
                break
            if first_ns is None:
                first_ns = raw.log_time_ns
            offset_ns = raw.log_time_ns - first_ns - self.start_offset_ns
            if offset_ns < 0:
                continue
            channel = raw.channel
            publisher = self._publisher(channel.topic, channel.type_name, channel.metadata)
            if publisher is None:
                continue
            if wall_start is None:
                wall_start = time.monotonic()
            delay = wall_start + offset_ns * 1e-9 / self.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if self.clock_publisher is not None:
                clock = Clock()
                clock.clock.sec, clock.clock.nanosec = divmod(raw.log_time_ns, _NS_PER_S)
                self.clock_publisher.publish(clock)
            publisher.publish(raw.data)
            self.published += 1
        return reader.report.summary()

    def play(self):
        self.wait_for_subscribers()
        while True:
            skipped = self.play_once()
            if skipped:
                self.get_logger().warning(f'{self.bag}: {skipped}')
            if not self.get_parameter('loop').value or not rclpy.ok():
                break
        self.get_logger().info(f'played {self.published} messages from {self.bag}')


def summary_topics(bag):
    """(topic, type name, channel metadata) of every channel in the bag's MCAP summaries
    (empty for a file without one, e.g. an unfinalized bag: its publishers are then
    created as its messages are read)."""
    topics = []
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
            topics.append((channel.topic, schema.name if schema else '', dict(channel.metadata)))
    return topics


def main(args=None):
    argv = sys.argv if args is None else args
    parse_command_line('player', __doc__, PARAMETERS,
                       'player --ros-args -p bag:=bags/run1 -p rate:=0.5 -p wait_for_subscribers_s:=2',
                       rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    player = None
    try:
        player = Player()
        player.play()
    except (BagError, ParameterException) as error:
        print(f'player: error: {error}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if player is not None:
            player.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
