"""Soak: the realtime suite (dynamics_node at 1 kHz, thermal_node, profile_player, recorder)
for --minutes of wall (= simulated) time, through run_suite.

    run_suite <engagement_realtime, recorder max_bag_duration_s: --split-s>
              --profile gkinis2019_fig8_consecutive --duration <soak>
              --composed (default) | --separate

(the Fig. 8 profile is 80 s of 20 engagements; after it its last value holds; the bag is
split every --split-s seconds, as a shift-long session records). While it runs, the RSS
(/proc/<pid>/status VmRSS) and CPU of the node processes (those whose command line names
the run's params file, <bag>.run/params.yaml: one composed_suite, or a process per node)
are sampled every --sample-s seconds. At the end it prints:

  - per topic (clamp_load, driveline_state, clutch_contact, clutch_temperatures): published
    (the publishing node's last /diagnostics counter in the bag: periods + 1 for the
    dynamics outputs, published_count of the player, published temperatures of the thermal
    node), messages in the bag, missing as the recorder counted them (its period-grid gaps),
    and unaccounted = published - in the bag - missing (expected 0: every published message
    in the bag or counted missing);
  - the recorder's accounting line (received, written, lost: write failures, missing from
    the period grid, middleware);
  - RSS of each node process at the start (first sample after the dynamics node's t = 0)
    and at the end (last sample), its slope after the first minute (least squares over
    the samples, MiB/min: flat memory is <= 0.1) and its CPU share;
  - the share of periods on time: the dynamics node's own (its /diagnostics in the bag:
    1 - late periods / periods, lateness of its 1 s windows) and at the recorder
    (driveline_state log time minus stamp, both the system clock, <= 1 period), in all
    and minute by minute.

Run:  source scripts/env.sh
      python benchmarks/soak.py [--minutes 10] [--separate] [--split-s 300] [--keep DIR]
"""
import argparse
import re
import shutil
import tempfile
import time
from pathlib import Path

import yaml

from bench_common import (BenchError, Children, NodeTiming, cpu_seconds, entry, executable,
                          lateness_figures, processes_naming, ros_environment, rss_kib)

PROFILE = 'gkinis2019_fig8_consecutive'
NAME = 'soak'
TOPICS = ('/clamp_load', '/driveline_state', '/clutch_contact', '/clutch_temperatures')
PERIOD_NS = 1_000_000
START_TIMEOUT_S = 180.0        # run_suite until the dynamics node's t = 0 (and end margin)
T0_LINE = 'realtime: t = 0'
MISSING = re.compile(r'missing from the period grid (\d+)(?: \(([^)]*)\))?')


SCENARIO = 'engagement_realtime'
SETTLE_S = 60.0                # the RSS slope is fitted after the first minute


class Sampler:
    """RSS and CPU samples of the run's node processes after t = 0: the first, the last
    and every RSS sample (for the slope)."""

    def __init__(self):
        self.first, self.last, self.names, self.rss = {}, {}, {}, {}

    def sample(self, params_file, running):
        for pid, name in processes_naming(str(params_file)).items():
            rss, cpu = rss_kib(pid), cpu_seconds(pid)
            if rss is None or cpu is None:
                continue
            self.names[pid] = name
            record = (time.monotonic(), rss, cpu)
            if running:
                self.first.setdefault(pid, record)
                self.last[pid] = record
                self.rss.setdefault(pid, []).append(record[:2])

    def rss_slope_MiB_min(self, pid):
        """Least-squares RSS slope [MiB/min] over the samples after the first minute (nan
        with fewer than three)."""
        import numpy as np
        t0 = self.first[pid][0]
        samples = [(t, rss) for t, rss in self.rss[pid] if t - t0 >= SETTLE_S]
        if len(samples) < 3:
            return float('nan')
        t, rss = np.array(samples, dtype=float).T
        return float(np.polyfit(t / 60.0, rss / 1024.0, 1)[0])

    def rows(self):
        for pid, (t0, rss0, cpu0) in self.first.items():
            t1, rss1, cpu1 = self.last[pid]
            yield (self.names[pid], pid, rss0, rss1, self.rss_slope_MiB_min(pid),
                   (cpu1 - cpu0) / (t1 - t0) if t1 > t0 else float('nan'))


def scenario_file(args, out_dir):
    """The shipped realtime scenario with the recorder splitting its bag every --split-s."""
    from ament_index_python.packages import get_package_share_directory
    shipped = Path(get_package_share_directory('clutch_bringup')) / 'config' / f'{SCENARIO}.yaml'
    document = yaml.safe_load(shipped.read_text())
    document['scenario'].setdefault('recorder', {})['max_bag_duration_s'] = float(args.split_s)
    path = out_dir / f'{NAME}-scenario.yaml'
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


