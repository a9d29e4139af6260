"""Every benchmark's quick figures, one after the other (what `make bench` runs).

Each benchmark runs as its own process (in a process group of its own) with short
settings, under a header naming it and its command line; a benchmark that fails (non-zero
exit, or over its time limit) is reported and the next one runs. The whole takes about
5 minutes on two cores. The exit code is 1 if any benchmark failed (a summary names them),
130 on Ctrl-C (the running benchmark is stopped and cleans up after itself).

The long measurements are each benchmark's own defaults (e.g. bench_dynamics_node.py
--seconds 60 --priority 20, soak.py --minutes 10): run them one by one.

Run:  source scripts/env.sh
      python benchmarks/run_all.py [--list] [--only NAME ...] [--skip NAME ...]
"""
import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from clutch_common.child_process import die_with_parent

HERE = Path(__file__).resolve().parent
#: scripts of benchmarks/ that are not benchmarks
NOT_BENCHMARKS = {'run_all', 'bench_common'}
#: (script, quick arguments, time limit [s]) in the order they run: offline models first
QUICK = (
    ('bench_dynamics', [], 180),
    ('bench_coupled', [], 120),
    ('bench_thermal', ['--engagements', '3'], 60),
    ('study_coupling_period', ['--periods-ms', '1', '10', '--duration', '0.5'], 120),
    ('study_step_limit', [], 90),
    ('bench_sweep', ['--small', '8', '--large', '32', '--points', '0', '--repeat', '1'], 180),
    ('bench_dds_floor', ['--count', '1000'], 120),
    ('bench_profile_player', ['--seconds', '3'], 60),
    ('bench_recorder', ['--duration-s', '3'], 90),
    ('bench_bag_split', ['--minutes', '1', '--max-bag-duration-s', '20'], 120),
    ('bench_dynamics_node', ['--seconds', '10', '--priority', '20'], 120),
    ('bench_flood', ['--seconds', '5'], 120),
    ('bench_suite', ['lockstep', '--duration', '1', '--repeat', '1'], 150),
    ('bench_suite', ['realtime', '--duration', '5', '--priority', '20'], 150),
    ('bench_suite', ['realtime', '--duration', '5', '--foxglove', 'client'], 150),
    ('bench_two_hosts', ['--duration', '5'], 150),
    ('soak', ['--minutes', '0.5'], 240),
)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def run_one(script, arguments, limit_s):
    """Run one benchmark; returns (exit code or a reason, seconds)."""
    command = [sys.executable, str(HERE / f'{script}.py'), *arguments]
    start = time.monotonic()
    proc = subprocess.Popen(command, cwd=HERE.parent, start_new_session=True,
                            preexec_fn=die_with_parent)
    try:
        code = proc.wait(limit_s)
    except subprocess.TimeoutExpired:
        stop(proc)
        code = f'over its {limit_s} s limit, stopped'
    except KeyboardInterrupt:
        stop(proc)
        raise
    return code, time.monotonic() - start


def stop(proc, timeout_s=120.0):
    """SIGINT the benchmark's group (it stops what it started), then SIGKILL."""
    for signum, wait_s in ((signal.SIGINT, timeout_s), (signal.SIGKILL, None)):
        try:
            os.killpg(proc.pid, signum)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait_s)
            return
        except subprocess.TimeoutExpired:
            continue


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--list', action='store_true', help='list the runs and exit')
    parser.add_argument('--only', nargs='+', metavar='NAME', help='run only these scripts')
    parser.add_argument('--skip', nargs='+', metavar='NAME', default=[], help='skip these scripts')
    args = parser.parse_args()
    known = {script for script, _, _ in QUICK}
    unknown = (set(args.only or []) | set(args.skip)) - known
    if unknown:
        parser.error(f"unknown benchmark(s) {', '.join(sorted(unknown))}; known: "
                     f"{', '.join(sorted(known))}")
    runs = [run for run in QUICK if (not args.only or run[0] in args.only) and run[0] not in args.skip]
    if args.list:
        for script, arguments, limit_s in runs:
            print(f"{script}.py {' '.join(arguments)}  (limit {limit_s} s)")
        return 0
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _interrupt)
    unlisted = sorted(path.stem for path in HERE.glob('*.py')
                      if path.stem not in known | NOT_BENCHMARKS)
    if unlisted:
        print(f"run_all: not in its list (not run): {', '.join(unlisted)}", flush=True)
    results, start = [], time.monotonic()
    try:
        for i, (script, arguments, limit_s) in enumerate(runs, 1):
            label = ' '.join([f'{script}.py', *arguments])
            print(f'\n===== [{i}/{len(runs)}] {label}', flush=True)
            code, seconds = run_one(script, arguments, limit_s)
            if code == 0:
                status = 'ok'
            else:
                status = f'FAILED ({code})' if isinstance(code, str) else f'FAILED (exit code {code})'
            print(f'----- {label}: {status}, {seconds:.0f} s', flush=True)
            results.append((label, code == 0, status))
    except KeyboardInterrupt:
        print('\nrun_all: interrupted', file=sys.stderr)
        return 130
    failed = [(label, status) for label, ok, status in results if not ok]
    print(f'\n===== {len(results) - len(failed)} of {len(results)} benchmarks ok in '
          f'{time.monotonic() - start:.0f} s')
    for label, status in failed:
        print(f'  {label}: {status}')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
