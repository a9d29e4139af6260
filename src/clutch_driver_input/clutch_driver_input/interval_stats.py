"""Achieved publish rate and jitter over a window of publish instants (steady clock [ns]),
at a constant cost per publish (clutch_common.timing_histogram)."""
from clutch_common.timing_histogram import TimingHistogram


class IntervalStats:
    """Records publish instants; ``summary()`` reports and starts a new window."""

    def __init__(self, period_ns):
        self.period_ns = period_ns
        self.total = 0
        self._intervals = TimingHistogram()
        self._jitter = TimingHistogram()
        self._first_ns = None           # first instant of the window
        self._last_ns = None

    def record(self, instant_ns):
        if self._last_ns is not None:
            interval = instant_ns - self._last_ns
            self._intervals.add(interval)
            self._jitter.add(abs(interval - self.period_ns))
        if self._first_ns is None:
            self._first_ns = instant_ns
        self._last_ns = instant_ns
        self.total += 1

    def summary(self):
        """dict: count, rate_hz and, with >= 2 instants, interval_{p50,p90,p99,max}_ms and
        jitter_{p99,max}_us (|interval - period|) of the window; clears the window but
        keeps its last instant so consecutive windows share no gap."""
        count = self._intervals.count
        result = {'count': count, 'rate_hz': float('nan')}
        if count:
            result['rate_hz'] = count / ((self._last_ns - self._first_ns) / 1e9)
            for p, value in zip((50, 90, 99), self._intervals.percentiles_ns([50, 90, 99])):
                result[f'interval_p{p}_ms'] = value / 1e6
            result['interval_max_ms'] = self._intervals.max_ns / 1e6
            result['jitter_p99_us'] = self._jitter.percentiles_ns([99])[0] / 1e3
            result['jitter_max_us'] = self._jitter.max_ns / 1e3
        self._intervals.reset()
        self._jitter.reset()
        self._first_ns = self._last_ns
        return result
