"""recorder: record every topic of the ROS graph to a rosbag2 (Jazzy) MCAP bag.

Subscribes to every topic (matching ``include_regex`` and not ``exclude_regex``) as raw
serialized bytes and writes those exact wire bytes (never re-serialized) with
:class:`clutch_bag.bag_writer.BagWriter`. The graph is polled every
``discovery_period_s``, so topics that appear later are recorded from then on.
Ctrl-C / SIGTERM finalizes the bag (further Ctrl-C / SIGTERM are ignored while it closes);
after ``kill -9`` run ``inspect recover BAG``.

Accounting (on /diagnostics at 1 Hz and at exit, never silent): ``received`` messages
delivered to the callbacks, ``written`` messages in the bag, ``write_failed`` = received
− written, and ``dds_lost`` samples the middleware reported as lost (message_lost event).

Run: ``install/clutch_bag/lib/clutch_bag/recorder --ros-args -p output:=bags/run1``
"""
import argparse
import importlib
import re
import signal
import sys
import time
from datetime import datetime
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from clutch_bag import qos_ros, qos_yaml, schemas
from clutch_bag.bag_writer import COMPRESSIONS, BagWriteError, BagWriter

EXECUTORS = ('events', 'single_threaded')
#: name: (default, description, read_only, range) -- the one list for declaring and --help
PARAMETERS = {
    'output': ('', 'Bag directory to create (must not exist); empty = '
               'bags/rosbag2_<timestamp> relative to the working directory.', True, None),
    'include_regex': ('.*', 'Record topics whose full name fully matches this regex.', False, None),
    'exclude_regex': ('', 'Do not record topics in which this regex is found (empty: none).',
                      False, None),
    'discovery_period_s': (0.5, 'Period of the graph polling for new topics [s].', True,
                           FloatingPointRange(from_value=0.05, to_value=60.0)),
    'queue_depth': (1000, 'Subscription history depth per topic [messages].', True,
                    IntegerRange(from_value=1, to_value=100000)),
    'chunk_size_bytes': (262144, 'MCAP chunk size [bytes]: a full chunk is written to disk; it '
                         'bounds what a hard kill loses.', True,
                         IntegerRange(from_value=4096, to_value=64 * 1024 * 1024)),
    'flush_period_s': (1.0, 'Write the chunk in progress at least this often [s]; bounds what '
                       'a hard kill loses at low data rates.', True,
                       FloatingPointRange(from_value=0.05, to_value=3600.0)),
    'compression': ('none', 'MCAP chunk compression: none, zstd or lz4.', True, None),
    'executor': ('events', "'events' (rclpy.experimental.EventsExecutor, about 3x less CPU) "
                 "or 'single_threaded'.", True, None),
}


def declare_parameters(node, parameters):
    """Declare a {name: (default, description, read_only, range)} table on node."""
    for name, (default, description, read_only, value_range) in parameters.items():
        descriptor = ParameterDescriptor(description=description, read_only=read_only)
        if isinstance(value_range, FloatingPointRange):
            descriptor.floating_point_range = [value_range]
        elif isinstance(value_range, IntegerRange):
            descriptor.integer_range = [value_range]
        node.declare_parameter(name, default, descriptor)


def parse_command_line(prog, doc, parameters, example, argv):
    """--help for a tool configured with ROS parameters (argv without the ROS arguments)."""
    listing = '\n'.join(f'  {name} (default {default!r}): {description}'
                        for name, (default, description, _, _) in parameters.items())
    parser = argparse.ArgumentParser(
        prog=prog, description=doc, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=f'parameters (--ros-args -p name:=value):\n{listing}\n\nexample: {example}')
    return parser.parse_args(argv)


def default_output(now=None):
    """``bags/rosbag2_YYYY_MM_DD-HH_MM_SS`` like ``ros2 bag record`` (relative to cwd)."""
    stamp = (now or datetime.now()).strftime('%Y_%m_%d-%H_%M_%S')
    return str(Path('bags') / f'rosbag2_{stamp}')


def message_class(type_name):
    """The Python message class of ``pkg/msg/Type`` (raises ImportError/AttributeError)."""
    package, _, type_short = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), type_short)


def _compile(pattern, name):
    try:
        return re.compile(pattern)
    except re.error as error:
        raise ValueError(f'{name} {pattern!r} is not a valid regular expression: {error}')


class TopicFilter:
    """Topics to record: full match of ``include`` and no search match of ``exclude``."""

    def __init__(self, include='.*', exclude=''):
        self.include = _compile(include, 'include_regex')
        self.exclude = _compile(exclude, 'exclude_regex') if exclude else None

    def accepts(self, topic):
        return bool(self.include.fullmatch(topic)) and not (
            self.exclude and self.exclude.search(topic))


