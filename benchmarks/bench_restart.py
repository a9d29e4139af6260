"""Restarts: kill -9 of the thermal node or of the dynamics node and an immediate restart,
--cycles times each, while the rest of the graph keeps running: the dynamics node (realtime,
1 kHz, or lockstep), the thermal node, the input (realtime: an ordinary controller, its own
process: a 200 Hz timer, stamps from its node's clock, the Fig. 8 take-offs over and over;
lockstep: the profile player on the dynamics node's /clock, Fig. 8), this process
subscribing to every output, and --hogs CPU-bound processes beside them (default 2: both
cores busy).

For every restart it measures, from the moment the new process is started:
  heard    the restarted node's output reaches this process (thermal: a clutch_temperatures
           answer, which it sends only for a clutch_contact it heard; dynamics: a
           clutch_contact of the new session);
  followed the node that kept running takes the new session: the dynamics node computes
           with the restarted thermal node's temperatures (a clutch_contact whose lining
           temperature is one the new thermal node published); or the thermal node answers
           the restarted dynamics node's contacts booking their friction work on top of the
           heat it held (a clutch_temperatures stamped with a contact of the new session,
           its heat the heat held plus the new session's work since) and the restarted
           dynamics node computes with the thermal node's temperatures (both ways).
A restart passes when both come within --target-s (5 s). Prints per node: passed of restarts,
heard and followed (median, 95th percentile, max), how much of it was the process's start-up
(to its first log line) and how much the time from there until it was heard, and every
restart that did not pass (with the graph as this process sees it).

Run:  source scripts/env.sh
      python benchmarks/bench_restart.py [--cycles 100] [--node thermal|dynamics|both]
                                          [--time-mode realtime|lockstep] [--hogs 2]
                                          [--transport default|udp] [--realtime-priority N]
"""
import argparse
import math
import re
import os
import signal
import sys
import time

from bench_common import (BenchError, Children, close_ros, entry, executable, init_ros,
                          ros_environment, spin_until)

SOURCE_ID = 'bench_controller'
CONTROLLER_RATE_HZ = 200.0
PROFILE = 'gkinis2019_fig8_consecutive'
DEFAULT_LINING_C = 25.0          # the dynamics node's default, unlike any thermal temperature
START_TIMEOUT_S = 120.0
HEAT_TOLERANCE_J = 1e-6        # relative
LOG_STAMP = re.compile(r'\[\w+\] \[(\d+\.\d+)\]')
DEAD_QUIET_S = 1.0             # lockstep: a killed thermal node's last answers have arrived by then


