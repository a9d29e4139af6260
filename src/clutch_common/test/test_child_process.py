"""clutch_common.child_process: a child in a process group of its own, stopped with SIGINT
and, when it ignores that, with SIGKILL; the exit described as a user reads it."""
import signal
import sys
import time

import pytest

from clutch_common.child_process import (ExecutableNotFound, executable_path, exit_description,
                                         start_in_group, stop_group)

#: a child that starts a grandchild in its group, says so, and then ignores SIGINT or ends on
#: it - both set, not inherited: a process started in the background of a non-interactive
#: shell inherits SIGINT ignored (`make test &`: the stop case failed so), which the suite's
#: executables override (clutch_common.entry sets their handlers) and a plain script does not
CHILD = '''
import signal, subprocess, sys, time
signal.signal(signal.SIGINT, signal.SIG_DFL)        # what the grandchild inherits
grandchild = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'])
ending = signal.SIG_IGN if sys.argv[1] == 'ignore' else signal.default_int_handler
signal.signal(signal.SIGINT, ending)
print(grandchild.pid, flush=True)
time.sleep(60)
'''


def started(tmp_path, mode):
    """The child and its grandchild's pid, once the child has printed it."""
    with open(tmp_path / f'{mode}.log', 'w') as log:      # the child has its own copy
        proc = start_in_group([sys.executable, '-c', CHILD, mode], log)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and not (tmp_path / f'{mode}.log').read_text().strip():
        time.sleep(0.05)
    return proc, int((tmp_path / f'{mode}.log').read_text().split()[0])


def gone(pid):
    try:
        with open(f'/proc/{pid}/stat') as stat:
            return stat.read().split()[2] == 'Z'      # a zombie waiting for its reaper
    except FileNotFoundError:
        return True


@pytest.mark.parametrize('mode, killed', [('stop', False), ('ignore', True)])
def test_stop_group_ends_the_whole_group_and_says_whether_it_had_to_kill(tmp_path, mode, killed):
    proc, grandchild = started(tmp_path, mode)
    code, was_killed = stop_group(proc, 2.0)
    assert was_killed is killed
    # Python ends on an unhandled SIGINT by the signal itself
    assert exit_description(code) == ('killed by SIGKILL' if killed else 'killed by SIGINT')
    for _ in range(100):                      # the grandchild got the group's signal too
        if gone(grandchild):
            break
        time.sleep(0.05)
    assert gone(grandchild)
    assert stop_group(proc, 1.0) == (code, False), 'a reaped child is not signalled again'


def test_a_missing_executable_is_a_message_not_a_traceback():
    with pytest.raises(ExecutableNotFound, match='package no_such_package is not installed'):
        executable_path('no_such_package', 'node')
    with pytest.raises(ExecutableNotFound, match='clutch_common has no executable no_such_node'):
        executable_path('clutch_common', 'no_such_node')
    assert exit_description(-signal.SIGTERM) == 'killed by SIGTERM'
