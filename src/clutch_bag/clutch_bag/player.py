"""player: publish a bag's messages with their recorded timing (not the profile player).

Publishes the recorded raw CDR bytes (never re-serialized) on the recorded topics, each
message at ``start + (log_time − first log_time − start_offset_s) / rate``; optional
``/clock`` (rosgraph_msgs/Clock) carrying the recorded log time, ``loop``, topic selection
by regex, QoS from the bag's ``offered_qos_profiles``. Reads the bag as a stream
(bag_reader.BagReader), so memory stays bounded and a damaged bag plays what is readable.

Run: ``install/clutch_bag/lib/clutch_bag/player --ros-args -p bag:=bags/run1 -p rate:=0.5``
"""
import re
import sys
import time

import rclpy
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from clutch_bag import qos_ros, qos_yaml
from clutch_bag.bag_reader import BagError, BagReader
from clutch_bag.recorder import message_class

_NS_PER_S = 1_000_000_000


class Player(Node):
    """Plays one bag; ``play()`` blocks until done (or the context shuts down)."""

    def __init__(self):
        super().__init__('player')
        self.declare_parameter('bag', '', ParameterDescriptor(
            description='Bag to play: rosbag2 directory or .mcap file.', read_only=True))
        self.declare_parameter('rate', 1.0, ParameterDescriptor(
            description='Playback speed factor [-] (2.0 = twice as fast).', read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.01, to_value=100.0)]))
        self.declare_parameter('loop', False, ParameterDescriptor(
            description='Play the bag again and again until interrupted.', read_only=True))
        self.declare_parameter('start_offset_s', 0.0, ParameterDescriptor(
            description='Skip this much recorded time from the start of the bag [s].',
            read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1e9)]))
        self.declare_parameter('topics_regex', '.*', ParameterDescriptor(
            description='Play only topics whose name fully matches this regex.',
            read_only=True))
        self.declare_parameter('clock', False, ParameterDescriptor(
            description='Publish /clock with the recorded log time.', read_only=True))
        self.declare_parameter('queue_depth', 1000, ParameterDescriptor(
            description='History depth of each publisher [messages].', read_only=True,
            integer_range=[IntegerRange(from_value=1, to_value=100000)]))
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
        self.publishers_by_channel = {}
        self.published = 0
        self.skipped_topics = {}

    def parameters_callback(self, parameters):
        return SetParametersResult(
            successful=False, reason='player parameters are read-only once playing')

    def _publisher(self, channel):
        if channel.id in self.publishers_by_channel:
            return self.publishers_by_channel[channel.id]
        publisher = None
        if self.topics_regex.fullmatch(channel.topic):
            try:
                msg_type = message_class(channel.type_name)
            except (ImportError, AttributeError, ValueError) as error:
                self.skipped_topics[channel.topic] = f'type {channel.type_name}: {error}'
                self.get_logger().warning(f'not playing {channel.topic}: type '
                                          f'{channel.type_name} is not installed')
            else:
                profiles = qos_yaml.load_profiles(channel.metadata.get('offered_qos_profiles'))
                publisher = self.create_publisher(
                    msg_type, channel.topic, qos_ros.playback_profile(profiles, self.depth))
        self.publishers_by_channel[channel.id] = publisher
        return publisher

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
            publisher = self._publisher(raw.channel)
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
        while True:
            skipped = self.play_once()
            if skipped:
                self.get_logger().warning(f'{self.bag}: {skipped}')
            if not self.get_parameter('loop').value or not rclpy.ok():
                break
        self.get_logger().info(f'played {self.published} messages from {self.bag}')


def main(args=None):
    rclpy.init(args=args)
    player = None
    try:
        player = Player()
        player.play()
    except BagError as error:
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
