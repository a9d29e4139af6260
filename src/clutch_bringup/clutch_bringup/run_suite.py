"""run_suite: run a scenario through the whole node suite, without the ROS command line.

Starts recorder, thermal_node, dynamics_node and the profile player (or waits for your
controller) with the scenario's parameters: by default all of them in one process
(composed_suite; scenario `composed: true`), with --separate (`composed: false`) each in a
process of its own. Shows progress, forwards Ctrl-C / SIGTERM to every process group,
waits for the bag to close and prints where the results are. Exit codes: 0 done, 1 a node
failed (named), 2 bad scenario or arguments, 3 the bag misses messages the run published
(a lockstep period, a topic), 130 interrupted (the bag is still finalized).

DDS stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) unless you set
ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET (e.g. a controller on another machine); the domain
is your ROS_DOMAIN_ID.
"""
import argparse
import os
import sys
from pathlib import Path

from clutch_bringup import scenario as scn
from clutch_common.child_process import ExecutableNotFound
from clutch_bringup.suite import IncompleteBag, Suite, SuiteFailure, run_names

EXIT_INCOMPLETE_BAG = 3


class ProgressLine:
    """One updating line on a terminal, plain lines otherwise."""

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.tty = stream.isatty()
        self.open_line = False

    def __call__(self, text):
        if self.tty and text.startswith('sim t'):
            self.stream.write(f'\r\x1b[K{text}')
            self.open_line = True
        else:
            self.end()
            self.stream.write(text + '\n')
        self.stream.flush()

    def end(self):
        if self.open_line:
            self.stream.write('\n')
            self.open_line = False


def build_parser():
    parser = argparse.ArgumentParser(
        prog='run_suite', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=f"shipped scenarios: {', '.join(scn.shipped_scenarios())}\n"
               'example: run_suite engagement_worn   |   run_suite my_scenario.yaml --lining worn')
    parser.add_argument('scenario', help='scenario file (.yaml) or the name of a shipped one')
    parser.add_argument('--lining', help='override the scenario: new | worn | CSV table | a lining state '
                        'state:0.3 (0 = new, 1 = worn)')
    parser.add_argument('--time-mode', choices=scn.TIME_MODES, help='override the scenario')
    parser.add_argument('--duration', type=float, metavar='S', help='override duration_s [s]')
    parser.add_argument('--controller', choices=scn.CONTROLLERS, help='override the scenario')
    parser.add_argument('--source-id', help='override controller_source_id')
    parser.add_argument('--output-dir', help='override output_dir (bags go below it)')
    parser.add_argument('--profile', help='override the profile: a shipped name, a profile file, '
                        "or a recorded bag (its clamp_load replayed: HIL-style replay)")
    parser.add_argument('--namespace', help='run the suite in this ROS namespace (a rig, e.g. /rig1)')
    parser.add_argument('--name', help='bag directory name (default <scenario>-<timestamp>)')
    composed = parser.add_mutually_exclusive_group()
    composed.add_argument('--composed', dest='composed', action='store_true', default=None,
                          help='every node in one process (composed_suite); overrides the scenario')
    composed.add_argument('--separate', dest='composed', action='store_false',
                          help='every node its own process; overrides the scenario')
    parser.add_argument('--foxglove', action='store_true', default=None,
                        help='also serve the live graph to Foxglove (foxglove_bridge, '
                             'ws://127.0.0.1:8765 unless --foxglove-port); overrides the scenario')
    parser.add_argument('--foxglove-port', type=int, metavar='PORT',
                        help="the Foxglove bridge's TCP port (0: any free one; run_suite prints "
                             'the address); implies --foxglove; overrides foxglove_port')
    return parser


def load(args):
    return scn.load_scenario(args.scenario, lining=args.lining, time_mode=args.time_mode,
                             duration_s=args.duration, controller=args.controller,
                             controller_source_id=args.source_id, output_dir=args.output_dir,
                             composed=args.composed, namespace=args.namespace,
                             foxglove=True if args.foxglove_port is not None else args.foxglove,
                             foxglove_port=args.foxglove_port,
                             profile=str(Path(args.profile).absolute()) if args.profile and
                             Path(args.profile).exists() else args.profile)


def run(s, name=None, progress=None):
    """Run scenario s; returns (exit code, bag directory). Prints to stderr."""
    progress = progress or ProgressLine()
    bag_dir, run_dir = run_names(s, name)
    suite = Suite(s, bag_dir, run_dir, progress)
    code, failure = 0, None
    try:
        suite.write_run_files()
        progress(f'run_suite: {s.name} ({s.description or s.time_mode}), lining {s.lining}, '
                 f'{s.duration_s:g} s {s.time_mode}; ROS_DOMAIN_ID='
                 f"{os.environ.get('ROS_DOMAIN_ID', '0')}; logs in {run_dir}")
        suite.init_ros()
        if suite.start() and suite.wait_for_end():
            suite.settle()
    except SuiteFailure as error:
        failure = error
    except ExecutableNotFound as error:
        failure = SuiteFailure('', str(error))
    finally:
        getattr(progress, 'end', lambda: None)()
        if suite.stop_requested:
            progress(f'run_suite: {suite.stop_requested}: stopping every node, finalizing the bag')
        results = suite.stop_all()
        if suite.monitor is not None:
            suite.shutdown_ros()
    for name, (exit_code, killed) in results.items():
        if killed:
            progress(f'run_suite: {name} did not stop within the timeout and was killed')
    if failure is None and not suite.stop_requested:
        try:
            suite.check_bag()
        except SuiteFailure as error:
            failure = error
    if failure is not None:
        who = f' {failure.node}' if failure.node else ''
        progress(f'run_suite: FAILED{who}: {failure}')
        code = EXIT_INCOMPLETE_BAG if isinstance(failure, IncompleteBag) else 1
    elif suite.stop_requested:
        code = 130
    if bag_dir.exists():
        progress(f'run_suite: bag {bag_dir} ({sum(suite.bag_counts().values())} messages); '
                 f'node logs and parameters in {run_dir}')
    return code, bag_dir


def main(args=None):
    parser = build_parser()
    options = parser.parse_args(args)
    try:
        s = load(options)
    except scn.ScenarioError as error:
        print(f'run_suite: error: {error}', file=sys.stderr)
        return 2
    code, _ = run(s, options.name)
    return code


if __name__ == '__main__':
    sys.exit(main())
