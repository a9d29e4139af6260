"""A test-side rclpy node in its own context and executor (one per test), so tests never
share rclpy's global context and can spin deterministically with timeouts."""
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor


def set_stamp(stamp, ns):
    """Fill a builtin_interfaces/Time from integer nanoseconds."""
    stamp.sec, stamp.nanosec = divmod(int(ns), 1_000_000_000)


class TestNode:
    """Owns a context, a node and a SingleThreadedExecutor; close() tears all down."""

    __test__ = False     # not a pytest class

    def __init__(self, name):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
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

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
