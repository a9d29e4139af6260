"""Percentiles of a window of durations without keeping or sorting the samples (no rclpy):
a fixed histogram of BIN_NS-wide bins. Adding a sample is one integer increment (the 1 kHz
paths add one or two per period); a report scans the bins once. Percentiles are the upper
edge of the bin that holds them: at most BIN_NS above the exact value (the maximum for
durations past the last bin); the maximum is exact.
"""
from bisect import bisect_left
from itertools import accumulate
import math

BIN_NS = 10_000             # 10 us
BINS = 5_000                # up to 50 ms; longer durations share the last bin (max stays exact)


class TimingHistogram:
    """Durations [ns] of one report window (durations < 0 count as 0). The bins are a
    Python list: one increment of it costs a tenth of a numpy element's."""

    __slots__ = ('counts', 'count', 'max_ns')

    def __init__(self):
        self.counts = [0] * BINS
        self.count = 0
        self.max_ns = None

    def add(self, duration_ns):
        self.counts[min(max(duration_ns, 0) // BIN_NS, BINS - 1)] += 1
        self.count += 1
        if self.max_ns is None or duration_ns > self.max_ns:
            self.max_ns = duration_ns

    def percentiles_ns(self, percents):
        """[ns] at each percent (0..100) of the window; empty window: []."""
        if not self.count:
            return []
        cumulative = list(accumulate(self.counts))
        ranks = [max(1, math.ceil(p / 100.0 * self.count)) for p in percents]
        bins = [bisect_left(cumulative, rank) for rank in ranks]
        return [min(int((b + 1) * BIN_NS), self.max_ns) if b < BINS - 1 else self.max_ns
                for b in bins]

    def reset(self):
        self.counts = [0] * BINS
        self.count = 0
        self.max_ns = None
