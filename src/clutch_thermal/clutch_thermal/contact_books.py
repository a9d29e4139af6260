"""The thermal node's books of the clutch contacts it is given (no rclpy): which contacts
can be used, where the node's time starts, and that every joule of friction work reaches
the thermal network exactly once, whatever the order in which the nodes started.

The network consumes the *cumulative* friction work of the dynamics (ClutchContact.
friction_work): the heat of a step is its increase since the last accepted contact, so a
contact that is lost, late or rejected costs no energy, the next good one books it. The
first contact heard fixes the node's time origin (its stamp is t = 0 of the network).
If it already carries friction work (the thermal node started after the dynamics), that
work was done before the network existed: it is booked as heat in the first step after it
(``booked_late_J``), and the node says so, instead of being dropped.
"""
import math


class ContactBooks:
    """Validation and energy books of the contact stream."""

    def __init__(self):
        self.origin_ns = None        # stamp of the first contact [ns]
        self.last_stamp_ns = None    # newest stamp answered [ns]
        self.work_J = 0.0            # cumulative friction work of the newest accepted contact
        self.speeds_rad_s = (0.0, 0.0)   # (flywheel, disc) of the newest accepted contact
        self.booked_late_J = 0.0     # work the first contact already carried

    @property
    def started(self):
        return self.origin_ns is not None

    def rejection(self, friction_work_J, friction_power_W, flywheel_speed_rad_s, disc_speed_rad_s):
        """Why the values of a contact cannot be used ('' if they can)."""
        if not math.isfinite(friction_work_J):
            return f'friction_work is not finite ({friction_work_J!r} J)'
        if not math.isfinite(friction_power_W):
            return f'friction_power is not finite ({friction_power_W!r} W)'
        if friction_power_W < 0.0:
            return f'friction_power is negative ({friction_power_W!r} W); heat must be >= 0'
        if friction_work_J < self.work_J:
            return f'friction_work decreased from {self.work_J!r} J to {friction_work_J!r} J'
        if not (math.isfinite(flywheel_speed_rad_s) and math.isfinite(disc_speed_rad_s)):
            return (f'a face speed is not finite ({flywheel_speed_rad_s!r}, '
                    f'{disc_speed_rad_s!r} rad/s)')
        return ''

    def start(self, stamp_ns, friction_work_J):
        """The first contact (its values usable, or friction_work_J = 0 if not)."""
        self.origin_ns = self.last_stamp_ns = stamp_ns
        self.work_J = self.booked_late_J = friction_work_J

    def accept(self, friction_work_J, flywheel_speed_rad_s, disc_speed_rad_s):
        """A contact whose values passed rejection()."""
        self.work_J = friction_work_J
        self.speeds_rad_s = (flywheel_speed_rad_s, disc_speed_rad_s)

    def time_s(self, stamp_ns):
        """Network time [s] of a stamp (0 at the first contact)."""
        return (stamp_ns - self.origin_ns) / 1e9
