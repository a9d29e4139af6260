"""Benchmark: dynamics_node alone, realtime at 1 kHz, driven by an external controller.

The installed dynamics_node runs --seconds of simulated (= wall) time; the controller is a
separate Python process written the ordinary way (a 1 kHz rclpy timer, stamps from its
node's clock = the system clock, RELIABLE depth 10, source_id = the node's
accepted_source_id) that sends the Table A1 clamp-load ramp (0.5 s) and then holds 10 kN;
its ramp starts when the node has subscribed. This process subscribes to the node's outputs
(the node waits for their subscribers before t = 0) and /diagnostics, and prints:

  - share of periods on time (1 - late periods / periods), lateness p50 / p99 / max,
    overruns and max lag, as the node reports them (its own per-second /diagnostics windows,
    lateness = publish time minus the period's due time on the wall clock);
  - the same lateness at a subscriber: receive time of each driveline_state in this process
    (system clock) minus its stamp (the period's end on the system clock);
  - the node's CPU share (user + system from /proc/<pid>/stat, t = 0 to the end).

--priority P > 0 runs the node with realtime_priority:=P (SCHED_FIFO + mlockall) and the
controller process under SCHED_FIFO P (os.sched_setscheduler); this process stays on the
normal scheduler. The target: >= 99.9 % of periods on time with the priority on.

Run:  source scripts/env.sh
      python benchmarks/bench_dynamics_node.py [--seconds 60] [--priority 20]
"""
import argparse
import os
import sys
import time

from bench_common import (BenchError, Children, NodeTiming, close_ros, cpu_seconds,
                          dynamics_values, entry, executable, init_ros, lateness_figures,
                          ros_environment, spin_for)

RATE_HZ = 1000.0
PERIOD_NS = 1_000_000
SOURCE_ID = 'bench_controller'
TABLE_A1_N = (400.0, 900.0, 2250.0, 3750.0, 5000.0, 7000.0, 10000.0)   # over 0.5 s, then held
RAMP_S = 0.5
START_TIMEOUT_S = 90.0          # node start-up (kernel from the numba cache) and matching


def table_a1_load(t_s):
    """The Table A1 clamp load [N] at t_s [s]: linear between its 7 points over 0.5 s, held."""
    if t_s >= RAMP_S:
        return TABLE_A1_N[-1]
    x = max(t_s, 0.0) / RAMP_S * (len(TABLE_A1_N) - 1)
    i = int(x)
    return TABLE_A1_N[i] + (x - i) * (TABLE_A1_N[i + 1] - TABLE_A1_N[i])


# ---- the controller process ---------------------------------------------------------------
def controller(priority):
    """An ordinary 1 kHz clamp-load controller (this script with --controller)."""
    if priority > 0:               # before rclpy: the DDS threads inherit the policy
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            print(f'controller: SCHED_FIFO priority {priority}', flush=True)
        except OSError as error:
            print(f'controller: SCHED_FIFO {priority} refused ({error}); normal scheduler',
                  flush=True)
    import math

    import rclpy
    from clutch_msgs.msg import ClampLoad
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('bench_controller', context=context)
    publisher = node.create_publisher(ClampLoad, 'clamp_load', 10)
    start, sent = [], [0, 0]        # sent: in all, since the node subscribed

    def tick():
        now = node.get_clock().now()
        if not start and publisher.get_subscription_count() > 0:
            start.append(now)      # the ramp begins once the dynamics node listens
        t_s = (now - start[0]).nanoseconds * 1e-9 if start else 0.0
        message = ClampLoad(clamp_load=table_a1_load(t_s), pedal_position=math.nan,
                            source_id=SOURCE_ID)
        message.header.stamp = now.to_msg()
        publisher.publish(message)
        sent[0] += 1
        if start:
            sent[1] += 1
    node.create_timer(1.0 / RATE_HZ, tick)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        executor.spin()
    except KeyboardInterrupt:
        pass
    finally:
        print(f'controller: {sent[1]} commands sent since the node subscribed '
              f'({sent[0]} in all)', flush=True)
        node.destroy_node()
        rclpy.try_shutdown(context=context)