class Recorder(Node):
    """Records the graph's topics into one bag; see the module docstring."""

    def __init__(self):
        super().__init__('recorder')
        declare_parameters(self, PARAMETERS)
        self.add_on_set_parameters_callback(self.parameters_callback)

        if self.get_parameter('executor').value not in EXECUTORS:
            raise ValueError(f'executor must be one of {EXECUTORS}')
        compression = self.get_parameter('compression').value
        if compression not in COMPRESSIONS:
            raise ValueError(f'compression must be one of {sorted(COMPRESSIONS)}, '
                             f'not {compression!r}')
        self.filter = TopicFilter(self.get_parameter('include_regex').value,
                                  self.get_parameter('exclude_regex').value)
        self.queue_depth = self.get_parameter('queue_depth').value
        output = self.get_parameter('output').value or default_output()
        self.writer = BagWriter(output,
                                chunk_size_bytes=self.get_parameter('chunk_size_bytes').value,
                                compression=compression)
        self.received = {}          # topic -> messages delivered to the callback
        self.dds_lost = {}          # topic -> samples the middleware reported lost
        self.ignored = {}           # topic -> why it is not recorded (reported once)
        self.subscriptions_by_topic = {}
        self.written_at_last_flush = 0
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.discovery_timer = self.create_timer(
            self.get_parameter('discovery_period_s').value, self.discovery_timer_callback)
        self.flush_timer = self.create_timer(
            self.get_parameter('flush_period_s').value, self.flush_timer_callback)
        self.diagnostics_timer = self.create_timer(1.0, self.diagnostics_timer_callback)
        self.get_logger().info(f'recording to {self.writer.bag_dir}')
        self.discovery_timer_callback()

    def parameters_callback(self, parameters):
        for parameter in parameters:
            if parameter.name in ('include_regex', 'exclude_regex'):
                try:
                    _compile(parameter.value, parameter.name)
                except ValueError as error:
                    return SetParametersResult(successful=False, reason=str(error))
            if parameter.name == 'executor' and parameter.value not in EXECUTORS:
                return SetParametersResult(
                    successful=False, reason=f'executor must be one of {EXECUTORS}')
        values = {p.name: p.value for p in parameters}
        if hasattr(self, 'filter') and values.keys() & {'include_regex', 'exclude_regex'}:
            # applies to topics discovered from now on; recorded topics stay recorded
            self.filter = TopicFilter(
                values.get('include_regex', self.get_parameter('include_regex').value),
                values.get('exclude_regex', self.get_parameter('exclude_regex').value))
        return SetParametersResult(successful=True)

    def _ignore(self, topic, reason):
        if topic not in self.ignored:
            self.ignored[topic] = reason
            self.get_logger().warning(f'not recording {topic}: {reason}')

    def discovery_timer_callback(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or not self.filter.accepts(topic):
                continue
            if len(types) != 1:
                self._ignore(topic, f'more than one type on the topic: {types}')
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue        # wait for a publisher: its QoS decides ours
            self.subscribe(topic, types[0], publishers)

    def subscribe(self, topic, type_name, publishers):
        try:
            definition = schemas.full_definition(type_name)
            msg_type = message_class(type_name)
        except (schemas.SchemaError, ImportError, AttributeError, ValueError) as error:
            self._ignore(topic, f'type {type_name} unavailable: {error}')
            return
        type_hash = str(publishers[0].topic_type_hash) or schemas.installed_type_hash(type_name)
        offered = [qos_ros.qos_to_dict(p.qos_profile) for p in publishers]
        channel_id = self.writer.add_topic(
            topic, type_name, definition, qos_yaml.dump_profiles(offered), offered, type_hash)
        self.received[topic] = 0
        self.dds_lost[topic] = 0

        def topic_callback(data):
            self.received[topic] += 1
            self.writer.write(channel_id, data, time.time_ns())

        def message_lost_callback(status):
            self.dds_lost[topic] += status.total_count_change

        qos = qos_ros.subscription_profile([p.qos_profile for p in publishers],
                                           self.queue_depth)
        self.subscriptions_by_topic[topic] = self.create_subscription(
            msg_type, topic, topic_callback, qos, raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=message_lost_callback))
        self.get_logger().info(f'recording {topic} [{type_name}]')

    def flush_timer_callback(self):
        if self.writer.message_count != self.written_at_last_flush:
            self.writer.flush()
            self.written_at_last_flush = self.writer.message_count

    def accounting(self):
        received = sum(self.received.values())
        written = self.writer.message_count
        return {'received': received, 'written': written, 'write_failed': received - written,
                'dds_lost': sum(self.dds_lost.values())}

    def diagnostics_timer_callback(self):
        counts = self.accounting()
        lost = counts['write_failed'] + counts['dds_lost']
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if lost else DiagnosticStatus.OK,
            name=f'{self.get_name()}: bag recording', hardware_id=str(self.writer.bag_dir),
            message=f'{lost} messages lost' if lost else 'recording, no loss')
        status.values = [KeyValue(key=k, value=str(v)) for k, v in counts.items()]
        status.values += [KeyValue(key='topics', value=str(len(self.subscriptions_by_topic))),
                          KeyValue(key='bag', value=str(self.writer.bag_dir))]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_publisher.publish(array)

    def close_bag(self):
        """Finalize the bag and report the accounting; returns True when nothing was lost."""
        self.writer.close()
        counts = self.accounting()
        lost = counts['write_failed'] + counts['dds_lost']
        summary = (f'bag {self.writer.bag_dir}: {counts["written"]} messages on '
                   f'{len(self.subscriptions_by_topic)} topics; received {counts["received"]},'
                   f' written {counts["written"]}, lost {lost} (write failures '
                   f'{counts["write_failed"]}, middleware {counts["dds_lost"]})')
        print(summary, file=sys.stderr, flush=True)
        return lost == 0


def make_executor(name):
    """'events' (rclpy.experimental.EventsExecutor, ≈3x cheaper) or 'single_threaded'."""
    return EventsExecutor() if name == 'events' else SingleThreadedExecutor()


def main(args=None):
    argv = sys.argv if args is None else args
    parse_command_line('recorder', __doc__, PARAMETERS,
                       'recorder --ros-args -p output:=bags/run1 -p exclude_regex:=/rosout',
                       rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    try:
        recorder = Recorder()
    except (ValueError, BagWriteError, ParameterException) as error:
        print(f'recorder: {error}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = make_executor(recorder.get_parameter('executor').value)
    executor.add_node(recorder)
    try:
        # EventsExecutor.spin() in rclpy 7.1.6 hangs without dispatching anything (measured
        # here); spin_once in a loop works with both executors.
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # a second Ctrl-C / SIGTERM must not interrupt the bag being finalized
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        recorder.close_bag()
        recorder.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
