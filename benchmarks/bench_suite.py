"""Benchmark: the whole node suite (profile player, dynamics, thermal, recorder) end to end,
composed in one process or as separate processes.

  lockstep: the paper's engagement (engagement_new): real-time factor = simulated time /
    wall time from the dynamics node's "peers matched" to its "duration reached" log lines,
    the CPU of the suite's processes per simulated period, and the bag compared with the
    offline coupled simulation (byte for byte).
  realtime: engagement_realtime at 1 kHz with the recorder: the CPU per period of the
    suite's processes (/proc, over the run's steady part), lateness of each period's
    driveline_state as the recorder received it (its receive time minus the sample's stamp,
    both on the system clock), share of periods on time (within one period), p50/p99/max,
    periods recorded of periods run, and in the same run the machine's own floor (the C loop
    of platform_jitter.c under SCHED_FIFO) before and after the suite, with the ratio of
    the late shares; with --max-bag-duration-s the recorder splits its bag, and the worst
    lateness of the periods received around each split (10 ms before a file's first message
    to 50 ms after) is shown.

Run:  source scripts/env.sh
      python benchmarks/bench_suite.py lockstep [--separate] [--coupling-period-s 0.01] [--repeat 3]
      python benchmarks/bench_suite.py realtime [--separate] [--priority 0] [--duration 60]
                                                [--foxglove off|idle|client|stalled]
                                                [--max-bag-duration-s 5]
"""
import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from bench_common import CpuSampler, PlatformFloor
from clutch_bag.bag_reader import BagReader
from clutch_bag.foxglove_bridge import served_url
from clutch_bringup import coupled
from clutch_bringup import scenario as scn
from clutch_bringup.suite_messages import expected_bytes
from clutch_common import cdr
from clutch_common.realtime import DEFAULT_PRIORITY


LOG_TIME = re.compile(r'\[(\d+\.\d+)\]')
REPO = Path(__file__).resolve().parents[1]
#: the programs of the suite's nodes (composed, or a process per node)
NODE_PROGRAMS = {'composed_suite', 'dynamics_node', 'thermal_node', 'profile_player', 'recorder',
                 'foxglove_bridge'}


def run_suite_executable():
    from ament_index_python.packages import get_package_prefix
    return Path(get_package_prefix('clutch_bringup')) / 'lib' / 'clutch_bringup' / 'run_suite'


