"""Run a sweep's points on Dask (dask.distributed), or in this process, writing every row
as it arrives.

Where the points run:
- default: the long-lived local cluster of `sweep cluster start` while it runs
  (clutch_bringup.sweep.cluster), else a LocalCluster started here (worker processes, one
  thread each, no dashboard, forked from this process once it has loaded the kernels:
  cluster.local_cluster), as many workers as this process may use cores (or
  ``workers``: always a cluster of its own); closed at the end;
- ``scheduler='tcp://HOST:PORT'``: an existing Dask cluster, used as it is (its workers
  must have clutch-hil installed and see the same files: shipped data always, user
  profiles and parameter files at the same paths);
- ``serial=True``: one after the other in this process, no Dask (the reference the
  distributed rows are tested against, and for debugging).
Points are independent; a Dask task (pure=False) runs a few of them one after the other
(at most POINTS_PER_TASK, fewer when a sweep has too few points to keep every worker busy),
so the client's and the scheduler's cost per task, paid in this process on the cores the
workers need, is spread over several points. At most WINDOW tasks per worker thread are in
flight, so a large sweep does not queue all its points on the scheduler at once. Only this
process writes results (store.py), the rows of a task as one part as soon as it is done:
a killed sweep loses no written row (the points of a task still running are run again on resume).
When the cluster itself fails a task (a worker killed, say), its points are run again one
task each, and only a point whose own task fails becomes a row with that error.
"""
import itertools
import os
import sys
from dataclasses import dataclass

from tqdm import tqdm

from clutch_bringup import scenario as scn
from clutch_bringup.sweep import cluster

#: tasks in flight per worker thread
WINDOW = 4
#: most points in one Dask task (a point of the paper engagement takes about 16 ms on a
#: worker here; the sweep process spends about 2-3 ms of CPU on an empty task and 1.7 ms
#: writing a task's rows)
POINTS_PER_TASK = 8


@dataclass(frozen=True)
class PointTask:
    """What a worker needs for one point (pickled to it)."""

    index: int              # the point's number in the sweep
    values: dict            # {axis: value}: the row's inputs
    fixed: dict             # {name: value} the sweep sets for every point
    base: scn.Scenario      # the sweep's base scenario
    outputs: tuple          # coupled_metrics.OUTPUTS names the row carries



class ClusterError(RuntimeError):
    """The Dask scheduler cannot be reached or has no workers (message for the user)."""


def tasks(sweep, skip=()):
    """The PointTasks of the sweep's points not in skip (point numbers), in point order."""
    return [PointTask(index, values, sweep.fixed, sweep.base, sweep.outputs)
            for index, values in enumerate(sweep.point_values()) if index not in skip]


def available_cores():
    """Cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else (os.cpu_count() or 1)


def _client(scheduler, workers):
    """(distributed.Client, LocalCluster or None)."""
    from distributed import Client
    if scheduler:
        try:
            return Client(scheduler, timeout='10s'), None
        except (OSError, TimeoutError) as error:
            raise ClusterError(f'cannot reach the Dask scheduler at {scheduler}: {error}') from None
    if workers is None:
        state = cluster.running()
        if state is not None:
            try:
                return Client(state['address'], timeout='10s'), None
            except (OSError, TimeoutError):     # its server's pid taken by another process
                pass
    # a task the cluster fails is handled by _run_on_dask
    own_cluster = cluster.local_cluster(workers or available_cores())
    return Client(own_cluster), own_cluster


def _failed_row(task, error):
    """The row of a point whose task the cluster failed."""
    return {'point': task.index, **task.values, **dict.fromkeys(task.outputs),
            'error': f'{type(error).__name__}: {error}', 'wall_time_s': None}


def run_point(task):
    """The row of one point (point.run_point, which loads the models: it is imported
    where the points run, so the sweep process itself loads none with a cluster)."""
    from clutch_bringup.sweep.point import run_point as run_one
    return run_one(task)


def run_points_task(point_tasks):
    """The rows of a few points, run one after the other (one Dask task)."""
    return [run_point(task) for task in point_tasks]


def chunks(point_tasks, threads):
    """point_tasks in groups of at most POINTS_PER_TASK, and at least two groups per thread
    while there are points enough."""
    size = max(1, min(POINTS_PER_TASK, len(point_tasks) // (2 * threads)))
    return [point_tasks[i:i + size] for i in range(0, len(point_tasks), size)]


def _run_on_dask(pending, deliver, scheduler, workers):
    from distributed import as_completed
    client, own_cluster = _client(scheduler, workers)
    try:
        threads = sum(client.nthreads().values())
        if not threads:
            raise ClusterError(f'the Dask scheduler at {scheduler} has no workers')
        pending = iter(chunks(pending, threads))
        by_key, running = {}, as_completed()

        def submit(chunk):
            future = client.submit(run_points_task, chunk, pure=False)
            by_key[future.key] = chunk
            running.add(future)
        for chunk in itertools.islice(pending, WINDOW * threads):
            submit(chunk)
        for future in running:
            chunk = by_key.pop(future.key)
            try:
                rows = future.result()
            except Exception as error:      # noqa: BLE001 -- run_point never raises: the cluster failed it
                if len(chunk) > 1:          # which point failed it is not known: each on its own
                    for task in chunk:
                        submit([task])
                    continue
                rows = [_failed_row(chunk[0], error)]
            deliver(rows)
            next_chunk = next(pending, None)
            if next_chunk is not None:
                submit(next_chunk)
    finally:
        client.close()
        if own_cluster is not None:
            own_cluster.close()


def run_points(sweep, store, *, scheduler=None, workers=None, serial=False, progress=True):
    """Run every point that store has no row of; returns how many ran now."""
    done = store.done()
    todo = tasks(sweep, skip=done)
    total = len(done) + len(todo)
    bar = tqdm(total=total, initial=len(done), unit='point', desc=sweep.name, file=sys.stderr,
               disable=not progress, dynamic_ncols=True, smoothing=0.1)

    def deliver(rows):
        store.write(rows)
        bar.update(len(rows))
    try:
        if serial:
            for task in todo:
                deliver([run_point(task)])
        elif todo:
            _run_on_dask(todo, deliver, scheduler, workers)
    finally:
        bar.close()
    return len(todo)


def run_sweep(sweep, store, *, resume=False, scheduler=None, workers=None, serial=False,
              csv=False, progress=True):
    """Open store (a store.SweepStore), run the points it lacks, consolidate (also
    when interrupted: KeyboardInterrupt is re-raised after); returns (rows Table, points run)."""
    store.open(resume)
    try:
        ran = run_points(sweep, store, scheduler=scheduler, workers=workers, serial=serial, progress=progress)
    finally:
        table = store.consolidate(csv)
    return table, ran
