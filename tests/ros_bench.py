"""A test-side rclpy node in its own context and executor (one per test), so tests never
share rclpy's global context and can spin deterministically with timeouts. The executor is
rclpy's EventsExecutor: a test that takes 1 kHz topics in Python keeps up beside CPU-bound
processes (the SingleThreadedExecutor's wait-set round per message cost a loaded test
process enough to fall behind and lose what its reader history could not hold)."""
import time

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from clutch_common.stamps import join_ns, split_ns


#: how long [s] to spin once our side of a DDS match is seen: the other process's side lags
#: it, and what is sent to or by it before its side has matched is lost (a CI run lost
#: thermal_node answers this way)
MATCH_SETTLE_S = 1.0
#: the tests' readers keep every sample that reaches the process (like the recorder): a test
#: starved by a busy machine for over a second must not lose what a node published
READER_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)


def set_stamp(stamp, ns):
    """Fill a builtin_interfaces/Time from integer nanoseconds."""
    stamp.sec, stamp.nanosec = split_ns(ns)


def stamp_ns(header):
    """Integer nanoseconds of a std_msgs/Header stamp."""
    return join_ns(header.stamp.sec, header.stamp.nanosec)


class TestNode:
    """Owns a context, a node and an EventsExecutor; close() tears all down."""

    __test__ = False     # not a pytest class

    def __init__(self, name):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, condition, timeout_s, period_s=0.02):
        """Spin until condition() holds or timeout_s passes; returns condition()."""
        deadline = time.monotonic() + timeout_s
        while not condition() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=period_s)
        return condition()

    def spin_for(self, seconds, period_s=0.01):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=period_s)

    def settle_matches(self):
        """Spin MATCH_SETTLE_S once this node sees its matches, for the peer's side of them."""
        self.spin_for(MATCH_SETTLE_S)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


class OrdinaryController(TestNode):
    """A clamp-load controller written the ordinary way: a timer at rate_hz publishing
    load_of(t) [N] (t [s] since its first tick), stamped with its node's clock (the system
    clock: no use_sim_time), RELIABLE depth 10 like `ros2 topic pub`."""

    def __init__(self, source_id, load_of, rate_hz=1000.0, name='my_clutch_controller'):
        import math
        from clutch_msgs.msg import ClampLoad
        super().__init__(name)
        self.publisher = self.node.create_publisher(ClampLoad, 'clamp_load', 10)
        self.sent = []
        start = []

        def tick():
            now = self.node.get_clock().now()
            if not start:
                start.append(now)
            t_s = (now - start[0]).nanoseconds * 1e-9
            message = ClampLoad(clamp_load=float(load_of(t_s)), pedal_position=math.nan,
                                source_id=source_id)
            message.header.stamp = now.to_msg()
            self.publisher.publish(message)
            self.sent.append((now.nanoseconds, message.clamp_load))
        self.node.create_timer(1.0 / rate_hz, tick)

    def spin_while(self, condition, period_s=0.005):
        while condition():
            self.executor.spin_once(timeout_sec=period_s)
