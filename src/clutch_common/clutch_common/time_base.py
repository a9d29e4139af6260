"""The time base of a run, written once: its time modes and its period.

Every node (dynamics, thermal, both players), the scenario and the offline run take their
period from `Period` (a whole number of nanoseconds > 0, from a rate or from a period in
seconds, validated the same way everywhere) and their time mode from `TIME_MODES`.
(No rclpy here: pure arithmetic, also used by the pure models.)
"""
from dataclasses import dataclass

from clutch_common.stamps import NS_PER_S, period_ns_of

#: the time bases of the suite: 'realtime' (the wall clock; every node's default) or
#: 'lockstep' (simulated time on /clock, deterministic)
TIME_MODES = ('realtime', 'lockstep')
#: the thermal coupling period of the dynamics node, the scenario and the offline run by
#: default [s]: the lining temperature is held over blocks this long (10 periods at 1 kHz)
THERMAL_COUPLING_PERIOD_S = 0.01


@dataclass(frozen=True)
class Period:
    """One period of the time grid, in whole nanoseconds (t_k = origin + k * ns).

    >>> Period.from_rate(1000.0).ns, Period.from_seconds(0.001).hz
    (1000000, 1000.0)
    """

    ns: int

    def __post_init__(self):
        if isinstance(self.ns, bool) or not isinstance(self.ns, int) or self.ns < 1:
            raise ValueError(f'a period must be a whole number of nanoseconds > 0, got {self.ns!r}')

    @classmethod
    def from_rate(cls, rate_hz):
        """The period of rate_hz [Hz]; ValueError unless it is a whole number of ns."""
        return cls(period_ns_of(rate_hz))

    @classmethod
    def from_seconds(cls, period_s):
        """The period of period_s [s]; ValueError unless it is a whole number of ns > 0."""
        if not (period_s > 0.0):
            raise ValueError(f'a period must be > 0 s, got {period_s!r}')
        ns = round(period_s * NS_PER_S)
        if ns < 1 or abs(ns - period_s * NS_PER_S) > 1e-3:
            raise ValueError(f'{period_s!r} s is no whole number of nanoseconds')
        return cls(ns)

    @property
    def s(self):
        """The period [s] (for parameters and logs; arithmetic stays in ns)."""
        return self.ns / NS_PER_S

    @property
    def hz(self):
        """The rate [Hz]."""
        return NS_PER_S / self.ns

    def periods_in(self, duration_s):
        """Periods needed to cover duration_s [s] (rounded up; a duration >= 0)."""
        return -(-round(duration_s * NS_PER_S) // self.ns)

    def whole_periods(self, block_s):
        """block_s [s] in periods (0: one period); ValueError unless a whole number >= 1."""
        if block_s == 0:
            return 1
        periods = round(block_s * NS_PER_S / self.ns)
        if periods < 1 or abs(periods * self.ns - block_s * NS_PER_S) > 1.0:
            raise ValueError(f'{block_s!r} s is not a whole number of periods ({self.s!r} s)')
        return periods
