"""One node of the suite as an operating-system process: the installed executable
(clutch_common.child_process: found as `ros2 run` finds it, in a process group of its own,
SIGTERM when the runner dies) with a generated params file, its output in a log file.
No rclpy here.
"""
import signal
import subprocess
from pathlib import Path

from clutch_common.child_process import (executable_path, signal_group, start_in_group,
                                         stop_group, wait_or_kill)


class NodeProcess:
    """A started node: its name, process (own process group) and log file."""

    def __init__(self, name, package, executable, params_file, log_dir, extra_args=(),
                 ros_args=()):
        self.name = name
        self.log_path = Path(log_dir) / f'{name}.log'
        command = [executable_path(package, executable), *extra_args,
                   '--ros-args', '--params-file', params_file, *ros_args]
        self._log = open(self.log_path, 'w')
        self.process = start_in_group(command, self._log)
        self.pid = self.process.pid

    def poll(self):
        return self.process.poll()

    @property
    def running(self):
        return self.process.poll() is None

    def signal(self, signum):
        """Send signum to the node's whole process group (if it still runs)."""
        if self.running:
            signal_group(self.process, signum)

    def wait(self, timeout_s):
        """Wait for the exit; returns the code, or None on timeout."""
        try:
            return self.process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, timeout_s):
        """SIGINT the group, wait, SIGKILL if it hangs; returns (code, killed)."""
        return stop_group(self.process, timeout_s)

    def wait_or_kill(self, timeout_s):
        """Wait for the exit, SIGKILL if it does not come; returns (code, killed)."""
        return wait_or_kill(self.process, timeout_s)

    def kill_group(self):
        """Make sure nothing of the group is left (children of the node included)."""
        signal_group(self.process, signal.SIGKILL)

    def tail(self, lines=8):
        self._log.flush()
        try:
            return self.log_path.read_text(errors='replace').splitlines()[-lines:]
        except OSError:
            return []

    def close(self):
        self._log.close()
