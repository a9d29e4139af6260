"""Ctrl-C as a terminal and `ros2 launch` deliver it (16.4): SIGINT to the whole process group,
once or twice (launch adds its own SIGINT to each node), or SIGTERM, at moments spread over
the start-up (numba compile, discovery) and the run. Every executable exits 0 after
finishing what it was doing, with no traceback, no abort and no error line."""
import os
import random
import signal
import time

import pytest

pytestmark = pytest.mark.ros

#: (package, executable, ROS arguments, a line in its output once it is past start-up)
EXECUTABLES = [
    ('clutch_dynamics', 'dynamics_node', ['-p', 'controller_wait_s:=0.0', '-p', 'start_wait_s:=0.0'],
     't = 0'),
    ('clutch_dynamics', 'dynamics_node', ['-p', 'time_mode:=lockstep'], 'ready'),
    ('clutch_thermal', 'thermal_node', [], 'thermal network ready'),
    ('clutch_driver_input', 'profile_player', ["-p", "wait_for_subscriber:=''", '-p', 'on_end:=hold'],
     'playing from'),
    ('clutch_driver_input', 'profile_player', ['-p', 'time_mode:=lockstep'], 'playing'),
    ('clutch_bag', 'recorder', [], 'recording to'),
    ('clutch_bringup', 'composed_suite', ['-p', 'controller_wait_s:=0.0'], 'recording to'),
]
BAD_OUTPUT = ('Traceback', 'terminate called', 'Fatal Python error', 'Error occurred',
              'Exception in', 'KeyboardInterrupt')
#: signals sent to the group, and when [s after the start]: spread with a fixed seed so the
#: test is the same every run
RANDOM = random.Random(20261215)
SCHEDULES = [('SIGINT',), ('SIGINT', 'SIGINT'), ('SIGTERM',), ('SIGINT', 'SIGTERM', 'SIGINT')]


def catches_signals(pid):
    """True once the process has handlers of its own for SIGINT and SIGTERM (the earliest
    moment a program can answer them: Python's start-up is before it)."""
    try:
        for line in open(f'/proc/{pid}/status'):
            if line.startswith('SigCgt:'):
                caught = int(line.split()[1], 16)
                return all(caught & (1 << (s - 1)) for s in (signal.SIGINT, signal.SIGTERM))
    except OSError:
        pass
    return False


def wait_for_line(processes, proc, text, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        if text in processes.output(proc):
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize('package, name, arguments, started', EXECUTABLES,
                         ids=[f'{e[1]}-{i}' for i, e in enumerate(EXECUTABLES)])
@pytest.mark.parametrize('schedule', SCHEDULES, ids=['-'.join(s) for s in SCHEDULES])
def test_signals_to_the_process_group_end_the_node_cleanly(processes, tmp_path, package, name,
                                                             arguments, started, schedule):
    args = ['--ros-args', *arguments]
    if name in ('recorder', 'composed_suite'):        # -p reaches every node of the process
        args += ['-p', f'output:={tmp_path / "bag"}']
    proc = processes.start(package, name, *args)
    early = RANDOM.random() < 0.5            # during start-up, or once running
    if not early:
        assert wait_for_line(processes, proc, started), processes.output(proc)
        time.sleep(RANDOM.uniform(0.0, 0.8))
    else:                                     # within the seconds of imports and start-up
        deadline = time.monotonic() + 10.0
        while not catches_signals(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.002)
        time.sleep(RANDOM.uniform(0.0, 1.5))
    for signal_name in schedule:
        if proc.poll() is None:
            os.killpg(proc.pid, getattr(signal, signal_name))
        time.sleep(RANDOM.uniform(0.0, 0.05))
    assert proc.wait(30) == 0, processes.output(proc)
    output = processes.output(proc)
    assert not [bad for bad in BAD_OUTPUT if bad in output], output
    if name in ('recorder', 'composed_suite') and (tmp_path / 'bag').exists():
        assert (tmp_path / 'bag' / 'metadata.yaml').is_file(), 'the bag was finalized'


HANGING_TEARDOWN = '''
import sys, time
import rclpy
rclpy.try_shutdown = lambda *args, **kwargs: time.sleep(120)   # a peer that never lets go
from clutch_bag.recorder import main
sys.exit(main(['recorder', '--ros-args', '-p', f'output:={sys.argv[1]}']))
'''


def test_a_middleware_teardown_that_hangs_does_not_keep_a_finished_node_alive(processes, tmp_path):
    """Issue 24: once a recorder had not ended 30 s after Ctrl-C (its bag was finalized, the
    middleware's teardown waited on a peer). After the nodes finished, tearing rclpy down
    may take EXIT_GRACE_S; then the process exits with its code and says so."""
    import sys
    from clutch_common.node_main import EXIT_GRACE_S
    bag = tmp_path / 'bag'
    proc = processes.spawn('recorder', [sys.executable, '-c', HANGING_TEARDOWN, str(bag)])
    processes.wait_for_output(proc, 'recording to')
    code = processes.interrupt(proc, timeout=EXIT_GRACE_S + 30.0)   # far below the 120 s hang
    output = processes.output(proc)
    assert code == 0, output
    assert f'did not shut down within {EXIT_GRACE_S:g} s after the nodes finished' in output
    assert (bag / 'metadata.yaml').is_file(), output          # finalized before the exit
