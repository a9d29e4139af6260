"""The suite's QoS profiles, defined once.

Data topics (clamp_load, driveline_state, clutch_contact, clutch_temperatures, /clock):
RELIABLE, VOLATILE, in both time modes, so that every publisher and subscriber of the
suite matches. Subscriptions keep the last 1000 (SUITE_QOS: the lockstep look-ahead the
profile player may publish ahead of /clock). Publishers keep the last WRITER_DEPTH samples
(SUITE_WRITER_QOS): what a reliable reader in another process may fall behind by before
the writer drops a sample it never acknowledged, 10 s at 1 kHz. 1000 (one second) was too
short for a recorder or thermal node at normal priority beside a SCHED_FIFO dynamics node
while `ros2 param dump` or `ros2 topic hz` start up (issue 24: 736 messages lost); a
backlog costs memory only while a reader is behind (about 0.7 kB a sample). A publish never
blocks (keep-last). The thermal node reads clutch_contact as deep (STREAM_READER_QOS): a
contact that reached its process is not overwritten before it is taken unless the node is
10 s behind (then the gap is counted: missed contacts).
/diagnostics: the ROS default (RELIABLE, KEEP_LAST 10, VOLATILE).
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SUITE_DEPTH = 1000
SUITE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SUITE_DEPTH,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
WRITER_DEPTH = 10000
SUITE_WRITER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=WRITER_DEPTH,
                              reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)
STREAM_READER_QOS = SUITE_WRITER_QOS      # a reader as deep as the writers (module doc)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)


def compatible(publisher_qos, subscription_qos):
    """False when a subscription of subscription_qos can never match a publisher of
    publisher_qos: it asks for RELIABLE from a BEST_EFFORT publisher, or for TRANSIENT_LOCAL
    from a VOLATILE one (DDS's request-offered rule for the two policies the suite and ROS
    tools set). Not rclpy's qos_check_compatible: on a profile from the graph
    (get_subscriptions_info_by_topic) it reads the infinite deadline and liveliness lease as
    set and calls every default subscriber incompatible with a default publisher."""
    if (subscription_qos.reliability == ReliabilityPolicy.RELIABLE
            and publisher_qos.reliability == ReliabilityPolicy.BEST_EFFORT):
        return False
    return not (subscription_qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
                and publisher_qos.durability == DurabilityPolicy.VOLATILE)
