"""Sweeps run: a real Dask scheduler and two workers give the serial rows to the last bit;
a SIGKILLed sweep resumes without losing or redoing a written row; a task the cluster fails
costs only the point that failed it; reused models give the numbers of fresh ones; a failed
point is a row with its error."""
import os
import signal
import socket
import struct
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from clutch_bringup import coupled, coupled_metrics
from clutch_bringup import scenario as scn
from clutch_bringup.sweep import axes, point, run
from clutch_bringup.sweep.file import load_sweep
from clutch_bringup.sweep.run import POINTS_PER_TASK, chunks, run_sweep
from clutch_bringup.sweep.store import StoreError, SweepStore

from harness import executable

pytestmark = pytest.mark.slow        # real dask clusters and killed sweeps: the second tier

DASK = Path(sys.executable).with_name('dask')


def sweep_file(tmp_path, body, name='sweep.yaml'):
    path = tmp_path / name
    path.write_text('sweep:\n  scenario: engagement_new\n' + textwrap.indent(textwrap.dedent(body), '  '))
    return path


def bits(table):
    """Rows without wall_time_s, floats as their 8 bytes (so -0.0 != 0.0 and NaN == NaN)."""
    return [{k: struct.pack('<d', v) if isinstance(v, float) else v for k, v in row.items() if k != 'wall_time_s'}
            for row in table.to_pylist()]


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.fixture
def dask_cluster(tmp_path, processes):
    """A `dask scheduler` and two `dask worker` processes on localhost, each in its own
    process group, all killed at the end (also when the test fails: harness.processes)."""
    port = free_port()
    address = f'tcp://127.0.0.1:{port}'
    processes.spawn('scheduler', [DASK, 'scheduler', '--host', '127.0.0.1', '--port', port, '--no-dashboard'])
    for k in range(2):
        processes.spawn(f'worker-{k}', [DASK, 'worker', address, '--nthreads', 1, '--no-dashboard',
                                        '--name', f'w{k}', '--local-directory', tmp_path / f'worker-{k}'])
    from distributed import Client
    with Client(address, timeout='60s') as client:
        client.wait_for_workers(2, timeout=120)
        assert len(client.nthreads()) == 2
    return address


MIXED = '''
    fixed: {duration_s: 0.4}
    axes:
      lining_state: [0.0, 0.5, 1.0]
      engagement_time_s: [0.3, 0.5]
      step_s: [1.0e-4, 2.0e-3]          # 2 ms diverges: a failed point is a row
    outputs: [final_lockup_s, stick_slip_transitions, judder_index_rad_s2, peak_disc_temperature_C,
              friction_work_J, energy_balance_residual_J]
'''


def test_a_real_dask_cluster_gives_the_serial_rows_to_the_last_bit(tmp_path, dask_cluster):
    sweep = load_sweep(sweep_file(tmp_path, MIXED))
    serial, ran = run_sweep(sweep, SweepStore(tmp_path / 'serial', sweep), serial=True, progress=False)
    assert ran == 12 and serial.num_rows == 12
    distributed, ran = run_sweep(sweep, SweepStore(tmp_path / 'dask', sweep), scheduler=dask_cluster,
                                 progress=False)
    assert ran == 12
    assert bits(distributed) == bits(serial)
    rows = serial.to_pylist()
    assert [r['point'] for r in rows] == list(range(12))
    failed = [r for r in rows if r['error']]
    assert [r['step_s'] for r in failed] == [2e-3] * 6 and all(r['judder_index_rad_s2'] is None for r in failed)
    assert all(r['stick_slip_transitions'] == 1 for r in rows if not r['error'])
    # both are the model's own numbers: point 0 is the base scenario at the new lining
    base = scn.load_scenario('engagement_new', duration_s=0.4)
    config = axes.configure(base, {'lining_state': 0.0, 'engagement_time_s': 0.3, 'step_s': 1e-4})
    direct = coupled_metrics.report(coupled.simulate(axes.clamp_loads(config), **config.simulate_arguments()))
    assert bits(pq.read_table(tmp_path / 'dask' / 'results.parquet').slice(0, 1)) == bits_of_report(
        rows[0], direct, sweep.outputs)


def bits_of_report(row, report, outputs):
    expected = {**{k: row[k] for k in ('point', 'lining_state', 'engagement_time_s', 'step_s')},
                **{name: report[name] for name in outputs}, 'error': ''}
    return [{k: struct.pack('<d', v) if isinstance(v, float) else v for k, v in expected.items()}]


