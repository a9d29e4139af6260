"""The spin loop's wake-ups (clutch_common.node_main._spin) on a simulated clock: one
wake-up per deadline, housekeeping in the slack after a deadline's work, and never a loop
of zero-timeout waits (no DDS here: a fake executor whose spin_once lets the clock run)."""
import gc
from types import SimpleNamespace

import pytest

from clutch_common import node_main
from clutch_common.local_delivery import LocalDelivery

PERIOD_NS = 1_000_000
PERIODS = 40
SPIN_NS = 15_000      # what a spin_once costs


class Clock:
    def __init__(self):
        self.ns = 10 * node_main.NS_PER_S

    def __call__(self):
        return self.ns


class FakeExecutor:
    """spin_once: nothing comes over DDS, the clock runs to the timeout (a call with no
    timeout takes SPIN_NS)."""

    def __init__(self, clock):
        self.clock = clock
        self.timeouts = []

    def spin_once(self, timeout_sec):
        self.timeouts.append(timeout_sec)
        self.clock.ns += max(SPIN_NS, round(timeout_sec * node_main.NS_PER_S))


class PeriodicNode:
    """A deadline every PERIOD_NS whose work takes work_ns; done after PERIODS periods."""

    def __init__(self, clock, work_ns):
        self.clock, self.work_ns = clock, work_ns
        self.next_ns = clock() + PERIOD_NS
        self.periods = 0
        self.done = False
        self.housekeeping = []
        self.local_delivery = LocalDelivery(lambda *_: True)

    def deadline_ns(self):
        return self.next_ns

    def deadline_callback(self, now_ns):
        self.clock.ns += self.work_ns
        self.next_ns += PERIOD_NS
        self.periods += 1
        self.done = self.periods >= PERIODS


@pytest.fixture
def clock(monkeypatch):
    clock = Clock()
    monkeypatch.setattr(node_main.time, 'monotonic_ns', clock)
    yield clock
    gc.enable()          # node_main's garbage collection as housekeeping switched it off


def spin(clock, work_ns, task_offset_ns):
    """Run the loop over PERIODS periods with a 5 ms task first due task_offset_ns after
    the first deadline; (executor, task runs)."""
    node = PeriodicNode(clock, work_ns)
    runs = []
    node.housekeeping.append(node_main.Housekeeping(
        5 * PERIOD_NS, lambda: runs.append(clock()), node.next_ns + task_offset_ns))
    executor = FakeExecutor(clock)
    node_main._spin(executor, [node], SimpleNamespace(reason=None))
    assert node.periods == PERIODS
    return executor, runs


def test_a_task_that_misses_the_slack_waits_for_the_deadline_not_in_zero_timeouts(clock):
    # the task falls due during a long period's work: when the work is done the next
    # deadline is too close for it, so it has to wait for that deadline
    executor, runs = spin(clock, work_ns=700_000, task_offset_ns=100_000)
    assert 0.0 not in executor.timeouts, 'a wait of no time while nothing was queued'
    assert len(executor.timeouts) <= PERIODS + 1      # one before the first deadline
    assert len(runs) >= PERIODS // 5 - 1


def test_a_task_due_between_deadlines_runs_in_the_next_deadline_s_wake_up(clock):
    executor, runs = spin(clock, work_ns=100_000, task_offset_ns=500_000)
    assert len(executor.timeouts) <= PERIODS + 1, 'a wake-up of the task\'s own'
    assert len(runs) >= PERIODS // 5 - 1
    assert all(run % PERIOD_NS == (100_000 + 10 * node_main.NS_PER_S) % PERIOD_NS for run in runs), \
        'the task runs right after a deadline\'s work'
