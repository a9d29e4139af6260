"""Soak: the realtime suite (dynamics_node at 1 kHz, thermal_node, profile_player repeating
the Fig. 8 engagement cycle, recorder) for --minutes of wall time (default 10). Prints the
message counts per topic (published, from each node's own /diagnostics counters, against
recorded, from the bag), the recorder's accounting, the RSS of every process at start (after a 5 s warm-up) and
end (last sample, 1 s before the end at most), and the share of periods on time.

    source scripts/env.sh && python benchmarks/soak.py [--minutes 10] [--keep-bag DIR]

Published counts: driveline_state, clutch_contact and /clock = dynamics periods + 1 (the
initial state), exact from the node's final diagnostics (duration_s ends the run);
clamp_load = the player's published_count once /clock has stopped, plus its final
on_shutdown message (the player is stopped after the count is read); clutch_temperatures is
the thermal node's count at its last diagnostics, compared with the recorded messages
received by then (the thermal node keeps integrating on the wall clock after the end).
"""
import argparse
import math
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix
from clutch_msgs.msg import ClampLoad, ClutchContact, ClutchTemperatures, DrivelineState
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock

from clutch_bag.bag_reader import BagReader
from clutch_driver_input.profiles import shipped
from clutch_common.qos import SUITE_QOS

CYCLE_S = 2.0          # one Fig. 8 cycle of gkinis2019_fig8_consecutive.yaml
TOPICS = {'/clock': Clock, '/driveline_state': DrivelineState, '/clutch_contact': ClutchContact,
          '/clutch_temperatures': ClutchTemperatures, '/clamp_load': ClampLoad}


