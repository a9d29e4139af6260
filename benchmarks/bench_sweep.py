"""Benchmark of sweeps (issues 11 and 25): `sweep run` timed as the command a user types.

A point is the paper's engagement (engagement_new, 1.0 s simulated: the dynamics, the
thermal network every 1 ms period, the lining temperature fed back every 10 ms) at one
(engagement time, lining state) pair. For each way of running, `sweep run` is timed whole
(wall clock of the process: Python's start, imports, the cluster, the points, the merge of
the rows) on a small and a large grid of the same points; the line through the two gives
  - the rate at the margin [points/s]: (large - small) / (wall large - wall small), and
  - the start-up [s]: what the command costs besides its points (the wall time at zero
    points on that line: cluster start, imports, first loads, merge and shutdown);
and the rate at the margin again between the large grid and the long sweep (--points),
which spans more points and so moves less with the machine.
Ways of running: the default local cluster of 1 and 2 workers (`--workers N`: started and
closed by the command), the long-lived cluster of `sweep cluster start` (2 workers,
started just before, not counted), and in the sweep process (`--serial`). Also the wall
time of a --points sweep (default 1000) on both clusters, start-up included, and the
parallel efficiency 1 -> 2 workers (rate with 2 / (2 x rate with 1)). Each measurement is
repeated --repeat times, the ways interleaved, and printed as a range: the machine is
shared, so single figures move.

    source scripts/env.sh && python benchmarks/bench_sweep.py [--small 16] [--large 160] [--points 1000] [--repeat 2]
"""
import argparse
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

SWEEP = [sys.executable, '-m', 'clutch_bringup.sweep.cli']


def sweep_file(directory, points):
    """A grid of `points` points (a multiple of 8) of the paper's engagement, 1 s each."""
    times = [round(float(t), 4) for t in np.linspace(0.3, 0.8, max(1, points // 8))]
    path = Path(directory) / f'bench{points}.yaml'
    path.write_text(textwrap.dedent(f'''
        sweep:
          scenario: engagement_new
          fixed: {{duration_s: 1.0}}
          axes:
            lining_state: {{from: 0.0, to: 1.0, count: 8}}
            engagement_time_s: {times}
          outputs: [final_lockup_s, judder_index_rad_s2, peak_disc_temperature_C]
    '''))
    return path


def timed_sweep(path, directory, *where):
    """Wall time [s] of one `sweep run` (its rows checked: every point ran without error)."""
    out = Path(directory) / 'out'
    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    done = subprocess.run([*SWEEP, 'run', str(path), '-o', str(out), '--no-progress', '--no-maps',
                           '--csv', *where], capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0 or '0 failed' not in done.stderr:
        raise RuntimeError(f'sweep run failed ({done.returncode}): {done.stderr[-2000:]}')
    return wall


def line(small, large, wall_small, wall_large):
    """(rate at the margin [points/s], start-up [s]) of two walls."""
    rate = (large - small) / (wall_large - wall_small)
    return rate, wall_small - small / rate


def span(values, fmt='{:.1f}'):
    return f'{fmt.format(min(values))}-{fmt.format(max(values))}'


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--small', type=int, default=16, help='points of the small grid (default 16)')
    parser.add_argument('--large', type=int, default=160, help='points of the large grid (default 160)')
    parser.add_argument('--points', type=int, default=1000, help='points of the long sweep (default 1000; 0: none)')
    parser.add_argument('--repeat', type=int, default=2, help='measurements of each (default 2)')
    args = parser.parse_args()
    ways = {'local cluster, 1 worker': ('--workers', '1'), 'local cluster, 2 workers': ('--workers', '2'),
            'long-lived cluster, 2 workers': (), 'this process (--serial)': ('--serial',)}
    results = {name: [] for name in ways}
    long_walls, long_lived_walls = [], []
    large_walls = {name: [] for name in ways}            # the large grid's wall of each run
    margin = {'local cluster, 2 workers': [], 'long-lived cluster, 2 workers': []}
    with tempfile.TemporaryDirectory(prefix='bench_sweep-') as directory:
        small, large = sweep_file(directory, args.small), sweep_file(directory, args.large)
        subprocess.run([*SWEEP, 'cluster', 'stop'], capture_output=True)
        for run in range(args.repeat):
            for name, where in ways.items():
                if not where:
                    subprocess.run([*SWEEP, 'cluster', 'start', '--workers', '2'], check=True,
                                   capture_output=True)
                try:
                    walls = [timed_sweep(path, directory, *where) for path in (small, large)]
                finally:
                    if not where:
                        subprocess.run([*SWEEP, 'cluster', 'stop'], check=True, capture_output=True)
                large_walls[name].append(walls[1])
                rate, startup = line(args.small, args.large, *walls)
                results[name].append((rate, startup))
                print(f'run {run + 1}: {name}: {rate:.0f} points/s at the margin, start-up {startup:.2f} s '
                      f'({args.small} points {walls[0]:.2f} s, {args.large} points {walls[1]:.2f} s)', flush=True)
            if args.points:
                many = sweep_file(directory, args.points)
                long_walls.append(timed_sweep(many, directory, '--workers', '2'))
                subprocess.run([*SWEEP, 'cluster', 'start', '--workers', '2'], check=True, capture_output=True)
                try:
                    long_lived_walls.append(timed_sweep(many, directory))
                finally:
                    subprocess.run([*SWEEP, 'cluster', 'stop'], check=True, capture_output=True)
                for name, walls in (('local cluster, 2 workers', long_walls),
                                    ('long-lived cluster, 2 workers', long_lived_walls)):
                    margin[name].append((args.points - args.large) / (walls[-1] - large_walls[name][-1]))
                print(f'run {run + 1}: {args.points} points, 2 workers: {long_walls[-1]:.1f} s wall on the local '
                      f'cluster, {long_lived_walls[-1]:.1f} s on the long-lived one, start-up included; at the '
                      f"margin {args.large} -> {args.points} points: {margin['local cluster, 2 workers'][-1]:.0f} "
                      f"and {margin['long-lived cluster, 2 workers'][-1]:.0f} points/s", flush=True)
    print(f'\nthe paper engagement (1.0 s simulated a point), `sweep run` timed whole, {args.repeat} runs:')
    for name, values in results.items():
        print(f'  {name:30s}: {span([r for r, _ in values], "{:.0f}")} points/s at the margin, '
              f'start-up {span([s for _, s in values], "{:.2f}")} s')
    one, two = results['local cluster, 1 worker'], results['local cluster, 2 workers']
    efficiency = [b[0] / (2 * a[0]) for a, b in zip(one, two)]
    print(f'  parallel efficiency 1 -> 2 workers (local cluster, at the margin): '
          f'{span([100 * e for e in efficiency], "{:.0f}")} %')
    if long_walls:
        print(f'  {args.points} points, 2 workers, start-up included: {span(long_walls)} s wall on the local '
              f'cluster, {span(long_lived_walls)} s on the long-lived one')
        for name, rates in margin.items():
            print(f'  {name:30s}: {span(rates, "{:.0f}")} points/s at the margin from {args.large} to '
                  f'{args.points} points')


if __name__ == '__main__':
    main()
