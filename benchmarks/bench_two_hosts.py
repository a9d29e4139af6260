"""Benchmark: realtime at 1 kHz across two hosts made of Linux network namespaces on one
machine (needs root; the namespaces and their addresses are the benchmark's own).

Host A runs the profile player (a slow clamp-load ramp, so that each clutch_contact names
the command it used) and, unless --record-on-a none, a recorder of its own; host B runs
the suite (run_suite --controller external: dynamics, thermal, recorder, composed).
Discovery: static peers (ROS_STATIC_PEERS) or SUBNET multicast. Printed: periods on time
(clutch_contact received <= 1 period after its stamp) at host B's and host A's recorder,
the latency from a clamp_load command's stamp to receiving the clutch_contact that used
it, at both hosts, and the dynamics node's own late periods and overruns.

Both hosts share this machine's CPUs, and a namespace's network stack (veth, bridge,
receiving socket) runs on the sender's CPU time: the figures are those of two hosts on
2 cores, not of two machines with their own NICs.

Run:  source scripts/env.sh
      python benchmarks/bench_two_hosts.py [--duration 20] [--record-on-a none|contact|all]
                                           [--priority 20] [--discovery static|subnet]
"""
import argparse
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests'))   # the namespace rig
from harness import ProcessGroup         # noqa: E402
from netns_rig import Rig, RigUnavailable   # noqa: E402
import two_hosts as th                   # noqa: E402
from clutch_common.realtime import DEFAULT_PRIORITY   # noqa: E402

RECORD_ON_A = {'none': None, 'contact': '/clamp_load|/clutch_contact|/diagnostics', 'all': ''}


def run(args, tmp):
    with Rig() as rig:
        a, b = rig.add_host('a'), rig.add_host('b')
        env_a, env_b = ((th.SUBNET, th.SUBNET) if args.discovery == 'subnet'
                        else (th.static_peers(b), th.static_peers(a)))
        profile = th.write_ramp_profile(tmp, max(20.0, args.duration + 5))
        dynamics = {'dynamics': {'realtime_priority': args.priority}}
        path = th.write_scenario(tmp, 'realtime', profile=profile, lining='new',
                                 time_mode='realtime', duration_s=args.duration, **dynamics)
        processes = ProcessGroup(tmp)
        record = RECORD_ON_A[args.record_on_a]
        try:
            suite = th.start_suite(processes, b, path, 'run', env_b)
            player, recorder_a = th.start_source(
                processes, a, None if record is None else tmp / 'bag_a', env_a,
                recorder_include=record or '', profile=profile, time_mode='realtime')
            if th.wait_exit(processes, suite, args.duration + 120) != 0:
                sys.exit(f'run_suite failed:\n{processes.output(suite)}')
            th.stop(processes, *[p for p in (player, recorder_a) if p is not None])
        finally:
            processes.close()
    bags = {'host B': tmp / 'run'} if record is None else {'host B': tmp / 'run', 'host A': tmp / 'bag_a'}
    sent = th.commands(tmp / 'run')
    received = {where: th.contacts(bag) for where, bag in bags.items()}
    print(f'realtime 1 kHz across two hosts ({args.duration:g} s, discovery {args.discovery}, '
          f'recorder on host A: {args.record_on_a}, SCHED_FIFO {args.priority or "off"}):')
    print('  ' + th.timing_summary({w: th.lateness_ms(r) for w, r in received.items()},
                                   {w: th.command_latency_ms(r, sent) for w, r in received.items()}))
    values = th.last_dynamics_diagnostics(tmp / 'run')
    print(f"  dynamics node: {values['periods']} periods, {values['late periods']} late, "
          f"{values['overruns']} overruns, max lag {values['max lag [periods]']} periods")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog='\n'.join(__doc__.splitlines()[2:]))
    parser.add_argument('--duration', type=float, default=20.0, help='realtime run [s]')
    parser.add_argument('--record-on-a', choices=tuple(RECORD_ON_A), default='contact',
                        help="host A's recorder: none, the command and clutch_contact "
                             '(default), or every topic')
    parser.add_argument('--priority', type=int, default=DEFAULT_PRIORITY,
                        help=f"SCHED_FIFO priority of host B's suite (default {DEFAULT_PRIORITY}, the "
                             "dynamics node's; 0: off)")
    parser.add_argument('--discovery', choices=('static', 'subnet'), default='static')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', '57')
    try:
        with tempfile.TemporaryDirectory(prefix='bench_two_hosts-') as tmp:
            run(args, Path(tmp))
    except RigUnavailable as missing:
        sys.exit(f'bench_two_hosts: {missing}')
    except KeyboardInterrupt:
        sys.exit('bench_two_hosts: interrupted')


if __name__ == '__main__':
    main()
