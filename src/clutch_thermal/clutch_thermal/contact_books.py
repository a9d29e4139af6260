"""The thermal node's books of the clutch contacts it is given (no rclpy): which contacts
can be used, where the node's time starts, and that every joule of friction work reaches
the thermal network exactly once, whatever the order in which the nodes started and
however often the dynamics restarts.

The network consumes the *cumulative* friction work of the dynamics (ClutchContact.
friction_work): the heat of a step is its increase since the last accepted contact, so a
contact that is lost, late or rejected costs no energy, the next good one books it. The
first contact heard fixes the node's time origin (its stamp is t = 0 of the network).
If it already carries friction work (the thermal node started after the dynamics), that
work was done before the network existed: it is booked as heat in the first step after it
(``booked_late_J``), and the node says so, instead of being dropped.

Sessions. A session of the dynamics is a stream of contacts stamped later and later whose
friction work never decreases. A restarted dynamics node starts a new one: its friction
work starts again from 0 and, in lockstep, its simulated time too. A contact that does not
continue the session (stamped before the last one, or with less friction work than the
last) is answered with the temperatures held and kept as the possible start of a new
session (the candidate). When the next contact continues the candidate, the books follow
the new session: the work of the sessions before stays booked (``offset_J``: the network's
cumulative work goes on from it, so the clutch keeps its heat and nothing is booked
twice), the new session's work is booked on top from 0 J, and when its stamps went back,
network time goes on from where it was (the origin moves: the simulated time of a restart
is no time in which the clutch cooled). When the next contact continues the old session
instead, the candidate was a stray: rejected, its work never booked.
"""
import math
from typing import NamedTuple

HELD, ADVANCE, DROPPED = 'held', 'advance', 'dropped'


class Booking(NamedTuple):
    """What to do with one contact."""

    answer: str                # ADVANCE: the network to time_s with work_J; HELD: the
    #                            temperatures as they are; DROPPED: no answer (a duplicate)
    time_s: float = 0.0        # network time of the contact [s] (ADVANCE)
    work_J: float = 0.0        # the network's cumulative friction work input [J] (ADVANCE)
    rejected: tuple = ()       # ((stamp [ns], problem), ...) rejected at this contact
    missed: int = 0            # periods between the last contact and this one
    new_session: str = ''      # how a new session began, when this contact confirmed one
    first: bool = False        # the first contact (the time origin)


class Candidate(NamedTuple):
    """A contact that did not continue the session: perhaps the first of a new one."""

    stamp_ns: int
    friction_work_J: float
    went_back: bool           # stamped before the newest stamp of the session
    why: str                  # how it broke the session


