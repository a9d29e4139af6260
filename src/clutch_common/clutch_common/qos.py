"""The suite's QoS profiles, defined once.

Data topics (clamp_load, driveline_state, clutch_contact, clutch_temperatures, /clock):
RELIABLE, KEEP_LAST 1000, VOLATILE, in both time modes, so that every publisher and
subscriber of the suite matches; the depth is the lockstep look-ahead the profile player
may publish ahead of /clock and the backlog a reader may fall behind by.
/diagnostics: the ROS default (RELIABLE, KEEP_LAST 10, VOLATILE).
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SUITE_DEPTH = 1000
SUITE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SUITE_DEPTH,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
