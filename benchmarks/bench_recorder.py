"""Benchmark: the recorder against the suite's four topics at 1 kHz each.

Publishes DrivelineState (9 coordinates), ClutchContact, ClampLoad and ClutchTemperatures
at ``--rate-hz`` each for ``--duration-s`` from this process, records them with the
installed ``recorder`` (one subprocess), then prints messages/s published, received and
written, the loss and the recorder's CPU use (utime + stime from /proc/<pid>/stat).

    source scripts/env.sh && python benchmarks/bench_recorder.py [--executor single_threaded]
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix
from clutch_msgs.msg import ClampLoad, ClutchContact, ClutchTemperatures, DrivelineState
from rclpy.qos import QoSProfile, ReliabilityPolicy

NAMES = ['engine', 'flywheel', 'clutch_disc', 'gearbox', 'differential', 'left_half_shaft',
         'left_wheel', 'right_half_shaft', 'right_wheel']
TOPICS = {'driveline_state': DrivelineState, 'clutch_contact': ClutchContact,
          'clamp_load': ClampLoad, 'clutch_temperatures': ClutchTemperatures}


def cpu_seconds(pid):
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def sample_messages():
    drive = DrivelineState(inertia_names=NAMES, angle=[1.0] * 9, angular_velocity=[2.0] * 9,
                           angular_acceleration=[3.0] * 9, vehicle_speed=4.0)
    return {'driveline_state': drive, 'clutch_contact': ClutchContact(lining='new'),
            'clamp_load': ClampLoad(clamp_load=1.0, source_id='bench'),
            'clutch_temperatures': ClutchTemperatures(lining='new')}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rate-hz', type=float, default=1000.0)
    parser.add_argument('--duration-s', type=float, default=10.0)
    parser.add_argument('--executor', default='events', choices=['events', 'single_threaded'])
    parser.add_argument('--compression', default='none', choices=['none', 'zstd', 'lz4'])
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 80))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    bag = Path(tempfile.mkdtemp(prefix='bench_recorder_')) / 'bag'
    exe = Path(get_package_prefix('clutch_bag')) / 'lib' / 'clutch_bag' / 'recorder'
    recorder = subprocess.Popen(
        [str(exe), '--ros-args', '-p', f'output:={bag}', '-p', f'executor:={args.executor}',
         '-p', f'compression:={args.compression}', '-p', 'discovery_period_s:=0.1',
         '-p', 'include_regex:=/(driveline_state|clutch_contact|clamp_load|clutch_temperatures)'],
        stderr=subprocess.PIPE, text=True, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node('bench_publisher')
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    publishers = {t: node.create_publisher(cls, t, qos) for t, cls in TOPICS.items()}
    deadline = time.monotonic() + 20.0
    while any(p.get_subscription_count() == 0 for p in publishers.values()):
        if time.monotonic() > deadline:
            sys.exit('recorder did not subscribe within 20 s')
        time.sleep(0.05)
    messages = sample_messages()
    period = 1.0 / args.rate_hz
    n = round(args.duration_s * args.rate_hz)
    cpu_start = cpu_seconds(recorder.pid)
    start = time.monotonic()
    for k in range(n):
        for topic, publisher in publishers.items():
            publisher.publish(messages[topic])
        wait = start + (k + 1) * period - time.monotonic()
        if wait > 0:
            time.sleep(wait)
    elapsed = time.monotonic() - start
    time.sleep(1.0)                              # drain
    cpu = cpu_seconds(recorder.pid) - cpu_start
    os.killpg(recorder.pid, signal.SIGINT)
    _, err = recorder.communicate(timeout=30)
    node.destroy_node()
    rclpy.try_shutdown()
    match = re.search(r'received (\d+), written (\d+), lost (\d+)', err)
    if not match:
        sys.exit(f'no accounting line from the recorder:\n{err}')
    received, written, lost = map(int, match.groups())
    published = n * len(TOPICS)
    print(f'executor {args.executor}, compression {args.compression}, '
          f'{len(TOPICS)} topics x {args.rate_hz:g} Hz for {elapsed:.2f} s')
    print(f'published {published} ({published / elapsed:.0f} msg/s), received {received} '
          f'({received / elapsed:.0f} msg/s), written {written} ({written / elapsed:.0f} msg/s)')
    print(f'loss: {published - written} messages ({100.0 * (published - written) / published:.3f} %)'
          f'; recorder reported lost {lost}')
    print(f'recorder CPU: {100.0 * cpu / (elapsed + 1.0):.1f} % of one core '
          f'(over the publishing time + 1 s drain)')
    print(f'bag size: {sum(f.stat().st_size for f in bag.iterdir()) / 1e6:.1f} MB')
    shutil.rmtree(bag.parent)


if __name__ == '__main__':
    main()
