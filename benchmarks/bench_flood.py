"""Flood: an outside publisher sends clamp_load at --rate-hz (default 10 kHz) for --seconds
(default 20) to dynamics_node running realtime at 1 kHz.

The flood comes from this process: ClampLoad stamped with the system clock
(time.time_ns(), what realtime stamps are), source_id profile_player = the node's accepted
source (the worst case: every message is validated and offered to the period protocol).
First 1 s of ordinary 1 kHz commands starts the node (its t = 0 is the first of them) and
warms it up; then the flood. This process also subscribes to the node's outputs (the node
waits for their subscribers before t = 0) and spins in the flood's slack.

Prints the flood actually sent, whether the node is still alive and publishing, its RSS at
the flood's start and end (/proc), its period figures over the flood (on-time share, late
periods, overruns: counter differences of its /diagnostics; lateness: its 1 s windows within
the flood) and its clamp_load counters (received, accepted, excess over periods, stale...).

Run:  source scripts/env.sh
      python benchmarks/bench_flood.py [--seconds 20] [--rate-hz 10000]
"""
import argparse
import time

from bench_common import (BenchError, Children, NodeTiming, close_ros, dynamics_values, entry,
                          executable, init_ros, ros_environment, rss_kib, spin_until)

WARM_UP_S = 1.0
START_TIMEOUT_S = 90.0
SOURCE_ID = 'profile_player'       # the node's default accepted_source_id


def publish_paced(executor, publisher, make_message, rate_hz, seconds, batch=1):
    """Publish make_message() at rate_hz for seconds, batch messages at a time, spinning the
    executor in the slack; returns (messages sent, elapsed [s])."""
    sent, start = 0, time.monotonic()
    while (now := time.monotonic()) - start < seconds:
        for _ in range(batch):
            publisher.publish(make_message())
        sent += batch
        next_at = start + sent / rate_hz
        while (left := next_at - now) > 0:
            executor.spin_once(timeout_sec=left)
            now = time.monotonic()
    return sent, time.monotonic() - start


def run_flood(seconds, rate_hz, children):
    """Start dynamics_node, warm it up, flood it; returns (figures, diagnostics values list,
    index of the first values of the flood, index of the first after it)."""
    from clutch_common.qos import SUITE_QOS
    from clutch_msgs.msg import ClampLoad, ClutchContact, DrivelineState
    from diagnostic_msgs.msg import DiagnosticArray

    node = children.start('dynamics_node', [
        executable('clutch_dynamics', 'dynamics_node'), '--ros-args',
        '-p', f'duration_s:={WARM_UP_S + seconds + 5.0}'])
    ros = init_ros('bench_flood')
    _, monitor, executor = ros
    statuses, states = [], [0]

    def on_diagnostics(array):
        values = dynamics_values(array)
        if values is not None:
            statuses.append(values)
    monitor.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 100)
    monitor.create_subscription(DrivelineState, 'driveline_state',
                                lambda data: states.__setitem__(0, states[0] + 1), SUITE_QOS, raw=True)
    monitor.create_subscription(ClutchContact, 'clutch_contact', lambda data: None, SUITE_QOS, raw=True)
    publisher = monitor.create_publisher(ClampLoad, 'clamp_load', SUITE_QOS)

    def command(load_N=3000.0):
        message = ClampLoad(clamp_load=load_N, pedal_position=0.5, source_id=SOURCE_ID)
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(time.time_ns(), 1_000_000_000)
        return message
    try:
        # the node subscribes clamp_load once its outputs' subscribers have matched
        if not spin_until(executor, lambda: publisher.get_subscription_count() > 0
                          or node.poll() is not None, START_TIMEOUT_S) or node.poll() is not None:
            raise BenchError(f'dynamics_node did not get ready for clamp_load (exit code '
                             f'{node.poll()})\n{children.tail("dynamics_node")}')
        publish_paced(executor, publisher, command, 1000.0, WARM_UP_S)
        if not states[0]:
            raise BenchError('dynamics_node did not start on the warm-up commands\n'
                             + children.tail('dynamics_node'))
        rss_start, states_before, first = rss_kib(node.pid), states[0], len(statuses)
        batch = max(1, round(rate_hz / 1000))              # messages per millisecond
        sent, elapsed = publish_paced(executor, publisher, command, rate_hz, seconds, batch)
        rss_end, states_during, after = rss_kib(node.pid), states[0] - states_before, len(statuses)
        spin_until(executor, lambda: len(statuses) >= after + 2 or node.poll() is not None, 5.0)
        alive = node.poll() is None
    finally:
        close_ros(*ros)
    children.stop('dynamics_node')
    figures = {'sent': sent, 'elapsed': elapsed, 'rss_start_kib': rss_start,
               'rss_end_kib': rss_end, 'alive': alive, 'states_during': states_during}
    return figures, statuses, first, after


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--seconds', type=float, default=20.0, help='flood duration [s] (default 20)')
    parser.add_argument('--rate-hz', type=float, default=10000.0, help='flood rate [Hz] (default 10000)')
    args = parser.parse_args()
    if args.seconds <= 0 or args.rate_hz <= 0:
        parser.error('--seconds and --rate-hz must be > 0')
    ros_environment()
    with Children() as children:
        figures, statuses, first, after = run_flood(args.seconds, args.rate_hz, children)
    if first == 0 or len(statuses) <= after:
        raise BenchError('too few /diagnostics of the dynamics node around the flood')
    before, end = statuses[first - 1], statuses[after]     # last before, first after the flood
    flood = NodeTiming.of(statuses[first:after + 1])
    periods = int(end['periods']) - int(before['periods'])
    late = int(end['late periods']) - int(before['late periods'])
    overruns = int(end['overruns']) - int(before['overruns'])
    final = statuses[-1]
    rss0, rss1 = figures['rss_start_kib'] or 0, figures['rss_end_kib'] or 0
    print(f"flood: {figures['sent']} clamp_load sent in {figures['elapsed']:.2f} s "
          f"({figures['sent'] / figures['elapsed']:.0f} Hz of {args.rate_hz:g}), stamped with the "
          f"system clock, source {SOURCE_ID!r}; node alive after it: {figures['alive']}")
    print(f"dynamics_node RSS {rss0 / 1024:.1f} MiB at the flood's start, {rss1 / 1024:.1f} MiB at "
          f"its end ({(rss1 - rss0) / 1024:+.1f} MiB); driveline_state received meanwhile "
          f"{figures['states_during']} (~{round(figures['elapsed'] * 1000)} periods)")
    print(f'over the flood (between the diagnostics before and after it): periods {periods}, '
          f'late {late}, on time {100 * (1 - late / max(periods, 1)):.2f} %, overruns {overruns}')
    print(f'  lateness p50 {flood.p50_ms:.3f} ms, p99 {flood.p99_ms:.3f} ms (worst 1 s window), '
          f'max {flood.max_ms:.3f} ms; max lag {final["max lag [periods]"]} periods (whole run)')
    print('clamp_load counters (whole run): ' + ', '.join(
        f"{key.removeprefix('clamp_load ')} {value}" for key, value in final.items()
        if key.startswith('clamp_load ')))
    return 0


if __name__ == '__main__':
    entry(main)
