"""Percentiles of a window of durations, read off a fixed histogram of BIN_NS-wide bins (no
rclpy). Adding a sample is one list append (a C call, no Python frame: the 1 kHz paths add
two to four per period); a report sorts the window's samples once (a thousand at 1 kHz
and a report a second) and bins them. Percentiles are the upper edge of the bin that holds
them: at most BIN_NS above the exact value (the maximum for durations past the last bin);
the maximum is exact.
"""
import math

BIN_NS = 10_000             # 10 us
BINS = 5_000                # up to 50 ms; longer durations share the last bin (max stays exact)


class TimingHistogram:
    """Durations [ns] (integers) of one report window (durations < 0 count as 0); the
    window's samples are kept until reset()."""

    __slots__ = ('_samples', 'add')

    def __init__(self):
        self._samples = []
        #: add(duration_ns): the sample into the window
        self.add = self._samples.append

    @property
    def count(self):
        return len(self._samples)

    @property
    def max_ns(self):
        return max(self._samples) if self._samples else None

    def percentiles_ns(self, percents):
        """[ns] at each percent (0..100) of the window; empty window: []."""
        if not self._samples:
            return []
        ordered = sorted(self._samples)
        max_ns = ordered[-1]
        edges = []
        for percent in percents:
            rank = max(1, math.ceil(percent / 100.0 * len(ordered)))
            b = min(max(ordered[rank - 1], 0) // BIN_NS, BINS - 1)
            edges.append(min(int((b + 1) * BIN_NS), max_ns) if b < BINS - 1 else max_ns)
        return edges

    def reset(self):
        self._samples.clear()
