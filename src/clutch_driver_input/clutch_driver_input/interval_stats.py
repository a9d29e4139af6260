"""Achieved publish rate and jitter over a window of publish instants (steady clock [ns])."""
import numpy as np


class IntervalStats:
    """Collects publish instants; ``summary()`` reports and starts a new window."""

    def __init__(self, period_ns):
        self.period_ns = period_ns
        self.total = 0
        self._instants_ns = []

    def record(self, instant_ns):
        self._instants_ns.append(instant_ns)
        self.total += 1

    def summary(self):
        """dict: count, rate_hz and, with >= 2 instants, interval_{p50,p90,p99,max}_ms and
        jitter_{p99,max}_us (|interval - period|) of the window; clears the window but
        keeps its last instant so consecutive windows share no gap."""
        instants = np.array(self._instants_ns, dtype=np.int64)
        self._instants_ns = self._instants_ns[-1:]
        result = {'count': max(instants.size - 1, 0), 'rate_hz': float('nan')}
        if instants.size < 2:
            return result
        intervals_ns = np.diff(instants)
        result['rate_hz'] = intervals_ns.size / (intervals_ns.sum() / 1e9)
        for p in (50, 90, 99):
            result[f'interval_p{p}_ms'] = float(np.percentile(intervals_ns, p)) / 1e6
        result['interval_max_ms'] = float(intervals_ns.max()) / 1e6
        jitter_ns = np.abs(intervals_ns - self.period_ns)
        result['jitter_p99_us'] = float(np.percentile(jitter_ns, 99)) / 1e3
        result['jitter_max_us'] = float(jitter_ns.max()) / 1e3
        return result
