"""suite_monitor: the runner's own small ROS node.

It watches the graph (has the recorder subscribed to a topic yet?), starts the profile
player through its ~/start service, and reads the simulated time off the dynamics node's
/diagnostics (1 Hz) for the progress line — /diagnostics rather than /clock, so that the
runner adds no 1 kHz subscriber to the pipeline it measures.
"""
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from std_srvs.srv import Trigger


class SuiteMonitor(Node):
    """Graph queries and progress for run_suite; spun by the runner's loop."""

    def __init__(self):
        super().__init__('run_suite_monitor')
        self.sim_time_s = None          # latest 't [s]' of the dynamics node's diagnostics
        self.dynamics_status = ''
        self.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics_callback, 10)
        self._start_client = None
        self._start_future = None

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

    def request_start(self, service='/profile_player/start'):
        """Call the Trigger service once it is available; True once the call was sent."""
        if self._start_future is not None:
            return True
        if self._start_client is None:
            self._start_client = self.create_client(Trigger, service)
        if not self._start_client.service_is_ready():
            return False
        self._start_future = self._start_client.call_async(Trigger.Request())
        return True

    def start_answer(self):
        """(success, message) of the ~/start call, or None while it is pending."""
        if self._start_future is None or not self._start_future.done():
            return None
        result = self._start_future.result()
        return result.success, result.message