def write_scenario(out_dir, base, **changes):
    """A copy of a shipped scenario with changes (a dynamics: block is merged)."""
    data = yaml.safe_load(scn.resolve(base).read_text())
    sections = {key: changes.pop(key) for key in ('dynamics', 'recorder') if key in changes}
    data['scenario'].update(changes)
    for key, values in sections.items():
        data['scenario'].setdefault(key, {}).update(values)
    path = out_dir / f'{base}-bench.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def run(path, out_dir, name, composed, foxglove='off'):
    """run_suite the scenario; foxglove (composed only): 'off', or the bridge in the suite's
    process (on a free port) with no client ('idle'), one reading client ('client'), or one
    client that stops reading after 50 messages ('stalled'), on clutch_contact and
    driveline_state."""
    argv = [str(run_suite_executable()), str(path), '--output-dir', str(out_dir), '--name', name,
            '--composed' if composed else '--separate']
    argv += ['--foxglove-port', '0'] if foxglove != 'off' else []
    suite = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    clients = []
    if foxglove in ('client', 'stalled'):
        log = out_dir / f'{name}.run' / 'composed_suite.log'
        while (url := served_url(log.read_text() if log.exists() else '')) is None:
            if suite.poll() is not None:
                sys.exit(f'run failed ({suite.returncode}) before the bridge served:\n'
                         f'{suite.stderr.read()}')
            time.sleep(0.05)
        client = [shutil.which('node'), str(REPO / 'tests' / 'interop_js' / 'live_client.mjs'),
                  url, '3600', '/clutch_contact,/driveline_state']
        clients.append(subprocess.Popen(client + (['--stall-after', '50'] if foxglove == 'stalled' else []),
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    _, stderr = suite.communicate()
    for client in clients:
        client.kill()
        client.wait()
    if suite.returncode != 0:
        sys.exit(f'run failed ({suite.returncode}):\n{stderr}')
    return out_dir / name


def dynamics_log(bag):
    run_dir = bag.with_name(bag.name + '.run')
    for name in ('dynamics_node.log', 'composed_suite.log'):
        if (run_dir / name).exists():
            return (run_dir / name).read_text(errors='replace').splitlines()
    raise FileNotFoundError(run_dir)


def log_time(lines, text):
    return next(float(LOG_TIME.search(line).group(1)) for line in lines if text in line)


def lockstep(args, out_dir):
    coupling = {} if args.coupling_period_s is None else {'thermal_coupling_period_s': args.coupling_period_s}
    path = write_scenario(out_dir, 'engagement_new', duration_s=args.duration, **coupling)
    s = scn.load_scenario(path)
    expected = expected_bytes(coupled.simulate(scn.clamp_loads(s), **scn.simulate_arguments(s)))
    factors = []
    for i in range(args.repeat):
        with CpuSampler(str(out_dir), period_s=0.05) as cpu:
            bag = run(path, out_dir, f'lockstep{i}', not args.separate)
        lines = dynamics_log(bag)
        start, end = log_time(lines, 'peers matched'), log_time(lines, 'duration reached')
        wall = end - start
        factors.append(args.duration / wall)
        nodes_cpu = cpu.rate(start, end, names=NODE_PROGRAMS)
        per_period = (f'{nodes_cpu * wall / (args.duration * 1e3) * 1e6:.0f} us of CPU per '
                      'simulated period' if nodes_cpu is not None else 'CPU n/a (a run too short)')
        recorded = {t: [] for t in ('/driveline_state', '/clutch_contact', '/clutch_temperatures')}
        for raw in BagReader(bag, progress=False).messages(set(recorded)):
            recorded[raw.channel.topic].append(bytes(raw.data))
        equal = all(recorded[t] == expected[t] for t in recorded)
        print(f'  run {i + 1}: {args.duration / wall:.2f}x real time, {per_period}; bag equal to '
              f'the offline simulation: {equal}')
    kind = 'separate processes' if args.separate else 'composed'
    print(f'lockstep, engagement_new ({args.duration:g} s, thermal coupling period '
          f'{s.coupling_periods * s.period_ns / 1e6:g} ms, {kind}, recorder on): real-time factor '
          f'min {min(factors):.2f}x median {np.median(factors):.2f}x max {max(factors):.2f}x')


def realtime(args, out_dir):
    path = write_scenario(out_dir, 'engagement_realtime', duration_s=args.duration,
                          dynamics={'realtime_priority': args.priority},
                          recorder={'discovery_period_s': args.discovery_period_s,
                                    'max_bag_duration_s': args.max_bag_duration_s})
    floor = PlatformFloor()
    try:
        floor_before = floor.run(args.floor_seconds)
        with CpuSampler(str(out_dir)) as cpu:
            bag = run(path, out_dir, 'realtime', not args.separate, args.foxglove)
        floor_after = floor.run(args.floor_seconds)
    finally:
        floor.close()
    period_ns = 1_000_000
    samples = [(cdr.CdrReader(raw.data).header_stamp_ns(), raw.log_time_ns)
               for raw in BagReader(bag, progress=False).messages({'/driveline_state'})]
    lateness = [log_ns - stamp_ns for stamp_ns, log_ns in samples]
    lateness_ms = np.array(lateness[1:]) / 1e6       # the first is the initial state at t = 0
    on_time = np.mean(lateness_ms <= period_ns / 1e6)
    lines = dynamics_log(bag)
    t0 = log_time(lines, 'realtime: t = 0 at')
    window = (t0 + 1.0, t0 + args.duration - 0.5)     # the run's steady part [s, system clock]
    nodes_cpu = cpu.rate(*window, names=NODE_PROGRAMS)
    runner_cpu = cpu.rate(*window, names={'run_suite'})
    kind = 'separate processes' if args.separate else 'composed'
    bridge = '' if args.foxglove == 'off' else f', Foxglove bridge {args.foxglove}'
    print(f'realtime at 1 kHz, engagement_realtime ({args.duration:g} s, {kind}, SCHED_FIFO '
          f'{args.priority or "off"}, recorder on{bridge}):')
    print(f'  CPU per 1 ms period: nodes {cpu_text(nodes_cpu)}, the runner (run_suite) '
          f'{cpu_text(runner_cpu)} (/proc utime + stime over {window[1] - window[0]:.0f} s)')
    print(f'  recorded {len(lateness)} of {int(args.duration * 1000) + 1} periods; on time at the '
          f'recorder (<= 1 period late) {100 * on_time:.2f} %; lateness p50 '
          f'{np.percentile(lateness_ms, 50):.3f} ms, p99 {np.percentile(lateness_ms, 99):.3f} ms, '
          f'max {lateness_ms.max():.3f} ms')
    floor_late = 1 - (floor_before[0] + floor_after[0]) / 2
    ratio = f'{(1 - on_time) / floor_late:.1f}x the floor\'s' if floor_late > 0 else 'n/a (the floor met all)'
    print(f'  the floor (C loop, SCHED_FIFO 30, {args.floor_seconds:g} s) before / after: on time '
          f'{100 * floor_before[0]:.2f} % / {100 * floor_after[0]:.2f} % (worst {floor_before[2]:.1f} / '
          f'{floor_after[2]:.1f} ms); late share of the suite {ratio}')
    if args.max_bag_duration_s:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        starts = [f['starting_time']['nanoseconds_since_epoch'] for f in info['files'][1:]]
        around = [max((late for (_, log_ns), late in zip(samples, lateness)
                       if start - 10_000_000 <= log_ns <= start + 50_000_000), default=0) / 1e6
                  for start in starts]
        print(f'  bag split every {args.max_bag_duration_s:g} s: {len(info["files"])} files; worst '
              f'lateness around each split {", ".join(f"{ms:.1f}" for ms in around)} ms')
    warnings = [line for line in lines if 'SCHED_FIFO' in line or 'mlockall' in line]
    for line in warnings:
        print('  ' + line[line.index(']: ') + 3:] if ']: ' in line else line)


def cpu_text(rate):
    return 'n/a' if rate is None else f'{rate * 1e3:.0f} us ({100 * rate:.1f} % of a core)'   # [s/s] x 1 ms


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('mode', choices=('lockstep', 'realtime'))
    parser.add_argument('--separate', action='store_true', help='every node its own process')
    parser.add_argument('--duration', type=float, help='simulated time [s] (lockstep 3, realtime 10)')
    parser.add_argument('--coupling-period-s', type=float, default=None,
                        help="lockstep: thermal coupling period [s] (0 = one period; default: the "
                             "scenario's, 10 ms)")
    parser.add_argument('--priority', type=int, default=DEFAULT_PRIORITY,
                        help=f"realtime: the dynamics node's realtime_priority, SCHED_FIFO (default "
                             f'{DEFAULT_PRIORITY}, the node\'s; 0 off)')
    parser.add_argument('--repeat', type=int, default=3, help='lockstep: runs')
    parser.add_argument('--discovery-period-s', type=float, default=0.05,
                        help="realtime: the recorder's graph polling period [s]")
    parser.add_argument('--foxglove', choices=('off', 'idle', 'client', 'stalled'), default='off',
                        help='realtime, composed: the Foxglove bridge in the suite with no client, '
                             'a reading client or one that stops reading (tests/interop_js, npm)')
    parser.add_argument('--floor-seconds', type=float, default=10.0,
                        help="realtime: length of the platform floor's run before and after the "
                             'suite [s] (benchmarks/platform_jitter.c)')
    parser.add_argument('--max-bag-duration-s', type=float, default=0.0,
                        help="realtime: the recorder's max_bag_duration_s (0: one file)")
    parser.add_argument('--keep', help='write the bags here instead of a temporary directory')
    args = parser.parse_args()
    args.duration = args.duration or (3.0 if args.mode == 'lockstep' else 10.0)
    out_dir = Path(args.keep or tempfile.mkdtemp(prefix='bench_suite-'))
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        (lockstep if args.mode == 'lockstep' else realtime)(args, out_dir)
    finally:
        if not args.keep:
            shutil.rmtree(out_dir, ignore_errors=True)


if __name__ == '__main__':
    main()
