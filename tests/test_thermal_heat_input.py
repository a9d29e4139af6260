"""HeatInputTracker: the node's policy for late, missing and bad contacts (pure)."""
import pytest

from clutch_thermal.heat_input import HeatInputTracker


def test_accepted_contacts_are_fed_exactly():
    tracker = HeatInputTracker(timeout_s=0.1)
    tracker.restart(0.0, 5.0, 100.0)
    tracker.accept(0.001, 5.1, 100.0)
    assert tracker.work_at(0.001) == 5.1 and tracker.heat_ahead_J == 0.0


def test_gap_holds_the_last_rate_until_the_timeout_then_zero_heat():
    tracker = HeatInputTracker(timeout_s=0.1)
    tracker.restart(0.0, 0.0, 100.0)
    assert tracker.work_at(0.05) == pytest.approx(5.0)
    assert tracker.work_at(0.5) == pytest.approx(10.0) and tracker.timed_out(0.5)
    assert not tracker.timed_out(0.05)


def test_over_estimated_hold_is_paid_back_by_later_contacts():
    tracker = HeatInputTracker(timeout_s=1.0)
    tracker.restart(0.0, 0.0, 100.0)
    assert tracker.work_at(0.01) == pytest.approx(1.0)
    tracker.accept(0.01, 0.4, 0.0)            # the real heat was less than held
    assert tracker.work_at(0.01) == pytest.approx(1.0) and tracker.heat_ahead_J == pytest.approx(0.6)
    tracker.accept(0.02, 1.5, 0.0)
    assert tracker.work_at(0.02) == 1.5 and tracker.heat_ahead_J == 0.0


@pytest.mark.parametrize('work, power, speeds, match', [
    (float('nan'), 1.0, (), 'friction_work is not finite'),
    (1.0, float('inf'), (), 'friction_power is not finite'),
    (1.0, -1.0, (), 'negative'),
    (0.5, 1.0, (), 'decreased'),
    (2.0, 1.0, (0.0, float('nan')), 'speed'),
])
def test_bad_values_are_named(work, power, speeds, match):
    tracker = HeatInputTracker(timeout_s=1.0)
    tracker.restart(0.0, 1.0, 0.0)
    assert match in tracker.rejection(work, power, *speeds)
    assert tracker.rejection(2.0, 1.0, 3.0, 4.0) is None