def controller_main(args):
    """--role controller: the ordinary controller (module doc)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from clutch_msgs.msg import ClampLoad
    from clutch_driver_input.profiles import find_profile, load_profile
    profile = load_profile(find_profile(PROFILE))
    rclpy.init()
    node = rclpy.create_node('bench_controller')
    publisher = node.create_publisher(ClampLoad, 'clamp_load', 10)
    start = node.get_clock().now()

    def tick():
        now = node.get_clock().now()
        t_s = ((now - start).nanoseconds * 1e-9) % profile.duration
        demand, brake = profile.driver_inputs(t_s)
        message = ClampLoad(clamp_load=profile.clamp_load(t_s), pedal_position=math.nan,
                            engine_torque_commanded=demand is not None,
                            engine_torque_demand=0.0 if demand is None else demand,
                            brake_torque=brake, source_id=SOURCE_ID)
        message.header.stamp = now.to_msg()
        publisher.publish(message)

    node.create_timer(1.0 / CONTROLLER_RATE_HZ, tick)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


class Observer:
    """This process's node: every output of the two nodes, as raw bytes (read with the
    suite's own CDR readers, so that this process keeps up beside the CPU hogs), with
    arrival times. contacts: (arrival [s, monotonic], stamp [ns], lining temperature [degC],
    friction work [J]); temperatures: (arrival, stamp, disc temperature [degC], heat
    generated [J])."""

    def __init__(self):
        from clutch_common import cdr
        from clutch_common.qos import SUITE_QOS
        from clutch_msgs.msg import ClutchContact, ClutchTemperatures, DrivelineState
        from diagnostic_msgs.msg import DiagnosticArray
        self.ros = init_ros('bench_restart_observer')
        _, self.node, self.executor = self.ros
        self.contacts, self.temperatures = [], []
        lining, work = (cdr.CONTACT_FIELDS.index(name) for name in ('lining_temperature', 'friction_work'))
        heat = cdr.TEMPERATURE_FIELDS.index('heat_generated')

        def on_contact(data):
            contact = cdr.read_clutch_contact(data)
            self.contacts.append((time.monotonic(), contact.stamp_ns, contact.values[lining],
                                  contact.values[work]))

        def on_temperatures(data):
            reading = cdr.read_clutch_temperatures(data)
            self.temperatures.append((time.monotonic(), reading.stamp_ns, reading.values[0],
                                      reading.values[heat]))

        self.node.create_subscription(ClutchContact, 'clutch_contact', on_contact, SUITE_QOS, raw=True)
        self.node.create_subscription(ClutchTemperatures, 'clutch_temperatures', on_temperatures,
                                      SUITE_QOS, raw=True)
        self.node.create_subscription(DrivelineState, 'driveline_state', lambda data: None, SUITE_QOS,
                                      raw=True)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', lambda data: None, 100, raw=True)

    def spin_until(self, condition, timeout_s):
        return spin_until(self.executor, condition, timeout_s, step_s=0.01)

    def graph(self):
        lines = []
        for topic in ('/clutch_contact', '/clutch_temperatures'):
            pubs = [i.node_name for i in self.node.get_publishers_info_by_topic(topic)]
            subs = [i.node_name for i in self.node.get_subscriptions_info_by_topic(topic)]
            lines.append(f'{topic}: publishers {pubs}, subscribers {subs}')
        return '; '.join(lines)

    def close(self):
        close_ros(*self.ros)


class Suite:
    """The processes of the benchmark (module doc)."""

    def __init__(self, children, time_mode, hogs, realtime_priority=None):
        self.children, self.time_mode = children, time_mode
        self.realtime_priority = realtime_priority
        for k in range(hogs):
            children.start(f'hog{k}', [sys.executable, '-c', 'while True: pass'])
        self.starts = {'thermal': 0, 'dynamics': 0}
        self.start('thermal')
        self.start('dynamics')
        if time_mode == 'realtime':
            children.start('controller', [sys.executable, __file__, '--role', 'controller'])
        else:                      # lockstep input comes on the dynamics node's grid: the player's
            children.start('player', [executable('clutch_driver_input', 'profile_player'), '--ros-args',
                                      '-p', 'time_mode:=lockstep', '-p', f'profile:={PROFILE}'])

    def command(self, node):
        if node == 'thermal':
            return [executable('clutch_thermal', 'thermal_node')]
        command = [executable('clutch_dynamics', 'dynamics_node'), '--ros-args',
                   '-p', f'time_mode:={self.time_mode}',
                   '-p', f'default_lining_temperature_C:={DEFAULT_LINING_C}']
        if self.time_mode == 'realtime':
            command += ['-p', f'accepted_source_id:={SOURCE_ID}']
        if self.realtime_priority is not None:
            command += ['-p', f'realtime_priority:={self.realtime_priority}']
        return command

    def start(self, node):
        self.starts[node] += 1
        self.current = self.children.start(f'{node}-{self.starts[node]}', self.command(node))
        return self.current

    def kill_9(self, node):
        proc = self.children.procs[f'{node}-{self.starts[node]}']
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def percentile(values, q):
    import numpy as np
    return float(np.percentile(values, q)) if values else math.nan


def restart_thermal(suite, observer, give_up_s):
    """One thermal restart: (heard [s], followed [s]) from its start (None: not within give_up_s).
    The new node's answers: realtime, those stamped after the kill (stamps are the system
    clock); lockstep (simulated stamps), those arriving DEAD_QUIET_S after the kill or later."""
    killed_ns, killed = time.time_ns(), time.monotonic()
    suite.kill_9('thermal')
    n_t, n_c = len(observer.temperatures), len(observer.contacts)
    started = time.monotonic()
    suite.start('thermal')
    heard = followed = None
    while time.monotonic() - started < give_up_s and followed is None:
        observer.spin_until(lambda: False, 0.02)
        answers = [t for t in observer.temperatures[n_t:]
                   if (t[1] > killed_ns if suite.time_mode == 'realtime' else t[0] - killed >= DEAD_QUIET_S)]
        if heard is None and answers:
            heard = answers[0][0] - started
        if answers:                # a contact after the new node's first answer, computed with its
            discs = {disc for _, _, disc, _ in answers}          # temperatures
            followed = next((arrival - started for arrival, stamp, lining, _ in observer.contacts[n_c:]
                             if stamp > answers[0][1] and lining in discs and lining != DEFAULT_LINING_C),
                            None)
    return heard, followed


def new_session(contacts, killed_ns, time_mode, last_stamp_ns):
    """The contacts of the restarted dynamics node among those received since the kill:
    realtime, stamped after the kill; lockstep (its simulated time starts again from 0), from
    the first one stamped before the contact received before it."""
    if time_mode == 'realtime':
        return [c for c in contacts if c[1] > killed_ns]
    previous = last_stamp_ns
    for k, contact in enumerate(contacts):
        if previous is not None and contact[1] < previous:
            return contacts[k:]
        previous = contact[1]
    return contacts if last_stamp_ns is None else []


def restart_dynamics(suite, observer, give_up_s):
    """One dynamics restart: (heard [s], followed [s]) from its start (module doc). Followed:
    both ways. The thermal node books the new session on top of its heat: a clutch_temperatures
    answering a contact of the new session after the first one it answered, its heat the heat
    of that first answer (not less than the heat before the kill: the clutch kept its heat)
    plus the new session's friction work since; and the new dynamics node hears the thermal
    node: a contact of the new session computed with a temperature it published."""
    heat_before = observer.temperatures[-1][3] if observer.temperatures else 0.0
    last_stamp_ns = observer.contacts[-1][1] if observer.contacts else None
    killed_ns = time.time_ns()
    suite.kill_9('dynamics')
    n_c, n_t = len(observer.contacts), len(observer.temperatures)
    started = time.monotonic()
    suite.start('dynamics')
    heard = booked = hears = None
    while time.monotonic() - started < give_up_s and (booked is None or hears is None):
        observer.spin_until(lambda: False, 0.02)
        contacts = new_session(observer.contacts[n_c:], killed_ns, suite.time_mode, last_stamp_ns)
        if not contacts:
            continue
        if heard is None:
            heard = contacts[0][0] - started
        work = {stamp: w for _, stamp, _, w in contacts}
        answers = [t for t in observer.temperatures[n_t:] if t[1] in work]
        if booked is None and answers:
            _, first_stamp, _, held = answers[0]
            if held >= heat_before - HEAT_TOLERANCE_J * max(1.0, heat_before):
                booked = next((arrival - started for arrival, stamp, _, heat in answers[1:]
                               if abs(heat - (held + work[stamp] - work[first_stamp]))
                               <= HEAT_TOLERANCE_J * max(1.0, held)), None)
        if hears is None:
            discs = {disc for _, _, disc, _ in observer.temperatures[n_t:]}
            hears = next((arrival - started for arrival, _, lining, _ in contacts
                          if lining in discs and lining != DEFAULT_LINING_C), None)
    return heard, (None if booked is None or hears is None else max(booked, hears))


def first_log_line_s(children, name, started):
    """Seconds from started [s, system time] to the first ROS log line of a child (its imports
    and rclpy.init done), from the line's own stamp; None without one."""
    for line in children.log(name).splitlines():
        match = LOG_STAMP.match(line)
        if match:
            return float(match.group(1)) - started
    return None


