"""Benchmark: the whole node suite (profile player, dynamics, thermal, recorder) end to end.

1. lockstep, the paper's engagement (engagement_new, 1 s simulated): real-time factor =
   simulated time / wall time from the dynamics node's "peers matched" to its "duration
   reached" log lines, and the CPU each node used meanwhile (from /proc), which shows
   where the time goes.
2. realtime at 1 kHz (engagement_realtime, --duration s) with the recorder running:
   lateness of each period's driveline_state as the recorder received it (log time minus
   due wall time, the due time anchored at the earliest sample), share of periods on time
   (within one period), p50/p99/max; and the dynamics node's own counters (overruns, late
   periods) from its last /diagnostics in the bag.

Run:  source scripts/env.sh && python benchmarks/bench_suite.py [--duration 5] [--keep DIR]
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from clutch_bag.bag_reader import BagReader, MessageDecoder

LOG_TIME = re.compile(r'\[(\d+\.\d+)\]')
TICK_S = os.sysconf('SC_CLK_TCK')


def run_suite_executable():
    from ament_index_python.packages import get_package_prefix
    return Path(get_package_prefix('clutch_bringup')) / 'lib' / 'clutch_bringup' / 'run_suite'


def cpu_s(pid):
    """User + system CPU [s] a process has used (/proc/PID/stat)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK_S


def node_cpu_s(run_dir):
    """{node: user+system CPU [s]} of the live processes of a run (found by their params file)."""
    marker = str(run_dir / 'params.yaml')
    cpu = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            command = (entry / 'cmdline').read_bytes().decode(errors='replace')
            if marker not in command:
                continue
            name = re.search(r'lib/\w+/(\w+)', command).group(1)
            cpu[name] = cpu_s(entry.name)
        except (OSError, AttributeError, IndexError):
            pass
    return cpu


def log_time(log, text):
    for line in log.read_text(errors='replace').splitlines() if log.exists() else ():
        if text in line:
            return float(LOG_TIME.search(line).group(1))
    return None


def lockstep(out_dir):
    name = 'bench_lockstep'
    proc = subprocess.Popen([str(run_suite_executable()), 'engagement_new', '--output-dir',
                             str(out_dir), '--name', name], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    run_dir, log = out_dir / f'{name}.run', out_dir / f'{name}.run' / 'dynamics_node.log'
    cpu_start, cpu_last = None, {}
    while proc.poll() is None:
        if cpu_start is None and log_time(log, 'peers matched'):
            cpu_start = node_cpu_s(run_dir)
        if cpu_start is not None and not log_time(log, 'duration reached'):
            cpu_last = node_cpu_s(run_dir) or cpu_last
        time.sleep(0.05)
    stderr = proc.stderr.read()
    if proc.returncode != 0:
        sys.exit(f'lockstep run failed ({proc.returncode}):\n{stderr}')
    wall = log_time(log, 'duration reached') - log_time(log, 'peers matched')
    print(f'lockstep, engagement_new (1.0 s simulated, 1 kHz, all nodes + recorder):')
    print(f'  wall {wall:.2f} s -> real-time factor {1.0 / wall:.2f}x (target >= 5x)')
    for node, seconds in sorted(cpu_last.items()):
        used = seconds - (cpu_start or {}).get(node, 0.0)
        print(f'  {node:15s} CPU {used:5.2f} s = {100 * used / wall:3.0f} % of one core')


def realtime(out_dir, duration_s):
    name = 'bench_realtime'
    done = subprocess.run([str(run_suite_executable()), 'engagement_realtime', '--duration',
                           str(duration_s), '--output-dir', str(out_dir), '--name', name],
                          capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f'realtime run failed ({done.returncode}):\n{done.stderr}')
    decoder = MessageDecoder()
    stamps, received, last_diagnostics = [], [], None
    for raw in BagReader(out_dir / name, progress=False).messages({'/driveline_state', '/diagnostics'}):
        msg = decoder.decode(raw)
        if raw.channel.topic == '/driveline_state':
            stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
            received.append(raw.log_time_ns)
        else:
            for status in msg.status:
                if status.name.startswith('dynamics_node'):
                    last_diagnostics = {kv.key: kv.value for kv in status.values}
    stamps, received = np.array(stamps), np.array(received)
    offset = np.min(received - stamps)
    lateness_ms = (received - stamps - offset) / 1e6
    on_time = np.mean(lateness_ms <= 1.0)
    print(f'realtime at 1 kHz, engagement_realtime ({duration_s:g} s, recorder running):')
    print(f'  recorded {len(stamps)} of {int(duration_s * 1000) + 1} periods; lateness at the '
          f'recorder: on time (<= 1 period) {100 * on_time:.1f} %, p50 '
          f'{np.percentile(lateness_ms, 50):.2f} ms, p99 {np.percentile(lateness_ms, 99):.2f} ms, '
          f'max {lateness_ms.max():.2f} ms')
    if last_diagnostics:
        keys = ('periods', 'overruns', 'late periods', 'max lag [periods]', 'lateness p99 [ms]',
                'tick jitter p99 [ms]')
        print('  dynamics_node diagnostics: ' + ', '.join(
            f'{k} {last_diagnostics[k]}' for k in keys if k in last_diagnostics))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=5.0, help='realtime run [s]')
    parser.add_argument('--keep', help='write the bags here instead of a temporary directory')
    args = parser.parse_args()
    out_dir = Path(args.keep or tempfile.mkdtemp(prefix='bench_suite-'))
    try:
        lockstep(out_dir)
        realtime(out_dir, args.duration)
    finally:
        if not args.keep:
            shutil.rmtree(out_dir, ignore_errors=True)


if __name__ == '__main__':
    main()