def run(args, out_dir, children):
    """run_suite the soak, sampling the node processes; returns the Sampler."""
    seconds = args.minutes * 60.0
    run_dir = out_dir / f'{NAME}.run'
    params_file = run_dir / 'params.yaml'
    command = [executable('clutch_bringup', 'run_suite'), scenario_file(args, out_dir), '--profile', PROFILE,
               '--duration', f'{seconds:g}', '--name', NAME, '--output-dir', out_dir,
               '--separate' if args.separate else '--composed']
    suite = children.start('run_suite', command, stop_timeout_s=120.0)
    dynamics_log = run_dir / ('dynamics_node.log' if args.separate else 'composed_suite.log')
    sampler, t0, started = Sampler(), None, time.monotonic()
    next_sample = next_report = started
    while suite.poll() is None:
        time.sleep(0.2)
        now = time.monotonic()
        if t0 is None and dynamics_log.exists() and T0_LINE in dynamics_log.read_text(errors='replace'):
            t0 = now
            print(f'soak: t = 0 after {now - started:.1f} s of start-up; running {seconds:g} s '
                  f'({"separate processes" if args.separate else "composed"}); bag and logs in '
                  f'{out_dir}', flush=True)
        if now >= next_sample and params_file.exists():
            sampler.sample(params_file, running=t0 is not None)
            next_sample = now + args.sample_s
        if t0 is not None and now >= next_report:
            if now > t0 + 1.0:
                rss = ', '.join(f'{sampler.names[pid]} {record[1] / 1024:.1f}'
                                for pid, record in sampler.last.items())
                print(f'  {now - t0:.0f} s of {seconds:g}: RSS [MiB] {rss}', flush=True)
            next_report = now + 60.0
        if now > started + START_TIMEOUT_S + (seconds if t0 else 0.0):
            raise BenchError(f'run_suite did not finish in time\n{children.tail("run_suite")}')
    if suite.returncode != 0:
        raise BenchError(f'run_suite exit code {suite.returncode}\n{children.tail("run_suite")}')
    return sampler


def read_bag(bag):
    """({topic: messages}, {hardware_id: [diagnostics values]}, driveline_state lateness [ns])."""
    from clutch_bag.bag_reader import BagError, BagReader
    from clutch_common import cdr
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    counts, diagnostics, lateness = dict.fromkeys(TOPICS, 0), {}, []   # lateness: (stamp, late) [ns]
    try:
        for raw in BagReader(bag, progress=False).messages(set(TOPICS) | {'/diagnostics'}):
            topic = raw.channel.topic
            if topic == '/diagnostics':
                array = deserialize_message(bytes(raw.data), DiagnosticArray)
                for status in array.status:
                    values = {kv.key: kv.value for kv in status.values}
                    values['_message'] = status.message
                    diagnostics.setdefault(status.hardware_id, []).append(values)
                continue
            counts[topic] += 1
            if topic == '/driveline_state':
                stamp_ns = cdr.CdrReader(raw.data).header_stamp_ns()
                lateness.append((stamp_ns, raw.log_time_ns - stamp_ns))
    except BagError as error:
        raise BenchError(f'the bag of the run: {error}') from None
    return counts, diagnostics, lateness


def recorder_line(run_dir):
    for name in ('recorder.log', 'composed_suite.log'):
        path = run_dir / name
        if path.exists():
            lines = [line for line in path.read_text(errors='replace').splitlines()
                     if line.startswith('bag ')]
            if lines:
                return lines[-1]
    return ''