def run(args):
    os.environ['CLUTCH_USER_DATA_TRANSPORT'] = '' if args.transport == 'default' else args.transport
    ros_environment()
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 80))
    nodes = ['thermal', 'dynamics'] if args.node == 'both' else [args.node]
    results = {node: [] for node in nodes}
    with Children(args.log_dir) as children:
        observer = Observer()
        try:
            suite = Suite(children, args.time_mode, args.hogs, args.realtime_priority)
            if not observer.spin_until(lambda: len(observer.temperatures) > 200, START_TIMEOUT_S):
                raise BenchError('the suite did not start: ' + children.tail('dynamics-1'))
            print(f'bench_restart: {args.time_mode} suite running, user data {args.transport} (ROS_DOMAIN_ID '
                  f"{os.environ['ROS_DOMAIN_ID']}, {args.hogs} CPU hogs); {args.cycles} restart(s) of "
                  f"{' and '.join(nodes)}", flush=True)
            for cycle in range(args.cycles):
                for node in nodes:
                    restart = restart_thermal if node == 'thermal' else restart_dynamics
                    started = time.time()
                    heard, followed = restart(suite, observer, args.give_up_s)
                    up = first_log_line_s(children, f'{node}-{suite.starts[node]}', started)
                    results[node].append((heard, followed, up))
                    if args.verbose or heard is None or followed is None or max(heard, followed) > args.target_s:
                        print(f'  {node} restart {cycle + 1} (at {time.time():.3f}): up {up}, heard {heard}, '
                              f'followed {followed}; {observer.graph()}', flush=True)
                    observer.spin_until(lambda: False, args.settle_s)
        finally:
            observer.close()
    for node, rows in results.items():
        passed = sum(1 for h, f, _ in rows if h is not None and f is not None and max(h, f) <= args.target_s)
        heard = [h for h, _, _ in rows if h is not None]
        followed = [f for _, f, _ in rows if f is not None]
        up = [u for _, _, u in rows if u is not None]
        after_up = [h - u for h, _, u in rows if h is not None and u is not None]
        print(f'{node} restarts: {passed} of {len(rows)} heard and followed within {args.target_s} s; '
              f'heard median {percentile(heard, 50):.2f} s, p95 {percentile(heard, 95):.2f} s, '
              f'max {max(heard, default=math.nan):.2f} s; followed median '
              f'{percentile(followed, 50):.2f} s, p95 {percentile(followed, 95):.2f} s, '
              f'max {max(followed, default=math.nan):.2f} s; never heard {len(rows) - len(heard)}')
        print(f'  of which start-up (process start to its first log line: imports, rclpy.init) median '
              f'{percentile(up, 50):.2f} s, max {max(up, default=math.nan):.2f} s; from there to heard '
              f'median {percentile(after_up, 50):.2f} s, max {max(after_up, default=math.nan):.2f} s')
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--cycles', type=int, default=100, help='restarts of each node (default 100)')
    parser.add_argument('--node', choices=('thermal', 'dynamics', 'both'), default='both')
    parser.add_argument('--time-mode', choices=('realtime', 'lockstep'), default='realtime')
    parser.add_argument('--hogs', type=int, default=2, help='CPU-bound processes beside (default 2)')
    parser.add_argument('--target-s', type=float, default=5.0, help='pass within this [s] (default 5)')
    parser.add_argument('--settle-s', type=float, default=1.0,
                        help='run this long [s] between restarts (default 1)')
    parser.add_argument('--give-up-s', type=float, default=30.0,
                        help='a restart not heard and followed by then is given up (default 30)')
    parser.add_argument('--transport', choices=('default', 'udp'), default='default',
                        help="the nodes' user data: rmw_fastrtps's default (shared memory on one "
                             'machine) or UDP (CLUTCH_USER_DATA_TRANSPORT=udp)')
    parser.add_argument('--realtime-priority', type=int, metavar='N',
                        help="the dynamics node's realtime_priority (default: the node's; 0: the "
                             'normal scheduler, e.g. beside other measurements)')
    parser.add_argument('--verbose', action='store_true')
    parser.add_argument('--log-dir', help='keep the processes\' logs here')
    parser.add_argument('--role', choices=('bench', 'controller'), default='bench', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role == 'controller':
        return controller_main(args)
    return run(args)


if __name__ == '__main__':
    entry(main)