@pytest.mark.parametrize('points, threads', [(1, 2), (7, 2), (16, 2), (81, 2), (81, 40)])
def test_the_points_go_to_dask_in_order_a_few_per_task_and_every_thread_gets_work(points, threads):
    groups = chunks(list(range(points)), threads)
    assert [p for group in groups for p in group] == list(range(points))
    assert max(len(group) for group in groups) <= POINTS_PER_TASK
    assert len(groups) >= min(points, 2 * threads)


def test_a_task_the_cluster_fails_costs_only_the_point_that_failed_it(monkeypatch):
    """A task of several points that fails is run again one point per task: only the point
    whose own task fails is a row with the error, every other point gets its row."""
    import logging
    from distributed import Client, LocalCluster

    def run_point(task):
        if task.index == 3:
            raise RuntimeError('worker lost')       # what the cluster reports for a dead worker
        return {'point': task.index, **task.values, 'y': 2.0 * task.index, 'error': '', 'wall_time_s': 0.0}

    def in_process_cluster(scheduler, workers):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=False,
                               dashboard_address=None, silence_logs=logging.CRITICAL)
        return Client(cluster), cluster
    monkeypatch.setattr(run, 'run_point', run_point)
    monkeypatch.setattr(run, '_client', in_process_cluster)
    rows = []
    run._run_on_dask([run.PointTask(i, {'x': float(i)}, {}, None, ('y',)) for i in range(20)],
                     rows.extend, None, 2)
    assert sorted(r['point'] for r in rows) == list(range(20))
    assert [r['point'] for r in rows if r['error']] == [3]
    assert rows[[r['point'] for r in rows].index(3)]['error'] == 'RuntimeError: worker lost'
    assert all(r['y'] == 2.0 * r['point'] for r in rows if not r['error'])


def test_a_point_on_a_reused_simulator_equals_a_fresh_run():
    base = scn.load_scenario('engagement_new', duration_s=0.3)
    config = axes.configure(base, {'lining_state': 0.7, 'engine_mean_torque_Nm': 280.0})
    fresh = coupled.simulate(axes.clamp_loads(config), **config.simulate_arguments())
    first = point.run(config)
    again = point.run(config)
    assert again.simulator is first.simulator                      # built once, restarted
    for result in (first, again):
        assert result.dynamics.tobytes() == fresh.dynamics.tobytes()
        assert result.thermal.tobytes() == fresh.thermal.tobytes()


def run_command(*args):
    return [str(executable('clutch_bringup', 'sweep')), 'run', *map(str, args), '--no-progress', '--no-maps']


