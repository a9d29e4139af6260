"""Restarts never leave a node deaf and are always followed: a short loop of the restart
benchmark (benchmarks/bench_restart.py: kill -9 and an immediate restart of the thermal and
the dynamics node in turn, two CPU-bound processes beside them, real processes over DDS), in
both time modes. Every restart must be heard and followed; the bound here is the
benchmark's give-up time less a margin, not its 5 s target (a start-up beside the CPU hogs
and a shared CI machine can take longer: the latency is measured by the benchmark, this
test guards against a node that never hears or is never heard). Over the default
shared-memory transport a restarted node is sometimes deaf (README Reliability: not yet
solved), so the test is an expected failure that may pass, until it is solved."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / 'benchmarks' / 'bench_restart.py'
BOUND_S = 20.0


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason='a node restarted over shared memory is sometimes deaf '
                                        '(README Reliability: not yet solved)')
@pytest.mark.parametrize('time_mode, cycles', [('realtime', 3), ('lockstep', 2)])
def test_every_restart_of_each_node_is_heard_and_followed(tmp_path, time_mode, cycles):
    command = [sys.executable, str(BENCH), '--cycles', str(cycles), '--time-mode', time_mode,
               '--hogs', '2', '--target-s', str(BOUND_S), '--give-up-s', '30', '--settle-s', '0.5',
               '--log-dir', str(tmp_path)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=280,
                            env=dict(os.environ), start_new_session=True)
    report = result.stdout + result.stderr
    assert result.returncode == 0, report
    for node in ('thermal', 'dynamics'):
        match = re.search(rf'^{node} restarts: (\d+) of (\d+) heard and followed', report, re.M)
        assert match, report
        assert match.group(1) == match.group(2) == str(cycles), report