# ---- the benchmark ------------------------------------------------------------------------
def measure(args, children):
    from clutch_common import cdr
    from clutch_common.qos import SUITE_QOS
    from clutch_msgs.msg import ClutchContact, DrivelineState
    from diagnostic_msgs.msg import DiagnosticArray

    node_cmd = [executable('clutch_dynamics', 'dynamics_node'), '--ros-args',
                '-p', f'duration_s:={args.seconds}', '-p', f'realtime_priority:={args.priority}',
                '-p', f'accepted_source_id:={SOURCE_ID}']
    # the processes first (no fork from a process with DDS threads); the node waits for
    # its outputs' subscribers (start_wait_s) before it listens for the controller
    node = children.start('dynamics_node', node_cmd)
    children.start('controller', [sys.executable, os.path.abspath(__file__), '--controller',
                                  '--priority', str(args.priority)])
    ros = init_ros('bench_dynamics_node')
    _, monitor, executor = ros
    received, statuses = [], []

    def on_state(data):
        received.append((time.time_ns(), cdr.CdrReader(data).header_stamp_ns()))

    def on_diagnostics(array):
        values = dynamics_values(array)
        if values is not None:
            statuses.append(values)
    monitor.create_subscription(DrivelineState, 'driveline_state', on_state, SUITE_QOS, raw=True)
    monitor.create_subscription(ClutchContact, 'clutch_contact', lambda data: None, SUITE_QOS,
                                raw=True)
    monitor.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 100)
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while not received:
            executor.spin_once(timeout_sec=0.05)
            if node.poll() is not None or time.monotonic() > deadline:
                raise BenchError(f'dynamics_node did not reach t = 0 (exit code {node.poll()})'
                                 f'\n{children.tail("dynamics_node")}\n{children.tail("controller")}')
        cpu_start, wall_start = cpu_seconds(node.pid), time.monotonic()
        cpu_end, wall_end = cpu_start, wall_start
        next_sample = wall_start + 0.2
        deadline = wall_start + args.seconds + 60.0
        while node.poll() is None:
            executor.spin_once(timeout_sec=0.01)
            now = time.monotonic()
            if now >= next_sample:
                cpu = cpu_seconds(node.pid)
                if cpu is not None:
                    cpu_end, wall_end = cpu, now
                next_sample = now + 0.2
            if now > deadline:
                raise BenchError(f'dynamics_node still running {args.seconds + 60:g} s after '
                                 f't = 0\n{children.tail("dynamics_node")}')
        spin_for(executor, 1.0)        # the last samples and the final diagnostics
    finally:
        close_ros(*ros)
    if node.returncode != 0:
        raise BenchError(f'dynamics_node exit code {node.returncode}\n{children.tail("dynamics_node")}')
    children.stop('controller')
    return received, statuses, (cpu_end - cpu_start) / max(wall_end - wall_start, 1e-9)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--seconds', type=float, default=60.0,
                        help='simulated (= wall) seconds of the run (default 60)')
    parser.add_argument('--priority', type=int, default=0,
                        help='SCHED_FIFO priority 1..98 of the node and the controller (0 = off)')
    parser.add_argument('--controller', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if not 0 <= args.priority <= 98:
        parser.error('--priority must be within 0..98')
    if args.controller:
        return controller(args.priority)
    if args.seconds <= 0:
        parser.error('--seconds must be > 0')
    ros_environment()
    with Children() as children:
        received, statuses, cpu_share = measure(args, children)
        node_log = children.log('dynamics_node').splitlines()
        controller_log = children.log('controller').splitlines()
    timing = NodeTiming.of(statuses)
    final = statuses[-1]
    if final.get('clamp_load accepted', '0') == '0':
        raise BenchError("the node took none of the controller's commands (status: "
                         f"{final['_message']})\n" + '\n'.join(controller_log[-12:]))
    lateness = [rx - stamp for rx, stamp in received[1:]]   # the first: the state at t = 0
    on_time, p50, p99, worst = lateness_figures(lateness, PERIOD_NS)
    scheduling = f'SCHED_FIFO {args.priority}' if args.priority else 'normal scheduler'
    print(f'dynamics_node alone, realtime at 1 kHz, {args.seconds:g} s, {scheduling}, driven by '
          f'an ordinary 1 kHz controller process (Table A1 ramp, then 10 kN held):')
    print('  node (its /diagnostics):')
    for line in timing.lines():
        print(f'    {line}')
    print(f"    clamp_load accepted {final.get('clamp_load accepted')} of received "
          f"{final.get('clamp_load received')}; final status: {final['_message']}")
    print('  subscriber (this process, normal scheduler; receive time minus stamp, system clock):')
    print(f'    {len(received)} of {timing.periods + 1} samples received; on time (<= 1 period late) '
          f'{100 * on_time:.3f} %; lateness p50 {p50:.3f} ms, p99 {p99:.3f} ms, max {worst:.3f} ms')
    if lateness:
        worst_at = max(range(len(lateness)), key=lateness.__getitem__)
        print(f'    the worst at t = {(received[worst_at + 1][1] - received[0][1]) / 1e9:.3f} s of the run')
    print(f'  node CPU {100 * cpu_share:.1f} % of one core (t = 0 to the end of the run)')
    target = 'met' if timing.on_time >= 0.999 else 'NOT met'
    print(f'  target >= 99.9 % of periods on time (with the priority on): {target} '
          f'({100 * timing.on_time:.3f} %{"" if args.priority else ", priority off"})')
    for line in node_log + controller_log:
        if any(word in line for word in ('SCHED_FIFO', 'mlockall', 'controller: ')):
            print('  ' + (line[line.index(']: ') + 3:] if ']: ' in line else line))
    return 0


if __name__ == '__main__':
    entry(main)
