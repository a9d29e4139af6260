"""recorder: record every topic of the ROS graph to a rosbag2 (Jazzy) MCAP bag.

Subscribes to every topic (matching ``include_regex``, by default every topic of its own
namespace: a recorder of rig /rig1 records rig /rig1, and not ``exclude_regex``) as raw
serialized bytes and writes those exact wire bytes (never re-serialized) with
:class:`clutch_bag.bag_writer.BagWriter`. The graph is polled every
``discovery_period_s``, so topics that appear later are recorded from then on.
Ctrl-C / SIGTERM finalizes the bag (further Ctrl-C / SIGTERM are ignored while it closes);
after ``kill -9`` run ``inspect recover BAG``.

With ``max_bag_duration_s`` or ``max_bag_size_bytes`` (``ros2 bag record --max-bag-duration /
--max-bag-size``) the bag is split into files ``<bag>_0.mcap``, ``<bag>_1.mcap``, ... of one
bag directory; a file closes (finalized, metadata.yaml rewritten) when the next message would
take it past a limit, in the writes of the housekeeping (bag_writer.py), so a kill -9 leaves
every closed file complete and memory holds the open file's chunk index only.

Accounting (on /diagnostics at 1 Hz and at exit, the last status in the bag too, never
silent): ``received`` messages delivered to the callbacks, ``written`` messages in the bag,
``write_failed`` = received − written, ``missing`` messages that never arrived on topics
stamped on a period grid (clutch_bag.stamp_gaps: the suite's periodic topics, named at
exit), and ``dds_lost`` samples the middleware reported as lost (message_lost event: a
reliable writer that dropped samples before they were acknowledged; often the same samples
as ``missing``, so the total lost counts the larger of the two). Not with rmw_fastrtps: its
MESSAGE_LOST event deadlocks the take of the event against the receive thread that reports
a loss (a lock-order inversion in rmw_fastrtps 8.4.3, fixed upstream by
ros2/rmw_fastrtps#890; a flood of lost samples froze the recorder within seconds, tested),
so there the event is not armed and ``dds_lost`` reads ``n/a``; ``missing`` still counts
the periodic topics. Subscriptions keep every sample the middleware delivers (history
keep-all unless queue_depth is set), so a recorder starved for a moment loses nothing that
reached its process. A periodic topic that stops while its publisher stays in the graph
(a hung node, a deaf middleware path) is named ``silent topics`` and turns the status WARN
(clutch_bag.silent_topics); how much it lacks is unknown, so it is not counted as lost.

Another rig's messages (shared_topics own, the default in a namespace): /diagnostics,
/rosout and /parameter_events carry every node of the domain; a namespaced recorder
records only the messages that name a node of its namespace (clutch_bag.rig_nodes) and
counts the others (``other_rigs``, per topic at exit); shared_topics all records them all.
At Ctrl-C / SIGTERM a recorder alone in its process first takes what the middleware still
holds for it (until nothing came for DRAIN_QUIET_S, DRAIN_MAX_S at most), then closes.

Run: ``install/clutch_bag/lib/clutch_bag/recorder --ros-args -p output:=bags/run1``
"""
import sys
import time
from datetime import datetime
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.event_handler import SubscriptionEventCallbacks

from rclpy.serialization import deserialize_message, serialize_message

from clutch_bag import qos_ros, qos_yaml, rig_nodes, schemas
from clutch_bag.graph_topics import NewTopics, TopicFilter, compile_regex, own_topics_regex
from clutch_bag.silent_topics import SilentTopics
from clutch_bag.stamp_gaps import StampGrid, has_header_first
from clutch_bag.bag_writer import BagWriteError, BagWriter
from clutch_bag.recorder_parameters import PARAMETERS
from clutch_common.node_main import SuiteNode, run_nodes
from clutch_common.parameters import StartupError
from clutch_common.qos import DIAGNOSTICS_QOS

WRITE_PERIOD_S = 0.005      # received messages are written this often [s] (housekeeping)
DRAIN_QUIET_S = 0.3         # at the end: the backlog is taken until nothing came for this long [s]
DRAIN_MAX_S = 3.0           # and for this long at most [s]
#: middlewares whose MESSAGE_LOST event can deadlock the process (module doc)
MESSAGE_LOST_DEADLOCKS = ('rmw_fastrtps_cpp', 'rmw_fastrtps_dynamic_cpp')


