"""suite_monitor: the runner's own small ROS node.

It watches the graph (has the recorder subscribed to a topic yet?), announces the dynamics
node's topics before that node exists (publishers that never publish: the recorder then
subscribes to them in time), and reads the simulated time off the dynamics node's
/diagnostics (1 Hz) for the progress line — /diagnostics rather than /clock, so that the
runner adds no 1 kHz subscriber to the pipeline it measures.
"""
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node


class SuiteMonitor(Node):
    """Graph queries and progress for run_suite; spun by the runner's loop."""

    def __init__(self):
        super().__init__('run_suite_monitor')
        self.sim_time_s = None          # latest 't [s]' of the dynamics node's diagnostics
        self.dynamics_status = ''
        self.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics_callback, 10)

    def diagnostics_callback(self, msg):
        for status in msg.status:
            if status.name.startswith('dynamics_node'):
                values = {kv.key: kv.value for kv in status.values}
                try:
                    self.sim_time_s = float(values.get('t [s]', 'nan'))
                except ValueError:
                    pass
                self.dynamics_status = status.message

    def subscribed(self, topic, node_name='recorder'):
        """True when the graph shows node_name subscribed to topic."""
        return any(info.node_name == node_name
                   for info in self.get_subscriptions_info_by_topic(topic))

    def announce(self, topics):
        """Create publishers (never used) on {topic: message class} with the suite's QoS, so
        that the recorder subscribes to these topics before their real publisher exists."""
        from clutch_dynamics.dynamics_ros import LOCKSTEP_QOS
        self.placeholders = [self.create_publisher(msg_type, topic, LOCKSTEP_QOS)
                             for topic, msg_type in topics.items()]
