"""Playhead (profile time of a stamp, start/pause/resume/stop) and IntervalStats, no ROS."""
import pytest

from clutch_driver_input.interval_stats import IntervalStats
from clutch_driver_input.playhead import Playhead, PlayerState


def test_playhead_maps_stamps_to_profile_time_through_pause_and_resume():
    playhead = Playhead()
    with pytest.raises(RuntimeError):
        playhead.profile_time_s(0)
    assert playhead.start() == (True, 'playing from profile time 0 s at the next period')
    assert playhead.profile_time_s(5_000_000_000) == 0.0          # the first stamp is the origin
    assert playhead.profile_time_s(5_250_000_000) == 0.25
    assert playhead.pause(5_500_000_000)[0] and playhead.state is PlayerState.PAUSED
    assert playhead.profile_time_s(9_000_000_000) == 0.5          # frozen
    assert playhead.resume(7_500_000_000)[0]
    assert playhead.profile_time_s(7_600_000_000) == pytest.approx(0.6)
    assert playhead.resume(1)[0] is False and playhead.start()[0] is False
    assert playhead.stop() == (True, 'stopped') and playhead.stop()[0] is False
    playhead.start()
    assert playhead.profile_time_s(8_000_000_000) == 0.0          # a restart plays from 0


def test_interval_stats_reports_rate_and_jitter_per_window():
    stats = IntervalStats(period_ns=1_000_000)
    for instant_ns in (0, 1_000_000, 2_000_000, 3_500_000, 4_500_000):
        stats.record(instant_ns)
    summary = stats.summary()
    assert summary['count'] == 4 and summary['rate_hz'] == pytest.approx(4 / 4.5e-3)
    assert summary['interval_max_ms'] == 1.5 and summary['jitter_max_us'] == 500.0
    stats.record(5_500_000)
    assert stats.summary()['count'] == 1 and stats.total == 6     # the next window continues from 4.5 ms
