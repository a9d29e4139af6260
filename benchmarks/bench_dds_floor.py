"""Benchmark: what one rclpy + Fast DDS message delivery costs here, and the real-time factor
that cost allows the lockstep suite at best.

One publisher process sends a DrivelineState (--count of them, paced at --rate-hz and then
back to back; RELIABLE KEEP_LAST 1000 like the suite) to --subscribers subscriber processes (EventsExecutor,
typed or raw like the recorder). The CPU of every process (/proc, user + system) divided by
the messages gives the cost of publishing to that many readers and of taking one message.

The suite's lockstep period is 5 publishes and 9 deliveries (clamp_load -> dynamics,
recorder; driveline_state -> recorder; clutch_contact -> thermal, recorder;
clutch_temperatures -> dynamics, recorder; /clock -> profile_player, recorder). With the
costs measured here that is a CPU floor per simulated period, before any model or node
logic, and so an upper bound on the real-time factor on this machine's cores. Paced, every
message wakes a sleeping process; back to back, the wake-ups are shared by many messages.

Run:  source scripts/env.sh && python benchmarks/bench_dds_floor.py [--rate-hz 1000]
"""
import argparse
import os
import subprocess
import sys
import time

import rclpy
from clutch_msgs.msg import DrivelineState
from rclpy.experimental import EventsExecutor

from bench_common import cpu_seconds
from clutch_common.qos import SUITE_QOS

PUBLISHES_PER_PERIOD, DELIVERIES_PER_PERIOD = 5, 9


def sample_message():
    msg = DrivelineState(inertia_names=['engine', 'flywheel', 'disc', 'gearbox', 'differential',
                                        'half_shaft_l', 'half_shaft_r', 'wheel_l', 'wheel_r'])
    msg.angle = msg.angular_velocity = msg.angular_acceleration = [1.0] * 9
    return msg


def subscriber(count):
    """Take count messages raw, like the recorder (or give up after a quiet 5 s), then exit."""
    rclpy.init()
    node = rclpy.create_node(f'floor_subscriber_{os.getpid()}')
    taken = [0]
    node.create_subscription(DrivelineState, 'floor', lambda _: taken.__setitem__(0, taken[0] + 1),
                             SUITE_QOS, raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    last, last_change = 0, time.monotonic()
    while taken[0] < count and time.monotonic() - last_change < 5.0:
        executor.spin_once(timeout_sec=0.2)
        if taken[0] != last:
            last, last_change = taken[0], time.monotonic()
    print(taken[0])


def measure(subscribers, count, rate_hz):
    """(publish CPU per message [us], [take CPU per message [us] per subscriber], received)."""
    children = [subprocess.Popen([sys.executable, __file__, '--subscriber', str(count)],
                                 stdout=subprocess.PIPE, text=True) for _ in range(subscribers)]
    node = rclpy.create_node('floor_publisher')
    publisher = node.create_publisher(DrivelineState, 'floor', SUITE_QOS)
    deadline = time.monotonic() + 20.0
    while publisher.get_subscription_count() < subscribers and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)                                     # let discovery settle
    message = sample_message()
    pids = [child.pid for child in children] + [os.getpid()]
    before = [cpu_seconds(pid) for pid in pids]
    start = time.monotonic()
    for k in range(count):
        publisher.publish(message)
        if rate_hz:
            time.sleep(max(0.0, start + (k + 1) / rate_hz - time.monotonic()))
    time.sleep(0.5)
    after = [cpu_seconds(pid) for pid in pids]
    received = [int(child.communicate(timeout=30)[0] or 0) for child in children]
    node.destroy_node()
    per_message = [1e6 * (b - a) / count for a, b in zip(before, after)]
    return per_message[-1], per_message[:-1], received


def floor(rate_hz, count):
    """Measure 1 and 2 subscribers at rate_hz (0: back to back) and print the period floor."""
    paced = f'{rate_hz:g} Hz' if rate_hz else 'back to back (bursts)'
    print(f'{count} DrivelineState messages {paced}, RELIABLE KEEP_LAST 1000, EventsExecutor '
          'raw subscribers in their own processes:')
    costs = {}
    for subscribers in (1, 2):
        publish_us, take_us, received = measure(subscribers, count, rate_hz)
        costs[subscribers] = (publish_us, sum(take_us) / subscribers)
        print(f'  {subscribers} subscriber(s): publish (typed) {publish_us:5.1f} us CPU per message, '
              f'take (raw) {costs[subscribers][1]:5.1f} us per message and subscriber, '
              f'received {received}')
    publish_us, take_us = costs[2]
    floor_us = DELIVERIES_PER_PERIOD * (publish_us / 2 + take_us)   # 2 readers per publish
    cores = os.cpu_count()
    print(f'  suite lockstep period ({PUBLISHES_PER_PERIOD} publishes, {DELIVERIES_PER_PERIOD} '
          f'deliveries): >= {floor_us:.0f} us CPU for the messages alone -> at most '
          f'{1000.0 * cores / floor_us:.1f}x real time on {cores} cores')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate-hz', type=float, default=1000.0, help='paced publish rate [Hz]')
    parser.add_argument('--count', type=int, default=5000, help='messages per measurement')
    parser.add_argument('--subscriber', type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.subscriber is not None:
        return subscriber(args.subscriber)
    rclpy.init()
    for rate_hz in (args.rate_hz, 0.0):
        floor(rate_hz, args.count)
    print('(at most: perfect parallelism assumed; the dynamics -> thermal -> dynamics chain of '
          'each lockstep period is serial)')
    rclpy.shutdown()


if __name__ == '__main__':
    main()
