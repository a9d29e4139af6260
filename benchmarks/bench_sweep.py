"""Benchmark of sweeps (issue 11): points per second in this process (no Dask) and on a
local Dask cluster of 1 and 2 workers, and the parallel efficiency from 1 to 2 workers
(rate with 2 / (2 x rate with 1)).

A point is the paper's engagement (engagement_new, 1.0 s simulated: the dynamics and the
thermal network every 1 ms period, the lining temperature fed back every 10 ms) at one
(engagement time, lining state) pair, run the way `sweep run` runs it:
sweep_run.run_points into a results directory (a parquet part per point). The clusters are
started and warmed up (every worker has run a point, so numba's cache is loaded) before
the clock starts: the figures are the steady throughput, and the cluster start-up is
printed apart, and so is what a point costs the sweep process (the client and, for a
LocalCluster, the scheduler: CPU time per point) next to the time a point takes on its
worker (the rows' wall_time_s): on two cores the sweep process and the two workers share
them.

    source scripts/env.sh && python benchmarks/bench_sweep.py [--points 80] [--repeat 3] [--points-per-task 4]
"""
import argparse
import logging
import resource
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

from clutch_bringup import sweep_run
from clutch_bringup.sweep import load_sweep
from clutch_bringup.sweep_run import run_points
from clutch_bringup.sweep_store import SweepStore, read_rows


def bench_sweep(directory, points, name):
    """A grid of about `points` points of the paper's engagement (1 s simulated each)."""
    times = [round(float(t), 4) for t in np.linspace(0.3, 0.8, max(1, points // 8))]
    path = Path(directory) / f'{name}.yaml'
    path.write_text(textwrap.dedent(f'''
        sweep:
          scenario: engagement_new
          fixed: {{duration_s: 1.0}}
          axes:
            lining_state: {{from: 0.0, to: 1.0, count: 8}}
            engagement_time_s: {times}
          outputs: [final_lockup_s, judder_index_rad_s2, peak_disc_temperature_C]
    '''))
    return load_sweep(path)


def cpu_s():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def timed_run(sweep, directory, **where):
    """(points/s, CPU [ms] of this process per point, mean wall_time_s of a point [ms])."""
    store = SweepStore(Path(directory) / sweep.name, sweep)
    store.open(resume=False)
    start, cpu = time.perf_counter(), cpu_s()
    ran = run_points(sweep, store, progress=False, **where)
    wall, cpu = time.perf_counter() - start, cpu_s() - cpu
    point_ms = 1e3 * float(np.mean(read_rows(store.directory)['wall_time_s'].to_numpy()))
    return ran / wall, 1e3 * cpu / ran, point_ms


def cluster_rate(workers, points, directory, label):
    from distributed import Client, LocalCluster
    start = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        warm = bench_sweep(directory, 8 * workers, f'warm-{label}')
        timed_run(warm, directory, scheduler=cluster.scheduler_address)
        started = time.perf_counter() - start
        measured = timed_run(bench_sweep(directory, points, label), directory, scheduler=cluster.scheduler_address)
        assert len(client.nthreads()) == workers
    return measured, started


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--points', type=int, default=80, help='points per measurement (default 80)')
    parser.add_argument('--repeat', type=int, default=3, help='measurements of each (default 3)')
    parser.add_argument('--points-per-task', type=int, default=sweep_run.POINTS_PER_TASK,
                        help=f'most points in one Dask task (default {sweep_run.POINTS_PER_TASK}, as `sweep run`)')
    args = parser.parse_args()
    sweep_run.POINTS_PER_TASK = args.points_per_task
    results = {'serial': [], 1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix='bench_sweep-') as directory:
        timed_run(bench_sweep(directory, 8, 'warm-serial'), directory, serial=True)
        for run in range(args.repeat):
            rate, _, point_ms = timed_run(bench_sweep(directory, args.points, f'serial-{run}'),
                                          directory, serial=True)
            results['serial'].append(rate)
            print(f'run {run + 1}: serial: {rate:.1f} points/s ({point_ms:.0f} ms a point)', flush=True)
            for workers in (1, 2):
                (rate, cpu_ms, point_ms), started = cluster_rate(workers, args.points, directory,
                                                                 f'dask{workers}-{run}')
                results[workers].append(rate)
                print(f'run {run + 1}: {workers} worker(s): {rate:.1f} points/s ({point_ms:.0f} ms a point on '
                      f'its worker; sweep process {cpu_ms:.1f} ms CPU a point; cluster start + warm-up '
                      f'{started:.1f} s)', flush=True)
            print(f'run {run + 1}: parallel efficiency 1 -> 2 workers: {results[2][-1] / (2 * results[1][-1]):.0%}',
                  flush=True)

    def span(values, fmt='{:.1f}'):
        return f'{fmt.format(min(values))}-{fmt.format(max(values))}'
    efficiency = [two / (2 * one) for one, two in zip(results[1], results[2])]
    print(f'\n{args.points} points of the paper engagement (1.0 s simulated each), {args.repeat} runs, '
          f'at most {args.points_per_task} points per Dask task:')
    print(f'  this process, no Dask : {span(results["serial"])} points/s')
    print(f'  local cluster, 1 worker : {span(results[1])} points/s')
    print(f'  local cluster, 2 workers: {span(results[2])} points/s')
    print(f'  parallel efficiency 1 -> 2 workers: {span([100 * e for e in efficiency], "{:.0f}")} %')


if __name__ == '__main__':
    main()