class ContactBooks:
    """Validation and energy books of the contact stream (module doc)."""

    def __init__(self, period_ns):
        self.period_ns = period_ns
        self.origin_ns = None        # stamp of network time 0 [ns]
        self.last_stamp_ns = None    # newest stamp answered in the session [ns]
        self.work_J = 0.0            # the session's friction work, newest accepted [J]
        self.offset_J = 0.0          # friction work of the sessions before this one [J]
        self.speeds_rad_s = (0.0, 0.0)   # (flywheel, disc) of the newest accepted contact
        self.booked_late_J = 0.0     # work the first contact already carried
        self.sessions = 0            # sessions of the dynamics followed (1 from the first contact)
        self.candidate = None        # Candidate, or None
        self.last_new_session = ''   # how the newest session began

    @property
    def started(self):
        return self.origin_ns is not None

    @property
    def network_work_J(self):
        """Cumulative friction work of every session booked [J]: the network's input."""
        return self.offset_J + self.work_J

    def time_s(self, stamp_ns):
        """Network time [s] of a stamp (0 at the first contact)."""
        return (stamp_ns - self.origin_ns) / 1e9

    @staticmethod
    def rejection(friction_work_J, friction_power_W, flywheel_speed_rad_s, disc_speed_rad_s):
        """Why the values of a contact cannot be used ('' if they can)."""
        if not math.isfinite(friction_work_J):
            return f'friction_work is not finite ({friction_work_J!r} J)'
        if friction_work_J < 0.0:
            return f'friction_work is negative ({friction_work_J!r} J); it is cumulative from 0'
        if not math.isfinite(friction_power_W):
            return f'friction_power is not finite ({friction_power_W!r} W)'
        if friction_power_W < 0.0:
            return f'friction_power is negative ({friction_power_W!r} W); heat must be >= 0'
        if not (math.isfinite(flywheel_speed_rad_s) and math.isfinite(disc_speed_rad_s)):
            return (f'a face speed is not finite ({flywheel_speed_rad_s!r}, '
                    f'{disc_speed_rad_s!r} rad/s)')
        return ''

    def offer(self, stamp_ns, friction_work_J, friction_power_W, flywheel_speed_rad_s,
              disc_speed_rad_s):
        """Book one contact; its Booking."""
        problem = self.rejection(friction_work_J, friction_power_W, flywheel_speed_rad_s,
                                 disc_speed_rad_s)
        rejected = ((stamp_ns, problem),) if problem else ()
        if not self.started:
            self.origin_ns = self.last_stamp_ns = stamp_ns
            self.sessions = 1
            if not problem:
                self.work_J = self.booked_late_J = friction_work_J
                self.speeds_rad_s = (flywheel_speed_rad_s, disc_speed_rad_s)
            return Booking(HELD, rejected=rejected, first=True)
        if stamp_ns == self.last_stamp_ns:
            return Booking(DROPPED, rejected=((stamp_ns, 'the same stamp as the last contact; '
                                                          'dropped'),))
        if problem:
            return self._held(stamp_ns, rejected)
        new_session = ''
        if self._continues(stamp_ns, friction_work_J):
            if self.candidate is not None:
                rejected = ((self.candidate.stamp_ns, f'{self.candidate.why}, and the next '
                                                       'contact continued the session before it'),)
            self.candidate = None
        elif self._continues_candidate(stamp_ns, friction_work_J):
            new_session = self._follow_candidate()
        else:
            if self.candidate is not None:
                rejected = ((self.candidate.stamp_ns, f'{self.candidate.why}, and the next '
                                                       'contact did not continue it'),)
            self.candidate = self._candidate(stamp_ns, friction_work_J)
            return self._held(stamp_ns, rejected, count_missed=False)
        missed = max(round((stamp_ns - self.last_stamp_ns) / self.period_ns) - 1, 0)
        self.last_stamp_ns = stamp_ns
        self.work_J = friction_work_J
        self.speeds_rad_s = (flywheel_speed_rad_s, disc_speed_rad_s)
        return Booking(ADVANCE, self.time_s(stamp_ns), self.network_work_J, rejected, missed,
                       new_session)

    def _held(self, stamp_ns, rejected, count_missed=True):
        """A contact whose work is not booked: answered with the temperatures held, the
        network advanced to it without new heat (or, stamped before the last contact, as it
        is). The periods before a contact that breaks the session are not missed ones."""
        if stamp_ns < self.last_stamp_ns:
            return Booking(HELD, rejected=rejected)
        missed = max(round((stamp_ns - self.last_stamp_ns) / self.period_ns) - 1, 0) * count_missed
        self.last_stamp_ns = stamp_ns
        return Booking(ADVANCE, self.time_s(stamp_ns), self.network_work_J, rejected, missed)

    def _continues(self, stamp_ns, friction_work_J):
        return stamp_ns > self.last_stamp_ns and friction_work_J >= self.work_J

    def _continues_candidate(self, stamp_ns, friction_work_J):
        candidate = self.candidate
        return (candidate is not None and stamp_ns > candidate.stamp_ns
                and friction_work_J >= candidate.friction_work_J)

    def _candidate(self, stamp_ns, friction_work_J):
        if stamp_ns < self.last_stamp_ns:
            why = (f'stamp {stamp_ns / 1e9!r} s is before the last contact '
                   f'{self.last_stamp_ns / 1e9!r} s')
        else:
            why = f'friction_work decreased from {self.work_J!r} J to {friction_work_J!r} J'
        return Candidate(stamp_ns, friction_work_J, stamp_ns < self.last_stamp_ns, why)

    def _follow_candidate(self):
        """The contact after the candidate continued it: a new session began there (module
        doc); returns how, in one line."""
        candidate, self.candidate = self.candidate, None
        previous_J = self.work_J
        if candidate.went_back:       # the candidate's stamp is the network's current time
            self.origin_ns = candidate.stamp_ns - (self.last_stamp_ns - self.origin_ns)
        self.offset_J += previous_J
        self.work_J = 0.0
        self.last_stamp_ns = candidate.stamp_ns
        self.sessions += 1
        self.last_new_session = (
            f'session {self.sessions} from the contact stamped {candidate.stamp_ns / 1e9!r} s '
            f'({candidate.why}): the {previous_J:.3f} J of the session before stay booked and '
            'its friction work is booked on top'
            + ('; network time goes on from where it was' if candidate.went_back else ''))
        return self.last_new_session