def report(args, out_dir, sampler):
    bag, run_dir = out_dir / NAME, out_dir / f'{NAME}.run'
    counts, diagnostics, lateness = read_bag(bag)
    line = recorder_line(run_dir)
    missing = {}
    match = MISSING.search(line)
    for part in (match.group(2) or '').split(',') if match else ():
        if part.strip():
            topic, _, n = part.strip().rpartition(' ')
            missing[topic] = int(n)

    def last(hardware_id, key):
        values = [v for v in diagnostics.get(hardware_id, []) if key in v]
        return int(values[-1][key]) if values else None
    periods = last('clutch_dynamics', 'periods')
    published = {'/clamp_load': last('clutch_driver_input', 'published_count'),
                 '/driveline_state': None if periods is None else periods + 1,
                 '/clutch_contact': None if periods is None else periods + 1,
                 '/clutch_temperatures': last('clutch_thermal', 'published temperatures')}
    kind = 'separate processes' if args.separate else 'composed'
    print(f'\nsoak: engagement_realtime with {PROFILE}, {args.minutes:g} min, {kind}')
    print(f'{"topic":22s} {"published":>10s} {"in bag":>10s} {"missing":>8s} {"unaccounted":>12s}')
    for topic in TOPICS:
        n, lost = published[topic], missing.get(topic, 0)
        text = f'{n:10d}' if n is not None else f'{"?":>10s}'
        rest = f'{n - counts[topic] - lost:12d}' if n is not None else f'{"?":>12s}'
        print(f'{topic:22s} {text} {counts[topic]:10d} {lost:8d} {rest}')
    print('  (published: the last /diagnostics counter of the publishing node in the bag; '
          'unaccounted < 0: its last message came after its last diagnostics)')
    print(f'recorder: {line or "(no accounting line in its log)"}')
    print(f'bag: {bag_files(bag)} file(s), split every {args.split_s:g} s' if args.split_s
          else f'bag: {bag_files(bag)} file(s), not split')
    print(f'\n{"process":16s} {"pid":>7s} {"RSS start [MiB]":>16s} {"RSS end [MiB]":>14s} '
          f'{"change":>8s} {"slope [MiB/min]":>16s} {"CPU [% core]":>13s}')
    for name, pid, rss0, rss1, slope, cpu in sampler.rows():
        print(f'{name:16s} {pid:7d} {rss0 / 1024:16.1f} {rss1 / 1024:14.1f} '
              f'{(rss1 - rss0) / 1024:+8.1f} {slope:+16.3f} {100 * cpu:13.1f}')
    print(f'  (sampled every {args.sample_s:g} s; start = the first sample after t = 0; the slope '
          f'is fitted after the first {SETTLE_S:g} s)')
    timing = NodeTiming.of(diagnostics.get('clutch_dynamics', []))
    print('\ndynamics_node (its /diagnostics in the bag):')
    for text in timing.lines():
        print(f'  {text}')
    late = lateness[1:]                                   # [0]: the state at t = 0
    on_time, p50, p99, worst = lateness_figures([ns for _, ns in late], PERIOD_NS)
    print(f'at the recorder (driveline_state log time - stamp): {len(lateness)} samples; on time '
          f'(<= 1 period late) {100 * on_time:.3f} %; lateness p50 {p50:.3f} ms, p99 {p99:.3f} ms, '
          f'max {worst:.3f} ms')
    if late:
        print('  minute by minute, on time [%]: ' + ', '.join(
            f'{100 * share:.2f}' for share in on_time_per_minute(late)))


def on_time_per_minute(late):
    """On-time share of each minute of stamps (from the first) of (stamp, lateness) [ns]."""
    first, minutes = late[0][0], {}
    for stamp_ns, late_ns in late:
        counts = minutes.setdefault((stamp_ns - first) // (60 * 1_000_000_000), [0, 0])
        counts[0] += late_ns <= PERIOD_NS
        counts[1] += 1
    return [on / n for _, (on, n) in sorted(minutes.items())]


def bag_files(bag):
    return len(list(Path(bag).glob('*.mcap')))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--minutes', type=float, default=10.0,
                        help='wall (= simulated) minutes of the soak (default 10)')
    parser.add_argument('--separate', action='store_true',
                        help='every node its own process (default: composed in one)')
    parser.add_argument('--split-s', type=float, default=300.0,
                        help='the recorder splits the bag every this many seconds (its '
                             'max_bag_duration_s; default 300, 0 = one file)')
    parser.add_argument('--sample-s', type=float, default=5.0,
                        help='RSS / CPU sampling period [s] (default 5)')
    parser.add_argument('--keep', metavar='DIR',
                        help='write the bag and logs below DIR (kept) instead of a temporary directory')
    args = parser.parse_args()
    if args.minutes <= 0 or args.sample_s <= 0 or args.split_s < 0:
        parser.error('--minutes and --sample-s must be > 0, --split-s >= 0')
    ros_environment()
    out_dir = Path(args.keep or tempfile.mkdtemp(prefix='clutch-soak-')).absolute()
    out_dir.mkdir(parents=True, exist_ok=True)
    if (out_dir / NAME).exists() or (out_dir / f'{NAME}.run').exists():
        raise BenchError(f'{out_dir / NAME} already exists: choose another --keep directory')
    failed = False
    try:
        with Children(log_dir=out_dir) as children:
            sampler = run(args, out_dir, children)
        report(args, out_dir, sampler)
    except BenchError as error:
        failed = True
        raise BenchError(f'{error}\n(bag and logs kept in {out_dir})') from None
    finally:
        if not args.keep and not failed:
            shutil.rmtree(out_dir, ignore_errors=True)
    return 0


if __name__ == '__main__':
    entry(main)
