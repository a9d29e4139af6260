"""Benchmark: profile_player in realtime at 1 kHz — achieved rate and jitter.

Starts the installed profile_player (its own process group, ROS_DOMAIN_ID from the
environment or 0..), subscribes from this process, and prints the inter-arrival interval
percentiles seen by the subscriber and the player's own /diagnostics figures
(publish-callback intervals on its steady clock, last full 1 s window).

    source scripts/env.sh && python benchmarks/bench_profile_player.py --seconds 5
"""
import argparse
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import rclpy
from ament_index_python.packages import get_package_prefix
from clutch_msgs.msg import ClampLoad
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from clutch_common.qos import SUITE_QOS


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=5.0, help='measurement time [s] (default 5)')
    parser.add_argument('--rate-hz', type=float, default=1000.0, help='player rate [Hz] (default 1000)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    exe = Path(get_package_prefix('clutch_driver_input')) / 'lib' / 'clutch_driver_input' / 'profile_player'
    player = subprocess.Popen([str(exe), '--ros-args', '-p', f'period_s:={1.0 / args.rate_hz}',
                               '-p', 'profile:=gkinis2019_fig8_consecutive', '-p', "wait_for_subscriber:=''",
                               '-p', 'on_end:=hold'],   # --seconds may outlast the profile
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node('bench_profile_player')
    arrivals_ns, diagnostics = [], []
    node.create_subscription(ClampLoad, 'clamp_load', lambda m: arrivals_ns.append(time.monotonic_ns()), SUITE_QOS)
    node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        deadline = time.monotonic() + 15.0
        while len(arrivals_ns) < 100 and time.monotonic() < deadline:   # discovery and warm-up
            executor.spin_once(timeout_sec=0.01)
        arrivals_ns.clear()
        diagnostics.clear()
        deadline = time.monotonic() + args.seconds
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
    finally:
        os.killpg(player.pid, signal.SIGINT)
        player.wait(10)
        node.destroy_node()
        rclpy.try_shutdown()
    intervals_ms = np.diff(np.array(arrivals_ns)) / 1e6
    if intervals_ms.size == 0:
        print('no messages received')
        return 1
    print(f'profile_player realtime, target {args.rate_hz:g} Hz, {args.seconds:g} s measured')
    print(f'subscriber: {len(arrivals_ns)} messages, achieved {intervals_ms.size / intervals_ms.sum() * 1e3:.1f} Hz; '
          'inter-arrival [ms] p50 {:.3f}  p90 {:.3f}  p99 {:.3f}  max {:.3f}'.format(
              *np.percentile(intervals_ms, [50, 90, 99]), intervals_ms.max()))
    for array in diagnostics[-1:]:
        values = {v.key: v.value for v in array.status[0].values}
        print('player (last 1 s window): rate {rate_achieved_hz} Hz; publish interval [ms] p50 {interval_p50_ms}  '
              'p90 {interval_p90_ms}  p99 {interval_p99_ms}  max {interval_max_ms}; jitter [us] p99 {jitter_p99_us}  '
              'max {jitter_max_us}'.format(**values))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
