"""composed_suite, the suite in one process, when something goes wrong: a node that fails
ends the process with exit 1 and its name while the recorder still finalizes the bag, and
a process killed with SIGKILL leaves a bag that `inspect recover` reads."""
import math
import os
import signal
import subprocess
import time

import pytest
from clutch_bag.bag_reader import BagReader, MessageDecoder
from clutch_common.stamps import join_ns

from harness import executable

pytestmark = pytest.mark.ros


def inspect(*args):
    return subprocess.run([str(executable('clutch_bag', 'inspect')), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def composed(processes, bag, *parameters):
    args = ['--ros-args', '-p', f'output:={bag}', '-p', 'wait_for_subscribers:=recorder,thermal_node']
    for parameter in parameters:
        args += ['-p', parameter]
    return processes.start('clutch_bringup', 'composed_suite', *args)


def contacts(bag):
    decoder = MessageDecoder()
    return [decoder.decode(m) for m in BagReader(bag, progress=False).messages({'/clutch_contact'})]


def test_a_failing_node_ends_the_process_naming_it_and_the_bag_is_finalized(processes, tmp_path):
    bag = tmp_path / 'bag'
    # a 1 ms inner step makes the dop853 integration diverge within a few periods
    proc = composed(processes, bag, 'time_mode:=lockstep', 'step_s:=0.001')
    assert proc.wait(120) == 1, processes.output(proc)
    output = processes.output(proc)
    assert '[dynamics_node]' in output and 'divergence' in output, output
    assert 'Traceback' not in output
    assert (bag / 'metadata.yaml').is_file(), 'the recorder finalized the bag'
    recorded = contacts(bag)
    assert recorded and all(math.isfinite(c.friction_torque) and math.isfinite(c.disc_speed)
                            for c in recorded), 'what was published before the divergence, no NaN'


def test_a_killed_process_leaves_a_recoverable_bag(processes, tmp_path):
    bag = tmp_path / 'bag'
    # the player holds its last value after the 1 s profile (as run_suite's): the run lasts
    proc = composed(processes, bag, 'duration_s:=30.0', 'on_end:=hold')
    deadline = time.monotonic() + 60.0
    while 't = 0' not in processes.output(proc) and time.monotonic() < deadline:
        assert proc.poll() is None, processes.output(proc)
        time.sleep(0.05)
    time.sleep(1.5)                       # a second and a half of the run in the bag
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (bag / 'metadata.yaml').exists()
    recovered = tmp_path / 'recovered'
    done = inspect('recover', '--no-progress', bag, '-o', recovered)
    assert done.returncode == 0, done.stderr
    recorded = contacts(recovered)
    # the bag is written every few milliseconds and flushed periodically: most of the run is there
    assert len(recorded) > 500, len(recorded)
    stamps = [join_ns(c.header.stamp.sec, c.header.stamp.nanosec) for c in recorded]
    assert stamps == sorted(stamps)