def rss_kib(pid):
    """Resident set size [KiB] of a process, from /proc/<pid>/status (None when gone)."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except FileNotFoundError:
        return None
    return None


def soak_profile(directory, seconds):
    """The Fig. 8 cycle repeated long enough to cover the soak (a YAML profile)."""
    path = Path(directory) / 'soak_profile.yaml'
    path.write_text(
        'description: soak, the Fig. 8 cycle repeated\n'
        f'samples_file: {shipped("gkinis2019_fig2")}\n'
        'interpolation: linear\n'
        f'repeat:\n  count: {math.ceil(seconds / CYCLE_S) + 1}\n'
        '  hold [s]: 0.0\n  release [s]: 0.1\n  dwell [s]: 0.9\n')
    return path


class Processes:
    def __init__(self, log_dir):
        self.log_dir, self.procs = Path(log_dir), {}

    def start(self, name, package, executable, *parameters):
        exe = Path(get_package_prefix(package)) / 'lib' / package / executable
        args = [str(exe), '--ros-args']
        for parameter in parameters:
            args += ['-p', parameter]
        log = open(self.log_dir / f'{name}.log', 'w')
        self.procs[name] = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, start_new_session=True)

    def rss(self):
        return {name: rss_kib(proc.pid) for name, proc in self.procs.items()}

    def interrupt(self, name, timeout_s=15.0):
        proc = self.procs[name]
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        try:
            return proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            return proc.wait()

    def log(self, name):
        return (self.log_dir / f'{name}.log').read_text()


class DiagnosticsWatch:
    """The latest /diagnostics values of each node (by hardware_id) and when they came."""

    def __init__(self, node):
        self.latest, self.arrival_ns = {}, {}
        node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics_callback, 100)

    def diagnostics_callback(self, msg):
        for status in msg.status:
            self.latest[status.hardware_id] = {kv.key: kv.value for kv in status.values}
            self.latest[status.hardware_id]['_message'] = status.message
            self.arrival_ns[status.hardware_id] = time.time_ns()


def spin_until(executor, condition, timeout_s):
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return condition()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--minutes', type=float, default=10.0, help='wall (= simulated) minutes to run')
    parser.add_argument('--keep-bag', metavar='DIR', help='move the bag here instead of deleting it')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    seconds = args.minutes * 60.0
    work = Path(tempfile.mkdtemp(prefix='clutch-soak-'))
    bag = work / 'bag'
    procs = Processes(work)
    rclpy.init()
    node = rclpy.create_node('soak_monitor')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    watch = DiagnosticsWatch(node)
    try:
        # announce the topics so the recorder subscribes before anything is published
        announced = [node.create_publisher(cls, topic, SUITE_QOS) for topic, cls in TOPICS.items()]
        procs.start('recorder', 'clutch_bag', 'recorder', f'output:={bag}', 'discovery_period_s:=0.1')
        if not spin_until(executor, lambda: all(p.get_subscription_count() for p in announced), 30.0):
            raise SystemExit('soak: the recorder did not subscribe:\n' + procs.log('recorder'))
        procs.start('thermal_node', 'clutch_thermal', 'thermal_node', 'time_mode:=realtime')
        procs.start('profile_player', 'clutch_driver_input', 'profile_player',
                    f'profile:={soak_profile(work, seconds)}', 'use_sim_time:=true')
        procs.start('dynamics_node', 'clutch_dynamics', 'dynamics_node', f'duration_s:={seconds}')
        for publisher in announced:
            node.destroy_publisher(publisher)
        if not spin_until(executor, lambda: 'clutch_dynamics' in watch.latest, 60.0):
            raise SystemExit('soak: no diagnostics from dynamics_node:\n' + procs.log('dynamics_node'))
        spin_until(executor, lambda: False, 5.0)            # warm-up before the first RSS
        rss_start = procs.rss()
        print(f'soak: running {args.minutes:g} min realtime; logs and bag in {work}', flush=True)
        dynamics = procs.procs['dynamics_node']
        next_report = time.monotonic() + 60.0
        rss_end, next_rss = dict(rss_start), time.monotonic() + 1.0
        while dynamics.poll() is None:
            executor.spin_once(timeout_sec=0.1)
            if time.monotonic() > next_rss:            # the last sample before the end
                rss_end.update({k: v for k, v in procs.rss().items() if v is not None})
                next_rss += 1.0
            if time.monotonic() > next_report:
                d = watch.latest['clutch_dynamics']
                print(f"  t = {float(d['t [s]']):.0f} s, periods {d['periods']}, late {d['late periods']}, "
                      f"overruns {d['overruns']}", flush=True)
                next_report += 60.0
        spin_until(executor, lambda: False, 2.5)            # final diagnostics of the others
        dynamics_values = watch.latest['clutch_dynamics']
        player_values = watch.latest['clutch_driver_input']
        thermal_values = watch.latest['clutch_thermal']
        thermal_arrival_ns = watch.arrival_ns['clutch_thermal']
        for name in ('profile_player', 'thermal_node', 'recorder'):
            procs.interrupt(name)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for name in procs.procs:
            procs.interrupt(name)

    print(f'dynamics_node exit code {dynamics.returncode}: {dynamics_values["_message"]}')
    recorded = dict.fromkeys(TOPICS, 0)
    temperatures_by_then = 0
    for message in BagReader(bag, progress=False).messages(topics=list(TOPICS)):
        recorded[message.channel.topic] += 1
        if message.channel.topic == '/clutch_temperatures' and message.log_time_ns <= thermal_arrival_ns:
            temperatures_by_then += 1
    periods = int(dynamics_values['periods'])
    published = {'/clock': periods + 1, '/driveline_state': periods + 1, '/clutch_contact': periods + 1,
                 '/clamp_load': int(player_values['published_count']) + 1}   # + on_shutdown
    print(f'\n{"topic":24s} {"published":>10s} {"recorded":>10s} {"missing":>8s}')
    for topic, count in published.items():
        print(f'{topic:24s} {count:10d} {recorded[topic]:10d} {count - recorded[topic]:8d}')
    thermal_published = int(thermal_values['published temperatures'])
    print(f'{"/clutch_temperatures":24s} {thermal_published:10d} {temperatures_by_then:10d} '
          f'{thermal_published - temperatures_by_then:8d}   (at its last diagnostics; '
          f'{recorded["/clutch_temperatures"]} recorded in all)')
    summary = [line for line in procs.log('recorder').splitlines() if line.startswith('bag ')]
    print('recorder: ' + (summary[-1] if summary else '(no summary line)'))
    print(f'\n{"process":16s} {"RSS start [MiB]":>16s} {"RSS end [MiB]":>14s}')
    for name in procs.procs:
        print(f'{name:16s} {rss_start[name] / 1024:16.1f} {rss_end[name] / 1024:14.1f}')
    late = int(dynamics_values['late periods'])
    print(f'\nperiods {periods}, late (> 1 period behind the wall clock) {late}, overruns '
          f'{dynamics_values["overruns"]}, max lag {dynamics_values["max lag [periods]"]} periods; '
          f'on time {100.0 * (1 - late / max(periods, 1)):.3f} %')
    if args.keep_bag:
        shutil.move(str(bag), args.keep_bag)
    shutil.rmtree(work, ignore_errors=True)


if __name__ == '__main__':
    main()
