"""Flood: an outside publisher sends clamp_load at --rate-hz (default 10 kHz) to dynamics_node
running realtime at 1 kHz for --seconds (default 20). Prints the node's period figures
(on-time share, overruns, lateness), its RSS at start and end (/proc), the flood actually
sent, and the node's clamp_load counters (received, accepted, excess over periods, stale...).

    source scripts/env.sh && python benchmarks/bench_flood.py [--seconds 20] [--rate-hz 10000]

The flood is stamped with the node's latest /clock, source profile_player (so it is the
accepted source: the worst case, every message is validated and queued).
"""
import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix
from clutch_msgs.msg import ClampLoad
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock

from clutch_common.qos import SUITE_QOS


def rss_kib(pid):
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1])
    return 0


def run_flood(seconds, rate_hz, report=print):
    """Start dynamics_node, flood it, return (figures dict, node diagnostics values)."""
    exe = Path(get_package_prefix('clutch_dynamics')) / 'lib' / 'clutch_dynamics' / 'dynamics_node'
    log = tempfile.TemporaryFile('w+')
    proc = subprocess.Popen([str(exe), '--ros-args', '-p', f'duration_s:={seconds + 3.0}'],
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_flood', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    clock, diagnostics, contacts = [None], [], [0]
    node.create_subscription(Clock, '/clock', lambda m: clock.__setitem__(0, m.clock), SUITE_QOS)
    node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: diagnostics.extend(
        {kv.key: kv.value for kv in s.values} for s in m.status if s.hardware_id == 'clutch_dynamics'), 10)
    publisher = node.create_publisher(ClampLoad, 'clamp_load', SUITE_QOS)
    try:
        deadline = time.monotonic() + 60.0
        while clock[0] is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if clock[0] is None:
            log.seek(0)
            raise RuntimeError('dynamics_node did not start:\n' + log.read())
        executor.spin_once(timeout_sec=1.0)
        rss_start = rss_kib(proc.pid)
        sent, start = 0, time.monotonic()
        batch = max(1, round(rate_hz / 1000))          # messages per millisecond
        while time.monotonic() - start < seconds:
            for _ in range(batch):
                msg = ClampLoad(clamp_load=3000.0, pedal_position=0.5, source_id='profile_player')
                msg.header.stamp = clock[0]
                publisher.publish(msg)
                sent += 1
            executor.spin_once(timeout_sec=0.0)
            time.sleep(max(0.0, start + sent / rate_hz - time.monotonic()))
        elapsed = time.monotonic() - start
        rss_end = rss_kib(proc.pid)
        before = len(diagnostics)
        deadline = time.monotonic() + 3.0
        while len(diagnostics) < before + 2 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        alive = proc.poll() is None
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        if proc.poll() is None:
            os.killpg(proc.pid, 2)
            proc.wait(10)
    figures = {'sent': sent, 'sent_rate_hz': sent / elapsed, 'rss_start_kib': rss_start,
               'rss_end_kib': rss_end, 'alive': alive}
    return figures, (diagnostics[-1] if diagnostics else {})


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=20.0, help='flood duration [s]')
    parser.add_argument('--rate-hz', type=float, default=10000.0, help='flood rate [Hz]')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    figures, values = run_flood(args.seconds, args.rate_hz)
    periods = int(values.get('periods', 0))
    late = int(values.get('late periods', 0))
    print(f"flood: {figures['sent']} clamp_load sent in {args.seconds:g} s "
          f"({figures['sent_rate_hz']:.0f} Hz); node alive at the end: {figures['alive']}")
    print(f"dynamics_node RSS: {figures['rss_start_kib'] / 1024:.1f} MiB at start, "
          f"{figures['rss_end_kib'] / 1024:.1f} MiB at end "
          f"({(figures['rss_end_kib'] - figures['rss_start_kib']) / 1024:+.1f} MiB)")
    print(f"periods {periods}, late {late} (on time {100 * (1 - late / max(periods, 1)):.2f} %), "
          f"overruns {values.get('overruns')}, max lag {values.get('max lag [periods]')} periods, "
          f"lateness p99 {values.get('lateness p99 [ms]')} ms (last window)")
    print('clamp_load counters: ' + ', '.join(
        f"{key.removeprefix('clamp_load ')} {value}" for key, value in values.items()
        if key.startswith('clamp_load ')))


if __name__ == '__main__':
    main()
