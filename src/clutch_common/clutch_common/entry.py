"""What an executable of the suite runs first: Ctrl-C and SIGTERM are caught from the
first line of the project's code on, before the second or more of imports (rclpy, numpy,
numba) in which Python would otherwise die of a KeyboardInterrupt traceback. Light on
purpose: it imports nothing heavy.

    def dynamics_node():                       # a package's executables module
        return run('clutch_dynamics.dynamics_node:main')
"""
import importlib
import signal


class StopRequest:
    """The signal handler: records the first signal, counts the rest, raises nothing."""

    def __init__(self):
        self.reason = None
        self.count = 0

    def __call__(self, signum, frame):
        self.count += 1
        if self.reason is None:
            self.reason = signal.Signals(signum).name

    def install(self):
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self)
        return self


_stop = None


def stop_request():
    """The process's StopRequest (installed on first use)."""
    global _stop
    if _stop is None:
        _stop = StopRequest().install()
    return _stop


def run(target):
    """Catch the signals, import 'package.module:function' and call it; a signal that came
    during the imports ends the process with exit 0 before anything starts."""
    stop = stop_request()
    module_name, _, function = target.partition(':')
    try:
        main = getattr(importlib.import_module(module_name), function)
        return 0 if stop.reason is not None else main()
    finally:
        # the process is ending: a signal now must not kill the interpreter's clean-up
        # (Python puts SIG_DFL back for handlers of its own when it finalizes, not SIG_IGN)
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, signal.SIG_IGN)