def test_a_sigkilled_sweep_resumes_without_losing_or_redoing_a_written_row(tmp_path):
    path = sweep_file(tmp_path, '''
        fixed: {duration_s: 0.6}
        axes:
          lining_state: {from: 0.0, to: 1.0, count: 6}
          engagement_time_s: {from: 0.25, to: 0.7, count: 10}
        outputs: [final_lockup_s, judder_index_rad_s2, peak_disc_temperature_C]
    ''')
    out = tmp_path / 'results'
    parts = out / 'parts'
    log = open(tmp_path / 'killed.log', 'w')
    proc = subprocess.Popen(run_command(path, '-o', out, '--workers', '1'), stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120.0
        while len(list(parts.glob('point-*.parquet'))) < 5 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)             # the sweep process, not its workers
        proc.wait()
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)       # then its orphaned local cluster
        except ProcessLookupError:
            pass
        log.close()
    before = {row['point']: row for p in parts.glob('point-*.parquet') for row in pq.read_table(p).to_pylist()}
    assert 5 <= len(before) < 60 and not (out / 'results.parquet').exists(), (tmp_path / 'killed.log').read_text()
    (parts / '.point-0000059.parquet.12345.tmp').write_bytes(b'PAR1 half a file')   # as a kill mid-write leaves

    resumed = subprocess.run(run_command(path, '-o', out, '--resume', '--workers', '1'),
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f'60 rows ({60 - len(before)} run now' in resumed.stderr
    rows = pq.read_table(out / 'results.parquet').to_pylist()
    assert [r['point'] for r in rows] == list(range(60))
    for index, row in before.items():
        assert rows[index] == row               # kept as written, wall_time_s too: not run again
    reference, _ = run_sweep(load_sweep(path), SweepStore(tmp_path / 'reference', load_sweep(path)),
                             serial=True, progress=False)
    assert bits(pq.read_table(out / 'results.parquet')) == bits(reference)
    assert not list(parts.iterdir())              # merged, the temporary file removed


def test_sigterm_keeps_the_rows_so_far_and_says_how_to_resume(tmp_path):
    path = sweep_file(tmp_path, '''
        fixed: {duration_s: 0.5}
        axes: {lining_state: {from: 0.0, to: 1.0, count: 40}}
        outputs: [judder_index_rad_s2]
    ''')
    out = tmp_path / 'results'
    proc = subprocess.Popen(run_command(path, '-o', out, '--serial'), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120.0
        while len(list((out / 'parts').glob('point-*.parquet'))) < 3 and time.monotonic() < deadline:
            time.sleep(0.005)
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, stderr
    done = pq.read_table(out / 'results.parquet').num_rows
    assert 3 <= done < 40
    assert f'interrupted: {done} of 40 points done' in stderr and '--resume' in stderr


def test_a_results_directory_of_another_sweep_is_refused(tmp_path):
    first = load_sweep(sweep_file(tmp_path, 'axes: {lining_state: [0.0, 1.0]}\n', 'a.yaml'))
    other = load_sweep(sweep_file(tmp_path, 'axes: {lining_state: [0.0, 0.5]}\n', 'b.yaml'))
    store = SweepStore(tmp_path / 'out', first)
    store.open(resume=False)
    assert SweepStore(tmp_path / 'out', first).open(resume=False) == set()     # no row yet: taken over
    store.write([{'point': 1, 'lining_state': 1.0, 'error': 'ValueError: for the test', 'wall_time_s': 0.0}])
    with pytest.raises(StoreError, match='holds another sweep'):
        SweepStore(tmp_path / 'out', other).open(resume=True)
    with pytest.raises(StoreError, match='add --resume'):
        SweepStore(tmp_path / 'out', first).open(resume=False)
    assert SweepStore(tmp_path / 'out', first).open(resume=True) == {1}


def test_the_long_lived_cluster_is_used_by_sweep_run_until_it_is_stopped(tmp_path):
    """`sweep cluster start` leaves a scheduler and warm workers running in the background,
    `sweep run` (no --scheduler / --workers / --serial) takes the serial rows from it to the
    last bit, `sweep cluster stop` ends every process of it and the next run starts a
    cluster of its own."""
    env = {**os.environ, 'XDG_RUNTIME_DIR': str(tmp_path / 'runtime')}
    sweep_exe = [executable('clutch_bringup', 'sweep')]

    def sweep_cmd(*args):
        return subprocess.run([*sweep_exe, *args], env=env, capture_output=True, text=True, timeout=300)
    path = sweep_file(tmp_path, '''
        fixed: {duration_s: 0.3}
        axes:
          lining_state: [0.0, 1.0]
          engagement_time_s: [0.3, 0.5]
        outputs: [final_lockup_s, judder_index_rad_s2, peak_disc_temperature_C]
    ''')
    started = sweep_cmd('cluster', 'start', '--workers', '1')
    assert started.returncode == 0, started.stderr
    state = (tmp_path / 'runtime' / 'clutch_hil' / 'sweep-cluster.json')
    pid = __import__('json').loads(state.read_text())['pid']
    try:
        assert sweep_cmd('cluster', 'start').returncode == 1          # one at a time
        used = sweep_cmd('run', str(path), '-o', str(tmp_path / 'on_cluster'), '--no-progress')
        assert used.returncode == 0 and 'on the sweep cluster of 1 workers' in used.stderr, used.stderr
    finally:
        stopped = sweep_cmd('cluster', 'stop')
    assert stopped.returncode == 0 and 'stopped' in stopped.stdout
    assert not state.exists()
    with pytest.raises(ProcessLookupError):
        os.killpg(pid, 0)                                   # the server's session is gone
    sweep = load_sweep(path)
    serial, _ = run_sweep(sweep, SweepStore(tmp_path / 'serial', sweep), serial=True, progress=False)
    assert bits(pq.read_table(tmp_path / 'on_cluster' / 'results.parquet')) == bits(serial)
    assert 'sweep cluster: none was running' in sweep_cmd('cluster', 'stop').stdout
