"""Benchmark of dynamics_node in realtime mode: starts the installed node at 1 kHz for about
10 s of wall time with a 1 kHz clamp_load publisher (the Table A1 ramp, then held), and prints
the share of periods on time, lateness percentiles, overruns, late periods and the node's CPU.

    source scripts/env.sh && python benchmarks/bench_dynamics_node.py [--seconds 10]

Lateness and overruns are the node's own figures (from /diagnostics, measured against each
period's wall-clock due time); the controller answers every /clock it receives with a command.
"""
import argparse
import math
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from ament_index_python.packages import get_package_prefix
from clutch_msgs.msg import ClampLoad
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock

from clutch_common.qos import SUITE_QOS

TABLE_A1_N = (400.0, 900.0, 2250.0, 3750.0, 5000.0, 7000.0, 10000.0)


def cpu_seconds(pid):
    """User + system CPU time [s] of a process (from /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=10.0, help='simulated = wall seconds to run')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    exe = Path(get_package_prefix('clutch_dynamics')) / 'lib' / 'clutch_dynamics' / 'dynamics_node'
    log = tempfile.TemporaryFile('w+')
    proc = subprocess.Popen([str(exe), '--ros-args', '-p', f'duration_s:={args.seconds}',
                             '-p', "accepted_source_id:=''"], stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)
    rclpy.init()
    node = rclpy.create_node('bench_dynamics_node')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    clocks, diagnostics = [], []
    publisher = node.create_publisher(ClampLoad, 'clamp_load', SUITE_QOS)

    def on_clock(msg):            # an external controller answering each /clock
        t = msg.clock.sec + msg.clock.nanosec * 1e-9
        load = float(np.interp(t, np.linspace(0.0, 0.5, len(TABLE_A1_N)), TABLE_A1_N))
        command = ClampLoad(clamp_load=load, pedal_position=math.nan, source_id='bench')
        command.header.stamp = msg.clock
        publisher.publish(command)
        clocks.append(t)
    node.create_subscription(Clock, '/clock', on_clock, SUITE_QOS)
    node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: diagnostics.extend(
        {kv.key: kv.value for kv in s.values} for s in m.status if s.hardware_id == 'clutch_dynamics'), 10)
    cpu_start, wall_start = None, None
    try:
        while proc.poll() is None:
            executor.spin_once(timeout_sec=0.05)
            if cpu_start is None and clocks:
                cpu_start, wall_start = cpu_seconds(proc.pid), time.monotonic()
            if cpu_start is not None:
                cpu_end, wall_end = cpu_seconds(proc.pid), time.monotonic()
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 2)
        proc.wait()
        node.destroy_node()
        rclpy.try_shutdown()
    if not diagnostics or not clocks:
        log.seek(0)
        raise SystemExit(f'no output from dynamics_node:\n{log.read()}')
    final = diagnostics[-1]
    periods = int(final['periods'])
    late = int(final['late periods'])
    windows = [d for d in diagnostics if 'lateness p99 [ms]' in d]
    p50 = np.median([float(d['lateness p50 [ms]']) for d in windows])
    p99 = max(float(d['lateness p99 [ms]']) for d in windows)
    jitter = max(float(d['tick jitter p99 [ms]']) for d in windows if 'tick jitter p99 [ms]' in d)
    print(f'dynamics_node realtime at 1 kHz for {periods / 1000:.1f} s simulated')
    print(f'  periods published          {periods}  (/clock answered by the controller: {len(clocks)})')
    print(f'  on time (<= 1 period late)  {100.0 * (periods - late) / periods:.2f} %  '
          f'({late} late periods)')
    print(f'  lateness p50 / worst-window p99   {p50:.3f} / {p99:.3f} ms  (node, vs. wall due time)')
    print(f'  tick jitter worst-window p99      {jitter:.3f} ms')
    print(f'  overruns (ticks that caught up)   {final["overruns"]}, max lag {final["max lag [periods]"]} periods')
    print(f'  node CPU                    {100.0 * (cpu_end - cpu_start) / (wall_end - wall_start):.1f} % '
          f'of one core')
    print(f'  exit code                   {proc.returncode}')


if __name__ == '__main__':
    main()
