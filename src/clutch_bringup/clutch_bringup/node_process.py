"""One node of the suite as an operating-system process: the installed executable, resolved
like `ros2 run` does (ament index prefix / lib / package / executable), started in a
process group of its own with a generated params file, its output in a log file.
No rclpy here.
"""
import ctypes
import os
import signal
import subprocess
from pathlib import Path

PR_SET_PDEATHSIG = 1


def _interrupt_when_orphaned():
    """In the child: get SIGTERM when the runner dies, even by SIGKILL (Linux prctl), so a
    killed runner leaves no nodes behind and the recorder still finalizes its bag."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


class ExecutableNotFound(RuntimeError):
    """The package or its executable is not installed (message for the user)."""


def executable_path(package, executable):
    """install/<package>/lib/<package>/<executable>, found through the ament index."""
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


def exit_description(code):
    """'exit code 1' / 'killed by SIGKILL' for a Popen return code."""
    if code is not None and code < 0:
        try:
            return f'killed by {signal.Signals(-code).name}'
        except ValueError:
            return f'killed by signal {-code}'
    return f'exit code {code}'


class NodeProcess:
    """A started node: its name, process (own process group) and log file."""

    def __init__(self, name, package, executable, params_file, log_dir, extra_args=(),
                 ros_args=()):
        self.name = name
        self.log_path = Path(log_dir) / f'{name}.log'
        command = [str(executable_path(package, executable)), *extra_args,
                   '--ros-args', '--params-file', str(params_file), *ros_args]
        self._log = open(self.log_path, 'w')
        self.process = subprocess.Popen(command, stdout=self._log, stderr=subprocess.STDOUT,
                                        stdin=subprocess.DEVNULL, start_new_session=True,
                                        preexec_fn=_interrupt_when_orphaned)
        self.pid = self.process.pid

    def poll(self):
        return self.process.poll()

    @property
    def running(self):
        return self.process.poll() is None

    def signal(self, signum):
        """Send signum to the node's whole process group (if it still runs)."""
        if self.running:
            try:
                os.killpg(self.pid, signum)
            except ProcessLookupError:
                pass

    def wait(self, timeout_s):
        """Wait for the exit; returns the code, or None on timeout."""
        try:
            return self.process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, timeout_s):
        """SIGINT the group, wait, SIGKILL if it hangs; returns (code, killed)."""
        self.signal(signal.SIGINT)
        return self.wait_or_kill(timeout_s)

    def wait_or_kill(self, timeout_s):
        """Wait for the exit, SIGKILL if it does not come; returns (code, killed)."""
        code = self.wait(timeout_s)
        if code is None:
            self.signal(signal.SIGKILL)
            return self.process.wait(), True
        return code, False

    def kill_group(self):
        """Make sure nothing of the group is left (children of the node included)."""
        try:
            os.killpg(self.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass

    def tail(self, lines=8):
        self._log.flush()
        try:
            return self.log_path.read_text(errors='replace').splitlines()[-lines:]
        except OSError:
            return []

    def close(self):
        self._log.close()