def default_output(now=None):
    """``bags/rosbag2_YYYY_MM_DD-HH_MM_SS`` like ``ros2 bag record`` (relative to cwd)."""
    stamp = (now or datetime.now()).strftime('%Y_%m_%d-%H_%M_%S')
    return str(Path('bags') / f'rosbag2_{stamp}')


class Recorder(SuiteNode):
    """Records the graph's topics into one bag; see the module docstring."""

    NODE_NAME = 'recorder'
    PARAMETERS = PARAMETERS
    FINISH_LAST = True          # it records the last messages of the others

    def __init__(self):
        super().__init__(self.NODE_NAME)
        p = PARAMETERS.declare(self)
        self.add_on_set_parameters_callback(self.parameters_callback)
        try:
            self.filter = TopicFilter(p['include_regex'] or self.own_topics_regex(),
                                      p['exclude_regex'])
            self.new_topics = NewTopics(self, self._ignore)
            self.queue_depth = p['queue_depth']
            self.writer = BagWriter(p['output'] or default_output(),
                                    chunk_size_bytes=p['chunk_size_bytes'],
                                    compression=p['compression'],
                                    max_bag_duration_s=p['max_bag_duration_s'],
                                    max_bag_size_bytes=p['max_bag_size_bytes'])
        except (ValueError, BagWriteError) as error:
            raise StartupError(str(error)) from None
        self.closed = False
        self.drained = 0            # messages taken after the stop (drain_backlog)
        self.received = {}          # topic -> messages delivered to the callback
        self.dds_lost = {}          # topic -> samples the middleware reported lost
        self.counts_dds_lost = rclpy.get_rmw_implementation_identifier() not in MESSAGE_LOST_DEADLOCKS
        self.grids = {}             # channel id -> (topic, StampGrid) of header-stamped topics
        self.silent_topics = SilentTopics()     # of the header-stamped topics
        #: a namespaced recorder keeps its own rig's messages of the shared topics (rig_nodes)
        namespace = self.get_namespace().rstrip('/')
        self.own_rig = namespace if namespace and p['shared_topics'] == 'own' else None
        self.shared = {}            # channel id -> (topic, message class) filtered by rig
        self.other_rigs = {}        # topic -> messages of other rigs' nodes not recorded
        self.subscriptions_by_topic = {}
        self.pending = []           # (channel id, CDR bytes, log time [ns]) not written yet
        self.written_at_last_flush = 0
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics',
                                                           DIAGNOSTICS_QOS)
        self.create_housekeeping(p['discovery_period_s'], self.discovery_timer_callback)
        self.create_housekeeping(WRITE_PERIOD_S, self.write_pending)
        self.create_housekeeping(p['flush_period_s'], self.flush_timer_callback)
        self.create_housekeeping(1.0, self.diagnostics_timer_callback)
        self.get_logger().info(f'recording to {self.writer.bag_dir}')
        self.discovery_timer_callback()

    def own_topics_regex(self):
        """The default include_regex: this node's namespace and the shared ROS topics."""
        return own_topics_regex(self.get_namespace())

    def parameters_callback(self, parameters):
        for parameter in parameters:
            if parameter.name in ('include_regex', 'exclude_regex'):
                try:
                    compile_regex(parameter.value, parameter.name)
                except ValueError as error:
                    return SetParametersResult(successful=False, reason=str(error))
        values = {p.name: p.value for p in parameters}
        if hasattr(self, 'filter') and values.keys() & {'include_regex', 'exclude_regex'}:
            # applies to topics discovered from now on; recorded topics stay recorded
            self.filter = TopicFilter(
                values.get('include_regex', self.get_parameter('include_regex').value)
                or self.own_topics_regex(),
                values.get('exclude_regex', self.get_parameter('exclude_regex').value))
        return SetParametersResult(successful=True)

    def _ignore(self, topic, reason):
        self.get_logger().warning(f'not recording {topic}: {reason}')

    def discovery_timer_callback(self):
        """Subscribe to the topics that appeared (graph_topics.NewTopics)."""
        for new in self.new_topics.poll(self.filter):
            self.subscribe(new)

    def subscribe(self, new):
        """Record a graph_topics.NewTopic from now on."""
        topic, type_name, msg_type, definition, publishers = new
        type_hash = str(publishers[0].topic_type_hash) or schemas.installed_type_hash(type_name)
        offered = [qos_ros.qos_to_dict(p.qos_profile) for p in publishers]
        channel_id = self.writer.add_topic(
            topic, type_name, definition, qos_yaml.dump_profiles(offered), offered, type_hash)
        self.received[topic] = 0
        self.dds_lost[topic] = 0
        if has_header_first(definition):
            self.grids[channel_id] = (topic, StampGrid())
        if self.own_rig and rig_nodes.SHARED_TOPICS.get(topic) == type_name:
            self.shared[channel_id] = (topic, msg_type)
            self.other_rigs[topic] = 0

        def topic_callback(data):
            self.received[topic] += 1
            self.pending.append((channel_id, data, time.time_ns()))

        def message_lost_callback(status):
            self.dds_lost[topic] += status.total_count_change

        qos = qos_ros.subscription_profile([p.qos_profile for p in publishers],
                                           self.queue_depth)
        events = (SubscriptionEventCallbacks(message_lost=message_lost_callback)
                  if self.counts_dds_lost else None)
        self.subscriptions_by_topic[topic] = self.create_suite_subscription(
            msg_type, topic, topic_callback, qos, immediate=True, event_callbacks=events)
        self.get_logger().info(f'recording {topic} [{type_name}]')

    def write_pending(self):
        """Write what was received since the last time (in the slack between deadlines: an
        MCAP chunk that fills up is finished here, and a file that reaches a split limit
        closed, not inside a subscription callback)."""
        pending, self.pending = self.pending, []
        if not pending:
            return
        grids, shared = self.grids, self.shared
        if shared:
            pending = [message for message in pending if message[0] not in shared
                       or self.own_rig_message(*shared[message[0]], message[1])]
        self.writer.write_many(pending)
        last_ns = self.silent_topics.last_ns
        for channel_id, data, log_ns in pending:
            grid = grids.get(channel_id)
            if grid is not None:
                grid[1].add(data)
                last_ns[grid[0]] = log_ns

    def own_rig_message(self, topic, msg_type, data):
        """Whether a message of a shared topic belongs to this recorder's rig (counted if not)."""
        try:
            keep = rig_nodes.belongs_to(topic, deserialize_message(data, msg_type), self.own_rig)
        except Exception:          # undecodable: recorded as it came, not judged
            return True
        if not keep:
            self.other_rigs[topic] += 1
        return keep

    def flush_timer_callback(self):
        self.write_pending()
        if self.writer.message_count != self.written_at_last_flush:
            self.writer.flush()
            self.written_at_last_flush = self.writer.message_count

    def accounting(self):
        received = sum(self.received.values())
        written = self.writer.message_count
        other_rigs = sum(self.other_rigs.values())
        return {'received': received, 'written': written,
                'write_failed': received - written - len(self.pending) - other_rigs,
                'other_rigs': other_rigs,
                'missing': sum(grid.missing for _, grid in self.grids.values()),
                'dds_lost': sum(self.dds_lost.values()) if self.counts_dds_lost else 'n/a'}

    def missing_by_topic(self):
        return {topic: grid.missing for topic, grid in self.grids.values() if grid.missing}

    @staticmethod
    def lost(counts):
        """Messages lost in all: the grid count and the middleware's count see the same
        samples where both see them (a reliable writer's GAP), so the larger one counts."""
        dds_lost = counts['dds_lost'] if isinstance(counts['dds_lost'], int) else 0
        return counts['write_failed'] + max(counts['missing'], dds_lost)

    def silent(self):
        """'topic for N s' of each topic silent while published (clutch_bag.silent_topics)."""
        return ', '.join(f'{topic} for {seconds:.1f} s' for topic, seconds in
                         self.silent_topics.silent(self.count_publishers).items())

    def status(self):
        """This recorder's status for /diagnostics: its accounting so far, and the topics
        silent while published."""
        counts = self.accounting()
        lost = self.lost(counts)
        silent = self.silent()
        message = f'{lost} messages lost' if lost else 'recording, no loss'
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if lost or silent else DiagnosticStatus.OK,
            name=f'{self.get_fully_qualified_name()}: bag recording', hardware_id=str(self.writer.bag_dir),
            message=f'{message}; silent while published: {silent}' if silent else message)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in counts.items()]
        status.values.append(KeyValue(key='silent topics', value=silent or 'none'))
        status.values += [KeyValue(key='topics', value=str(len(self.subscriptions_by_topic))),
                          KeyValue(key='bag', value=str(self.writer.bag_dir)),
                          KeyValue(key='files', value=str(self.writer.file_count))]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        return array

    def diagnostics_timer_callback(self):
        self.diagnostics_publisher.publish(self.status())

    def finish(self, reason):
        self.drain_backlog()
        self.close_bag()

    def drain_backlog(self):
        """Before the bag closes: take what the middleware still holds for this recorder (a
        recorder at normal priority beside a SCHED_FIFO dynamics node, or one a CLI tool
        slowed down, can be seconds behind; its backlog used to be dropped at Ctrl-C, and
        the tail it never wrote was counted nowhere), until nothing has come for
        DRAIN_QUIET_S, DRAIN_MAX_S at most, so that a Ctrl-C still finalizes the bag
        within seconds whatever keeps publishing."""
        executor = self.executor
        # alone in its process only: a composed suite's recorder gets the others' last
        # messages in-process (node_main.finish_nodes), and spinning here would run them on
        if executor is None or self.closed or len(executor.get_nodes()) != 1:
            return
        start = time.monotonic()
        quiet_since, before = start, self.total_received()
        at_stop = before
        while time.monotonic() - start < DRAIN_MAX_S:
            try:
                executor.spin_once(timeout_sec=0.02)
            except Exception:       # the bag matters more than one late callback
                break
            now, received = time.monotonic(), self.total_received()
            if received != before:
                quiet_since, before = now, received
                if len(self.pending) > 1000:
                    self.write_pending()
            elif now - quiet_since >= DRAIN_QUIET_S:
                break
        self.drained = self.total_received() - at_stop

    def record_final_status(self):
        """Record this recorder's last status in its own bag, as if it had come back over
        /diagnostics (a short run can end before the 1 Hz status is recorded; its copy over
        DDS would come after the bag closed); returns it for publishing after the close."""
        subscription = self.subscriptions_by_topic.get('/diagnostics')
        if subscription is None:    # /diagnostics not recorded (filtered, or not seen yet)
            return None
        final_status = self.status()
        subscription.local_sink.callback(serialize_message(final_status))   # topic_callback
        return final_status

    def total_received(self):
        return sum(self.received.values())

    def close_bag(self):
        """Finalize the bag and report the accounting; returns True when nothing was lost."""
        if self.closed:
            return True
        self.closed = True
        self.write_pending()
        final_status = self.record_final_status()
        self.write_pending()
        self.writer.close()
        if final_status is not None:
            self.diagnostics_publisher.publish(final_status)
        counts = self.accounting()
        lost = self.lost(counts)
        missing = ', '.join(f'{topic} {n}' for topic, n in self.missing_by_topic().items())
        other = ', '.join(f'{topic} {n}' for topic, n in self.other_rigs.items() if n)
        files = f' in {self.writer.file_count} files' if self.writer.file_count > 1 else ''
        silent = self.silent()
        summary = (f'bag {self.writer.bag_dir}: {counts["written"]} messages on '
                   f'{len(self.subscriptions_by_topic)} topics{files}; received {counts["received"]},'
                   f' written {counts["written"]}, lost {lost} (write failures '
                   f'{counts["write_failed"]}, missing from the period grid {counts["missing"]}'
                   f'{f" ({missing})" if missing else ""}, middleware {counts["dds_lost"]})'
                   f'{f"; {self.drained} taken after the stop" if self.drained else ""}'
                   f'{f"; {other} of other rigs not recorded" if other else ""}'
                   f'{f"; silent while published: {silent}" if silent else ""}')
        print(summary, file=sys.stderr, flush=True)
        return lost == 0


def main(args=None):
    return run_nodes([Recorder], args, prog='recorder', description=__doc__,
                     epilog='example: recorder --ros-args -p output:=bags/run1 -p exclude_regex:=/rosout')


if __name__ == '__main__':
    sys.exit(main())
