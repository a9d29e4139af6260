"""The long-lived local Dask cluster: `sweep cluster start|stop`, reused by `sweep run`.

For a user who runs many sweeps: ``sweep cluster start [--workers N]`` starts a scheduler and
N single-threaded worker processes (default: the cores available) in the background, each
worker with the compiled kernels loaded (clutch_bringup.sweep.worker), and returns once they
are up. While it runs, ``sweep run`` without --scheduler, --workers or --serial uses it
instead of starting a cluster of its own, so a sweep starts in about a second.
``sweep cluster stop`` ends it. The server is one process in a session of its own (it
outlives the shell that started it); its address and pid are in STATE_FILE
($XDG_RUNTIME_DIR/clutch_hil/sweep-cluster.json, else ~/.cache/clutch_hil/), its log beside
it. A state file whose server is gone is stale and ignored.
"""
import argparse
import json
import logging
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

#: modules every spawned worker of the sweeps' local clusters preloads
WORKER_PRELOAD = ['clutch_bringup.sweep.worker']
START_TIMEOUT_S = 120.0


class ClusterStateError(RuntimeError):
    """The long-lived cluster cannot be started or stopped (message for the user)."""


def state_file():
    """Where the running cluster's address and pid are kept."""
    runtime = os.environ.get('XDG_RUNTIME_DIR')
    base = Path(runtime) if runtime else Path(os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache')
    return base / 'clutch_hil' / 'sweep-cluster.json'


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def running():
    """{'address', 'pid', 'workers'} of the long-lived cluster if it is up, else None."""
    try:
        state = json.loads(state_file().read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(state, dict) or not isinstance(state.get('pid'), int) or not _alive(state['pid']):
        return None
    return state


def start(workers, timeout_s=START_TIMEOUT_S):
    """Start the cluster in the background and wait until its workers are up; its state."""
    if running():
        raise ClusterStateError(f"a sweep cluster is already running at {running()['address']} "
                                "(sweep cluster stop ends it)")
    path = state_file()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.unlink(missing_ok=True)
    log = path.with_suffix('.log')
    with open(log, 'w') as out:
        server = subprocess.Popen([sys.executable, '-m', 'clutch_bringup.sweep.cluster', '--serve',
                                   '--workers', str(workers), '--state', str(path)],
                                  stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                  start_new_session=True)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        state = running()
        if state is not None and state['pid'] == server.pid:
            return state
        if server.poll() is not None:
            raise ClusterStateError(f'the cluster server exited with {server.returncode}; its log: {log}')
        time.sleep(0.05)
    server.terminate()
    raise ClusterStateError(f'the cluster did not come up within {timeout_s:g} s; its log: {log}')


def stop(timeout_s=30.0):
    """End the running cluster (SIGTERM to its server); its state, or None if none runs."""
    state = running()
    if state is None:
        state_file().unlink(missing_ok=True)
        return None
    os.kill(state['pid'], signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    while _alive(state['pid']) and time.monotonic() < deadline:
        time.sleep(0.05)
    if _alive(state['pid']):
        os.killpg(state['pid'], signal.SIGKILL)      # its session: the server and its workers
    state_file().unlink(missing_ok=True)
    return state


def local_cluster(workers):
    """A LocalCluster of `workers` single-threaded worker processes (no dashboard, quiet logs:
    a worker's heartbeat racing the shutdown logs a traceback) with the sweep code and the
    compiled kernels loaded. Where fork exists this process loads them (point.warm_up)
    and the workers are forked from it, so they start with everything loaded: about 0.5 s for
    two, and closing takes 0.05 s, where spawned workers took about 3 s of CPU each to import
    and load (on the cores the sweep needs) and closing 0.7 s. Elsewhere spawned workers
    preload them (WORKER_PRELOAD)."""
    import dask
    from distributed import LocalCluster
    options = dict(n_workers=workers, threads_per_worker=1, processes=True,
                   dashboard_address=None, silence_logs=logging.CRITICAL)
    if 'fork' not in multiprocessing.get_all_start_methods():
        return LocalCluster(**options, preload=WORKER_PRELOAD)
    from clutch_bringup.sweep.point import warm_up
    warm_up()
    # for the nannies' restarts too, so not only while the cluster is made
    dask.config.set({'distributed.worker.multiprocessing-method': 'fork'})
    return LocalCluster(**options)


def serve(workers, path):
    """The server: a LocalCluster until SIGTERM / SIGINT, its state in path meanwhile."""
    stopped = threading.Event()
    for number in (signal.SIGTERM, signal.SIGINT):
        signal.signal(number, lambda *_: stopped.set())
    with local_cluster(workers) as cluster:
        tmp = path.with_suffix(f'.{os.getpid()}.tmp')
        tmp.write_text(json.dumps({'address': cluster.scheduler_address, 'pid': os.getpid(),
                                   'workers': workers}))
        os.replace(tmp, path)
        print(f'sweep cluster: {workers} workers at {cluster.scheduler_address}', flush=True)
        stopped.wait()
    path.unlink(missing_ok=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description='the server of `sweep cluster start` (internal)')
    parser.add_argument('--serve', action='store_true', required=True)
    parser.add_argument('--workers', type=int, required=True)
    parser.add_argument('--state', type=Path, required=True)
    args = parser.parse_args(argv)
    serve(args.workers, args.state)
    return 0


if __name__ == '__main__':
    sys.exit(main())
