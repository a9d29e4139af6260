"""Time on the wire: every stamp of the suite is an integer of nanoseconds.

Simulated time and stamps are never floats on the way between nodes: a period k starts at
``t_k = origin_ns + k * period_ns``; builtin_interfaces/Time carries it split in seconds
and nanoseconds. (No rclpy here: pure arithmetic, also used by the pure models.)
"""
NS_PER_S = 1_000_000_000


def split_ns(stamp_ns):
    """(sec, nanosec) of a stamp [ns] (builtin_interfaces/Time fields)."""
    return divmod(int(stamp_ns), NS_PER_S)


def join_ns(sec, nanosec):
    """Stamp [ns] of builtin_interfaces/Time fields."""
    return sec * NS_PER_S + nanosec


def period_ns_of(rate_hz):
    """Whole nanoseconds of one period at rate_hz [Hz]; ValueError when there is none."""
    if not (rate_hz > 0.0):
        raise ValueError(f'a rate must be > 0 Hz, got {rate_hz!r}')
    period_ns = round(NS_PER_S / rate_hz)
    if period_ns < 1 or abs(period_ns * rate_hz - NS_PER_S) > 1e-3:
        raise ValueError(f'{rate_hz!r} Hz gives no whole number of nanoseconds per period')
    return period_ns


def seconds(stamp_ns):
    """A stamp [ns] in seconds, for messages and logs only (never for arithmetic)."""
    return stamp_ns / NS_PER_S
