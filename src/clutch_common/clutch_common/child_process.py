"""A child process of the suite's tools (run_suite's nodes, a benchmark's processes, a
test's processes): an installed executable found as `ros2 run` finds it, started in a
process group of its own with its output in a log, signalled as a group, stopped with
SIGINT and then SIGKILL. No rclpy here.
"""
import ctypes
import os
import signal
import subprocess
from pathlib import Path

PR_SET_PDEATHSIG = 1


class ExecutableNotFound(RuntimeError):
    """The package or its executable is not installed (message for the user)."""


def executable_path(package, executable):
    """<prefix>/lib/<package>/<executable>, the prefix from the ament index (as `ros2 run`)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise ExecutableNotFound(f'package {package} is not installed (AMENT_PREFIX_PATH: '
                                 f"{os.environ.get('AMENT_PREFIX_PATH', '')!r}); build it "
                                 'and source install/setup.bash') from None
    path = Path(prefix) / 'lib' / package / executable
    if not os.access(path, os.X_OK):
        raise ExecutableNotFound(f'{package} has no executable {executable} ({path})')
    return path


def die_with_parent():
    """In the child (preexec_fn): SIGTERM when the parent dies, even by SIGKILL (Linux
    prctl), so a killed runner leaves no process behind and a recorder still finalizes."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def start_in_group(argv, log, env=None, orphan_signal=True):
    """Popen of argv in a new session (its own process group), stdout and stderr to the open
    file log, no stdin; orphan_signal: SIGTERM when this process dies (die_with_parent)."""
    return subprocess.Popen([str(part) for part in argv], stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True, env=env,
                            preexec_fn=die_with_parent if orphan_signal else None)


def signal_group(proc, signum):
    """Send signum to proc's process group; nothing if it is gone (or no longer ours)."""
    try:
        os.killpg(proc.pid, signum)
    except (ProcessLookupError, PermissionError):
        pass


def wait_or_kill(proc, timeout_s):
    """Wait timeout_s [s] for proc's exit, SIGKILL the group if it did not come; (code, killed)."""
    try:
        return proc.wait(timeout_s), False
    except subprocess.TimeoutExpired:
        signal_group(proc, signal.SIGKILL)
        return proc.wait(), True


def stop_group(proc, timeout_s):
    """SIGINT the group, then wait_or_kill; (code, killed)."""
    if proc.returncode is not None:      # reaped before: its group id is not ours any more
        return proc.returncode, False
    if proc.poll() is None:
        signal_group(proc, signal.SIGINT)
    return wait_or_kill(proc, timeout_s)


def exit_description(code):
    """'exit code 1' / 'killed by SIGKILL' for a Popen return code."""
    if code is not None and code < 0:
        try:
            return f'killed by {signal.Signals(-code).name}'
        except ValueError:
            return f'killed by signal {-code}'
    return f'exit code {code}'
