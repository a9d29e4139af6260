"""Helpers shared by the benchmarks (no figures of their own; not a benchmark).

- `entry(main)`: a benchmark's entry point: SIGINT and SIGTERM are Ctrl-C (a
  KeyboardInterrupt, also when started with SIGINT ignored, as `&` in a script does); it
  ends in one line and exit 130, a `BenchError` (an ordinary failure: a node that did not
  start, a run that failed) in one line and exit 1, both after every started process has
  been stopped;
- `Children`: processes a benchmark starts, each in a process group of its own (a terminal's
  Ctrl-C reaches the benchmark only, and the benchmark stops them in order), SIGINT then
  SIGKILL to the group when the with-block ends however it ends, and SIGTERM to them from
  the kernel should the benchmark itself be killed (prctl PDEATHSIG);
- `executable`: an installed executable (install/<pkg>/lib/<pkg>/<name>), like ros2 run;
- `/proc` figures: `cpu_seconds`, `rss_kib`, `processes_naming` (the processes whose
  command line holds a string, e.g. a run's params file), `CpuSampler` (their CPU over a run);
- `PlatformFloor`: the machine's own floor for 1 ms deadlines (platform_jitter.c, C,
  SCHED_FIFO), to run beside a realtime figure in the same hour;
- the dynamics node's realtime figures from its /diagnostics (`dynamics_values`,
  `NodeTiming`) and lateness percentiles of received samples (`lateness_figures`).

Run a benchmark from the repository with the workspace sourced:
    source scripts/env.sh && python benchmarks/<bench>.py --help
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from clutch_common.child_process import (ExecutableNotFound, executable_path, signal_group,
                                         start_in_group, stop_group)

DYNAMICS_HARDWARE_ID = 'clutch_dynamics'


class BenchError(RuntimeError):
    """An ordinary failure of a benchmark: str() is what the user reads (no traceback)."""


# ---- entry point --------------------------------------------------------------------------
def _interrupt(signum, frame):
    raise KeyboardInterrupt


def entry(main):
    """Run main() (returns an exit code or None) and exit with its code (module doc)."""
    prog = Path(sys.argv[0]).stem
    for signum in (signal.SIGINT, signal.SIGTERM):   # also when started with SIGINT ignored
        signal.signal(signum, _interrupt)
    try:
        code = main()
    except KeyboardInterrupt:
        print(f'{prog}: interrupted; every process it started is stopped', file=sys.stderr)
        code = 130
    except BenchError as error:
        print(f'{prog}: error: {error}', file=sys.stderr)
        code = 1
    except ModuleNotFoundError as error:
        print(f'{prog}: error: {error}: source scripts/env.sh first (after make setup)',
              file=sys.stderr)
        code = 1
    sys.exit(code or 0)


def ros_environment():
    """DDS stays on this machine unless the caller chose otherwise, and this process and
    those it starts set up the middleware as the suite's nodes do (clutch_common.middleware)."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    from clutch_common import middleware
    middleware.prepare()


