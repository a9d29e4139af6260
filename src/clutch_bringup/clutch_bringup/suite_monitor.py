"""suite_monitor: the runner's own small ROS node.

It reads the simulated time off the dynamics node's /diagnostics (1 Hz) for the progress
line: /diagnostics rather than /clock, so that the runner adds no 1 kHz subscriber to the
pipeline it measures.
"""
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node


class SuiteMonitor(Node):
    """Progress for run_suite; spun by the runner's loop."""

    def __init__(self):
        super().__init__('run_suite_monitor')
        self.sim_time_s = None          # latest 't [s]' of the dynamics node's diagnostics
        self.dynamics_status = ''
        self.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics_callback, 10)

    def diagnostics_callback(self, msg):
        for status in msg.status:
            if status.name.endswith('dynamics_node: driveline'):
                values = {kv.key: kv.value for kv in status.values}
                try:
                    self.sim_time_s = float(values.get('t [s]', 'nan'))
                except ValueError:
                    pass
                self.dynamics_status = status.message
