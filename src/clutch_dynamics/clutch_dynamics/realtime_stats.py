"""Timing statistics of the realtime stepping loop (no rclpy): lateness of each published
period against its wall-clock due time, and jitter of the ticks, per report window
(clutch_common.timing_histogram: constant cost per period, cheap reports)."""
from clutch_common.timing_histogram import TimingHistogram

NS_PER_MS = 1e6


class PeriodTiming:
    """Counts late periods and overruns; `window()` reports lateness and jitter and resets."""

    def __init__(self, period_ns):
        self.period_ns = period_ns
        self.periods = 0          # published periods since the start
        self.late_periods = 0     # published more than one period after their due time
        self.overruns = 0         # ticks that found more than one period due
        self.max_lag_periods = 0  # largest backlog seen at a tick
        self._lateness = TimingHistogram()
        self._jitter = TimingHistogram()
        self._last_tick_ns = None

    def tick(self, now_ns, due_periods):
        """A timer tick at wall time now_ns [ns] that found due_periods periods to compute."""
        if self._last_tick_ns is not None:
            self._jitter.add(abs(now_ns - self._last_tick_ns - self.period_ns))
        self._last_tick_ns = now_ns
        if due_periods > 1:
            self.overruns += 1
        self.max_lag_periods = max(self.max_lag_periods, due_periods)

    def published(self, lateness_ns):
        """A period's sample published lateness_ns after its due time."""
        self.periods += 1
        self._lateness.add(lateness_ns)
        if lateness_ns > self.period_ns:
            self.late_periods += 1

    def window(self):
        """Figures of the window since the last call [ms]; empty dict when nothing happened."""
        figures = {}
        if self._lateness.count:
            p50, p99 = self._lateness.percentiles_ns([50, 99])
            figures.update({'lateness p50 [ms]': p50 / NS_PER_MS, 'lateness p99 [ms]': p99 / NS_PER_MS,
                            'lateness max [ms]': self._lateness.max_ns / NS_PER_MS})
        if self._jitter.count:
            figures['tick jitter p99 [ms]'] = self._jitter.percentiles_ns([99])[0] / NS_PER_MS
        self._lateness.reset()
        self._jitter.reset()
        return figures