def init_ros(name):
    """(context, node, EventsExecutor) of a benchmark-side node, without rclpy's signal
    handlers (Ctrl-C stays a KeyboardInterrupt the benchmark cleans up after)."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(name, context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    return context, node, executor


def close_ros(context, node, executor):
    import rclpy
    try:
        executor.shutdown()
    except Exception:            # noqa: BLE001 - shutting down; nothing to report
        pass
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def spin_until(executor, condition, timeout_s, step_s=0.02):
    """Spin until condition() holds or timeout_s [s] passes; returns condition()."""
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=step_s)
    return condition()


def spin_for(executor, seconds, step_s=0.02):
    spin_until(executor, lambda: False, seconds, step_s)


# ---- processes ----------------------------------------------------------------------------
def executable(package, name):
    """install/<package>/lib/<package>/<name> through the ament index (like ros2 run)."""
    try:
        return executable_path(package, name)
    except ExecutableNotFound as error:
        raise BenchError(f'{error} (source scripts/env.sh after make setup)') from None


class Children:
    """Processes of a benchmark (module doc). Use as a context manager:

        with Children() as children:
            node = children.start('dynamics_node', [exe, '--ros-args', ...])
    """

    def __init__(self, log_dir=None):
        self._own_dir = log_dir is None
        self.log_dir = Path(log_dir or tempfile.mkdtemp(prefix='bench-logs-'))
        self.log_dir.mkdir(parents=True, exist_ok=True)     # --log-dir DIR need not exist
        self.procs = {}
        self.stop_timeouts = {}

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.stop_all()
        failed = exc_type is not None and issubclass(exc_type, BenchError)
        if self._own_dir and not failed:      # a failure's logs stay (its message names them)
            shutil.rmtree(self.log_dir, ignore_errors=True)
        return False

    def start(self, name, command, env=None, stop_timeout_s=15.0):
        """Start command (a list) in a new process group, output to <log_dir>/<name>.log;
        stopping it waits stop_timeout_s [s] after SIGINT before SIGKILL."""
        with open(self.log_path(name), 'w') as log:
            proc = start_in_group(command, log, env=env)
        self.procs[name] = proc
        self.stop_timeouts[name] = stop_timeout_s
        return proc

    def log_path(self, name):
        return self.log_dir / f'{name}.log'

    def log(self, name):
        try:
            return self.log_path(name).read_text(errors='replace')
        except OSError:
            return ''

    def tail(self, name, lines=12):
        text = '\n'.join(f'    {line}' for line in self.log(name).splitlines()[-lines:])
        return f'{name} log ({self.log_path(name)}):\n{text}'

    def stop(self, name, timeout_s=None):
        """SIGINT the group, wait timeout_s (default: the one given to start), then
        SIGKILL; returns the exit code."""
        proc = self.procs[name]
        reaped = proc.returncode is not None     # then its group id is not ours any more
        code, _ = stop_group(proc, self.stop_timeouts[name] if timeout_s is None else timeout_s)
        if not reaped:
            signal_group(proc, signal.SIGKILL)   # nothing of the group is left behind
        return code

    def stop_all(self):
        """Stop every process, the last started first; a second Ctrl-C meanwhile kills."""
        for name in reversed(list(self.procs)):
            try:
                self.stop(name)
            except KeyboardInterrupt:
                for proc in self.procs.values():
                    signal_group(proc, signal.SIGKILL)
                    proc.wait()
                raise


# ---- /proc ----------------------------------------------------------------------------------
def cpu_seconds(pid):
    """User + system CPU time [s] of a process (/proc/<pid>/stat); None when it is gone."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def rss_kib(pid):
    """Resident set size [KiB] of a process (/proc/<pid>/status VmRSS); None when gone."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def processes_naming(text):
    """{pid: name} of the processes whose command line contains text; the name is the
    program's (the script's for a Python entry point: dynamics_node, composed_suite...)."""
    found = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            argv = (entry / 'cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        argv = [arg.decode(errors='replace') for arg in argv if arg]
        if not any(text in arg for arg in argv):
            continue
        program = next((arg for arg in argv if 'python' not in Path(arg).name), argv[0])
        found[int(entry.name)] = Path(program).name
    return found


class CpuSampler:
    """Samples the CPU time [s] of the processes whose command line holds a text, every
    period_s in a thread, while the with-block runs: `samples` [(wall [s, time.time], {pid:
    CPU [s]})]; `rate(start, end)` the CPU seconds per wall second spent in [start, end] by
    the processes alive then (each process's last sample minus its first in the window)."""

    def __init__(self, text, period_s=0.2):
        self.text, self.period_s = text, period_s
        self.samples = []
        self._stop = None

    def __enter__(self):
        import threading
        self._stop = threading.Event()

        def sample():
            while not self._stop.wait(self.period_s):
                pids = processes_naming(self.text)
                cpu = {pid: cpu_seconds(pid) for pid in pids}
                self.samples.append((time.time(), {pid: c for pid, c in cpu.items() if c is not None},
                                     pids))
        self._thread = threading.Thread(target=sample, name='cpu sampler', daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        return False

    def rate(self, start, end, names=None):
        """CPU [s] per wall second in [start, end] of the processes (of these program
        names, if given) sampled in that window; None without two samples in it."""
        window = [(t, cpu, pids) for t, cpu, pids in self.samples if start <= t <= end]
        if len(window) < 2:
            return None
        spent = 0.0
        for pid in window[-1][1]:
            if names is not None and window[-1][2].get(pid) not in names:
                continue
            values = [cpu[pid] for _, cpu, _ in window if pid in cpu]
            spent += values[-1] - values[0]
        return spent / (window[-1][0] - window[0][0])


# ---- the platform's own floor ----------------------------------------------------------------
PLATFORM_JITTER_SOURCE = Path(__file__).with_name('platform_jitter.c')


class PlatformFloor:
    """The C loop of platform_jitter.c (SCHED_FIFO 30, locked memory, absolute 1 ms deadlines),
    built once with gcc into a temporary directory: `run(seconds)` -> (on time (<= 1 ms late),
    on time (<= 0.5 ms), worst lateness [ms])."""

    def __init__(self):
        self._dir = tempfile.mkdtemp(prefix='platform-jitter-')
        self.binary = Path(self._dir) / 'platform_jitter'
        built = subprocess.run(['gcc', '-O2', '-o', str(self.binary), str(PLATFORM_JITTER_SOURCE)],
                               capture_output=True, text=True)
        if built.returncode != 0:
            raise BenchError(f'cannot build {PLATFORM_JITTER_SOURCE.name}: {built.stderr.strip()}')

    def run(self, seconds):
        import re
        periods = int(seconds * 1000)
        done = subprocess.run([str(self.binary), str(periods)], capture_output=True, text=True)
        found = re.search(r'later than 1 ms: (\d+), than 0.5 ms: (\d+), max ([0-9.]+) ms', done.stdout)
        if done.returncode != 0 or not found:
            raise BenchError(f'the platform loop failed: {done.stdout.strip()} {done.stderr.strip()}')
        return (1 - int(found.group(1)) / periods, 1 - int(found.group(2)) / periods,
                float(found.group(3)))

    def close(self):
        shutil.rmtree(self._dir, ignore_errors=True)


# ---- the dynamics node's figures ----------------------------------------------------------
def dynamics_values(array):
    """{key: value} of the dynamics node's status in a DiagnosticArray, or None."""
    for status in array.status:
        if status.hardware_id == DYNAMICS_HARDWARE_ID:
            values = {kv.key: kv.value for kv in status.values}
            values['_message'] = status.message
            return values
    return None


@dataclass
class NodeTiming:
    """The dynamics node's realtime figures from its /diagnostics values (oldest first):
    counters from the last, lateness from the 1 s windows (each window's p50/p99/max)."""

    periods: int
    late: int
    overruns: int
    max_lag: int
    p50_ms: float          # median of the windows' p50
    p99_ms: float          # worst window's p99
    p99_median_ms: float   # median window's p99
    max_ms: float          # worst window's max
    jitter_p99_ms: float   # worst window's tick jitter p99
    windows: int

    @classmethod
    def of(cls, values_list):
        if not values_list or 'late periods' not in values_list[-1]:
            raise BenchError('no realtime /diagnostics of the dynamics node')
        import numpy as np
        final = values_list[-1]
        windows = [v for v in values_list if 'lateness p99 [ms]' in v]

        def figures(key):
            return [float(v[key]) for v in windows if key in v] or [float('nan')]
        return cls(periods=int(final['periods']), late=int(final['late periods']),
                   overruns=int(final['overruns']), max_lag=int(final['max lag [periods]']),
                   p50_ms=float(np.median(figures('lateness p50 [ms]'))),
                   p99_ms=max(figures('lateness p99 [ms]')),
                   p99_median_ms=float(np.median(figures('lateness p99 [ms]'))),
                   max_ms=max(figures('lateness max [ms]')),
                   jitter_p99_ms=max(figures('tick jitter p99 [ms]')), windows=len(windows))

    @property
    def on_time(self):
        """Share of periods on time: 1 - late periods / periods."""
        return 1.0 - self.late / self.periods if self.periods else float('nan')

    def lines(self):
        return [f'periods {self.periods}, late (> 1 period after the due time) {self.late}: '
                f'on time {100 * self.on_time:.3f} %',
                f'lateness p50 {self.p50_ms:.3f} ms (median of {self.windows} 1 s windows), '
                f'p99 {self.p99_ms:.3f} ms (worst window; median window {self.p99_median_ms:.3f}), '
                f'max {self.max_ms:.3f} ms',
                f'overruns (ticks that found more than one period due) {self.overruns}, max lag '
                f'{self.max_lag} periods; tick jitter p99 {self.jitter_p99_ms:.3f} ms (worst window)']


def lateness_figures(lateness_ns, period_ns=1_000_000):
    """(on-time share (<= one period late), p50, p99, max [ms]) of lateness samples [ns]."""
    import numpy as np
    if len(lateness_ns) == 0:
        return float('nan'), float('nan'), float('nan'), float('nan')
    values = np.asarray(lateness_ns, dtype=np.int64)
    ms = values / 1e6
    return (float(np.mean(values <= period_ns)), float(np.percentile(ms, 50)),
            float(np.percentile(ms, 99)), float(ms.max()))
