"""The heat input of the thermal network from a stream of clutch contacts that may be bad,
late or missing (no rclpy: the node's policy, testable alone).

The network consumes *cumulative* friction work. This tracker turns accepted contacts
(stamp [s], friction_work [J], friction_power [W]) into the work to feed at any time t:

* at the stamp of an accepted contact: exactly its friction_work (lockstep, exact energy);
* across a gap after the last accepted contact: its work plus its power held
  (zero-order hold of the heat rate, so temperatures never jump when input resumes),
  for at most ``timeout_s``; after that no more heat (the dynamics has stopped);
* the fed work never decreases: if the hold over-estimated the heat, later contacts are
  fed only once their work overtakes it (``heat_ahead_J``), so the total is exact in the end.
"""
import math


class HeatInputTracker:
    """Validates contacts and answers the cumulative work to feed the network."""

    def __init__(self, timeout_s):
        self.timeout_s = timeout_s
        self.stamp_s = None          # last accepted contact
        self.work_J = 0.0
        self.power_W = 0.0
        self.fed_work_J = 0.0

    def rejection(self, friction_work_J, friction_power_W, *speeds_rad_s):
        """Why the values of a contact cannot be used (None if they can)."""
        if not math.isfinite(friction_work_J):
            return f'friction_work is not finite ({friction_work_J!r} J)'
        if not math.isfinite(friction_power_W):
            return f'friction_power is not finite ({friction_power_W!r} W)'
        if friction_power_W < 0.0:
            return f'friction_power is negative ({friction_power_W!r} W); heat must be >= 0'
        if friction_work_J < self.work_J:
            return f'friction_work decreased from {self.work_J!r} J to {friction_work_J!r} J'
        if not all(math.isfinite(speed) for speed in speeds_rad_s):
            return f'a face speed is not finite ({speeds_rad_s!r} rad/s)'
        return None

    def accept(self, stamp_s, friction_work_J, friction_power_W):
        """Take a contact whose values passed ``rejection``."""
        self.stamp_s = stamp_s
        self.work_J = friction_work_J
        self.power_W = friction_power_W

    def restart(self, stamp_s, friction_work_J, friction_power_W):
        """First contact: the work done before it is not ours to heat with."""
        self.accept(stamp_s, friction_work_J, friction_power_W)
        self.fed_work_J = friction_work_J

    def work_at(self, t_s):
        """Cumulative work [J] to feed the network at t_s (>= every earlier answer)."""
        held_s = min(max(t_s - self.stamp_s, 0.0), self.timeout_s)
        self.fed_work_J = max(self.fed_work_J, self.work_J + self.power_W * held_s)
        return self.fed_work_J

    def timed_out(self, t_s):
        """True once t_s is more than the timeout after the last accepted contact."""
        return self.stamp_s is not None and t_s - self.stamp_s > self.timeout_s

    @property
    def heat_ahead_J(self):
        """Heat fed by the hold that no contact has confirmed yet [J]."""
        return self.fed_work_J - self.work_J
