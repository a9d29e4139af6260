"""Run a sweep's points on Dask (dask.distributed), or in this process, writing every row
as it arrives.

Where the points run:
- default: a LocalCluster started here (worker processes, one thread each, no dashboard),
  as many workers as this process may use cores (or ``workers``); closed at the end;
- ``scheduler='tcp://HOST:PORT'``: an existing Dask cluster, used as it is (its workers
  must have clutch-hil installed and see the same files: shipped data always, user
  profiles and parameter files at the same paths);
- ``serial=True``: one after the other in this process, no Dask (the reference the
  distributed rows are tested against, and for debugging).
Every point is one independent task (sweep_point.run_point, pure=False). At most WINDOW
tasks per worker thread are in flight, so a large sweep does not queue all its points on
the scheduler at once. Only this process writes results (sweep_store), each row as soon as
its task is done: a killed sweep loses no finished point. A task that the cluster itself
fails (a worker killed, say) becomes the point's row with that error.
"""
import itertools
import logging
import os
import sys

from tqdm import tqdm

from clutch_bringup.sweep_point import PointTask, run_point

#: tasks in flight per worker thread
WINDOW = 4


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
    from distributed import Client, LocalCluster
    if scheduler:
        try:
            return Client(scheduler, timeout='10s'), None
        except (OSError, TimeoutError) as error:
            raise ClusterError(f'cannot reach the Dask scheduler at {scheduler}: {error}') from None
    # its logs stay quiet (a worker's heartbeat racing the shutdown logs a traceback); a
    # task the cluster fails is the point's row with the error
    cluster = LocalCluster(n_workers=workers or available_cores(), threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.CRITICAL)
    return Client(cluster), cluster


def _failed_row(task, error):
    """The row of a point whose task the cluster failed."""
    return {'point': task.index, **task.values, **dict.fromkeys(task.outputs),
            'error': f'{type(error).__name__}: {error}', 'wall_time_s': None}


def _run_on_dask(pending, deliver, scheduler, workers):
    from distributed import as_completed
    client, cluster = _client(scheduler, workers)
    try:
        threads = sum(client.nthreads().values())
        if not threads:
            raise ClusterError(f'the Dask scheduler at {scheduler} has no workers')
        pending = iter(pending)
        by_key, running = {}, as_completed()

        def submit(task):
            future = client.submit(run_point, task, pure=False)
            by_key[future.key] = task
            running.add(future)
        for task in itertools.islice(pending, WINDOW * threads):
            submit(task)
        for future in running:
            task = by_key.pop(future.key)
            try:
                row = future.result()
            except Exception as error:      # noqa: BLE001 -- run_point never raises: the cluster failed it
                row = _failed_row(task, error)
            deliver(row)
            next_task = next(pending, None)
            if next_task is not None:
                submit(next_task)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_points(sweep, store, *, scheduler=None, workers=None, serial=False, progress=True):
    """Run every point that store has no row of; returns how many ran now."""
    done = store.done()
    todo = tasks(sweep, skip=done)
    total = len(done) + len(todo)
    bar = tqdm(total=total, initial=len(done), unit='point', desc=sweep.name, file=sys.stderr,
               disable=not progress, dynamic_ncols=True, smoothing=0.1)

    def deliver(row):
        store.write(row)
        bar.update()
    try:
        if serial:
            for task in todo:
                deliver(run_point(task))
        elif todo:
            _run_on_dask(todo, deliver, scheduler, workers)
    finally:
        bar.close()
    return len(todo)


def run_sweep(sweep, store, *, resume=False, scheduler=None, workers=None, serial=False,
              csv=False, progress=True):
    """Open store (a sweep_store.SweepStore), run the points it lacks, consolidate (also
    when interrupted: KeyboardInterrupt is re-raised after); returns (rows Table, points run)."""
    store.open(resume)
    try:
        ran = run_points(sweep, store, scheduler=scheduler, workers=workers, serial=serial, progress=progress)
    finally:
        table = store.consolidate(csv)
    return table, ran
