"""A host outside the rig (tests/test_two_hosts.py): for SECONDS it tries to command the
clutch (clamp_load LOAD [N] at 100 Hz, forging the rig's accepted source_id) and listens to
driveline_state and clutch_contact; then prints one JSON line of what it saw.

Run in a network namespace with the discovery environment under test:
    python two_hosts_outsider.py SECONDS LOAD
"""
import json
import sys
import time

import rclpy
from clutch_msgs.msg import ClampLoad, ClutchContact, DrivelineState
from clutch_common.qos import SUITE_QOS


def main():
    seconds, load = float(sys.argv[1]), float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node('outsider')
    publisher = node.create_publisher(ClampLoad, 'clamp_load', SUITE_QOS)
    received = {'driveline_state': 0, 'clutch_contact': 0}
    for topic, msg_type in (('driveline_state', DrivelineState), ('clutch_contact', ClutchContact)):
        node.create_subscription(msg_type, topic,
                                 lambda _, topic=topic: received.__setitem__(topic, received[topic] + 1),
                                 SUITE_QOS)
    end = time.monotonic() + seconds
    sent = 0
    while time.monotonic() < end:
        message = ClampLoad(clamp_load=load, pedal_position=0.0, source_id='profile_player')
        message.header.stamp = node.get_clock().now().to_msg()
        publisher.publish(message)
        sent += 1
        rclpy.spin_once(node, timeout_sec=0.01)
    seen = {topic: node.count_publishers(topic) for topic in received}
    print(json.dumps({'sent': sent, 'received': received, 'publishers_seen': seen,
                      'clamp_load_subscribers': publisher.get_subscription_count()}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
