"""Validation of the untrusted clamp-load input of the dynamics node (no rclpy).

External input is untrusted: any process may publish ``clamp_load``. Every
command offered to `ClampLoadGuard.offer` gets exactly one reaction, counted under a
`Reaction` name and described in a one-line message:

==================  =========================================================  ===========
reaction            when                                                       effect
==================  =========================================================  ===========
accepted            all checks pass                                            queued
clamped             clamp load above max_clamp_load_N                          queued at max
wrong_source        source_id != accepted_source_id (unless that is '')        ignored
stale               stamp < newest accepted stamp (out of order), or           rejected
                    stamp < now - stale_timeout_s
future              stamp > now + future_tolerance_s                           rejected
non_finite          clamp load NaN or +-inf                                    rejected
negative            clamp load < 0 N                                           rejected
==================  =========================================================  ===========

The driver inputs of a command (ClampLoad.engine_torque_demand when commanded, and
brake_torque) are judged with it: a non-finite demand or brake torque is `non_finite`, a
negative brake torque `negative` (the whole command rejected), a brake torque above
max_brake_torque_Nm `clamped` (used at the maximum). They are held with the clamp load
(`held_driver`: (demand [N m] or None, brake torque [N m])). `driver_at()` is what is in
force: the held inputs, or, before the first command and while the silence ramp runs, the
closed throttle (closed_throttle_Nm, e.g. minus the engine's motoring torque: the idle
governor then holds idle) with the held brake torque. A controller that dies therefore
leaves the clutch opening, the engine returning to idle and the brakes as they were.

Rejected and ignored commands change nothing: the last good command stays in force (zero-
order hold). Negative loads are rejected rather than clamped to 0 N, because a sign error
of a broken sender must not open a locked clutch in one step. Checks run in the order of
the table (source first, then stamp, then value), so a command has one reaction only.

Accepted commands take effect at their stamp: `command_at(t)` is the clamp load of the
newest accepted command stamped <= t (0 N, clutch open, before the first one). Equal
stamps: the later command replaces the earlier one.

Silence: when no command has been accepted for longer than input_timeout_s (measured on
the ``now`` axis of `offer`, i.e. simulation time at arrival), the output ramps from the
held value to safe_clamp_load_N at safe_ramp_rate_N_s (never a step); default 0 N opens
the clutch. The next accepted command ends the ramp and applies at its stamp (a controller
that comes back is in charge again). With input_timeout_s = inf there is no ramp (lockstep:
simulated time does not advance without input). Every silence is counted: `silences` (ramps
started) and `longest_silence_ns` (the longest time between two accepted commands, or since
the last one while a silence lasts).

All times are integer nanoseconds, loads in N; nothing here raises on message content and
`command_at` never returns a non-finite value.
"""
from collections import deque
from dataclasses import dataclass
import math

from clutch_common.stamps import NS_PER_S


class Reaction:
    """Names of the reactions (counter keys)."""

    ACCEPTED = 'accepted'
    CLAMPED = 'clamped'
    WRONG_SOURCE = 'wrong_source'
    STALE = 'stale'
    FUTURE = 'future'
    NON_FINITE = 'non_finite'
    NEGATIVE = 'negative'
    ALL = (ACCEPTED, CLAMPED, WRONG_SOURCE, STALE, FUTURE, NON_FINITE, NEGATIVE)
    #: reactions that take the command (possibly modified) into use
    TAKEN = (ACCEPTED, CLAMPED)


@dataclass(frozen=True)
class GuardSettings:
    """Limits of the clamp-load guard; see the module docstring for their effect."""

    max_clamp_load_N: float
    accepted_source_id: str = 'profile_player'
    max_brake_torque_Nm: float = math.inf
    stale_timeout_s: float = 1.0
    future_tolerance_s: float = 1.0
    input_timeout_s: float = 0.1
    safe_clamp_load_N: float = 0.0
    safe_ramp_rate_N_s: float = 20000.0
    #: engine torque demand [N m] before the first command and on silence (None: not
    #: commanded, i.e. the parameters' mean torque)
    closed_throttle_Nm: object = None

    def problem(self):
        """A one-line description of what is wrong with these settings, or ''."""
        finite_positive = ('max_clamp_load_N', 'stale_timeout_s', 'future_tolerance_s',
                           'safe_ramp_rate_N_s')
        for name in finite_positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                return f'{name} must be finite and > 0, got {value!r}'
        if not self.input_timeout_s > 0:     # inf allowed: no silence ramp
            return f'input_timeout_s must be > 0, got {self.input_timeout_s!r}'
        if not 0.0 <= self.safe_clamp_load_N <= self.max_clamp_load_N:
            return (f'safe_clamp_load_N must be within [0, max_clamp_load_N = '
                    f'{self.max_clamp_load_N!r}] N, got {self.safe_clamp_load_N!r}')
        return ''


#: the driver inputs of a command that sets none: engine demand not commanded, no brake
NO_DRIVER_INPUT = (None, 0.0)


class ClampLoadGuard:
    """Validates clamp-load commands and holds the accepted ones (see module docstring)."""

    def __init__(self, settings):
        problem = settings.problem()
        if problem:
            raise ValueError(problem)
        self.settings = settings
        self.counts = dict.fromkeys(Reaction.ALL, 0)
        self.last_message = ''
        self.newest_stamp_ns = None      # stamp of the newest accepted command
        self.last_accept_ns = None       # `now` of the newest acceptance (silence timer)
        self._pending = deque()          # accepted (stamp_ns, load_N, driver inputs), stamps
                                         # non-decreasing
        self._held_N = 0.0               # command in force before the pending ones
        self.held_driver = NO_DRIVER_INPUT   # its (engine torque demand or None, brake torque)
        self._output_N = 0.0             # last value returned by command_at
        self._output_t_ns = None
        self._taken = 0                  # commands that have taken effect (left _pending)
        self._ramp_taken = None          # _taken when the ramp last ran; None: no ramp
        self.silences = 0                # silence ramps started
        self._longest_gap_ns = 0         # longest time between two accepted commands

    def configure(self, settings):
        """Replace the limits at run time (e.g. hand over control: new accepted_source_id)."""
        problem = settings.problem()
        if problem:
            raise ValueError(problem)
        self.settings = settings

    def offer(self, now_ns, stamp_ns, clamp_load_N, source_id, engine_torque_demand_Nm=None,
              brake_torque_Nm=0.0):
        """Validate one command received at `now_ns`; return its Reaction name. The driver
        inputs ride with the clamp load: an engine torque demand [N m] (None: not commanded)
        and a service brake torque [N m]; a bad one rejects the whole command."""
        s = self.settings
        reaction, message = self._check(now_ns, stamp_ns, clamp_load_N, source_id)
        if reaction in Reaction.TAKEN:
            driver_reaction, driver_message = self._check_driver(
                stamp_ns, engine_torque_demand_Nm, brake_torque_Nm)
            if driver_reaction is not None:
                reaction, message = driver_reaction, driver_message
        if reaction in Reaction.TAKEN:
            load = min(float(clamp_load_N), s.max_clamp_load_N)
            driver = (None if engine_torque_demand_Nm is None else float(engine_torque_demand_Nm),
                      min(float(brake_torque_Nm), s.max_brake_torque_Nm))
            if self._pending and self._pending[-1][0] == stamp_ns:
                self._pending.pop()
            self._pending.append((stamp_ns, load, driver))
            self.newest_stamp_ns = stamp_ns
            if self.last_accept_ns is not None:
                self._longest_gap_ns = max(self._longest_gap_ns, now_ns - self.last_accept_ns)
            self.last_accept_ns = now_ns
        self.counts[reaction] += 1
        if message:
            self.last_message = message
        return reaction

    def _check(self, now_ns, stamp_ns, load, source_id):
        s = self.settings
        if s.accepted_source_id and source_id != s.accepted_source_id:
            return Reaction.WRONG_SOURCE, (f'clamp_load from source {source_id!r} ignored: '
                                           f'accepted_source_id is {s.accepted_source_id!r}')
        if self.newest_stamp_ns is not None and stamp_ns < self.newest_stamp_ns:
            return Reaction.STALE, (f'clamp_load stamped {stamp_ns / NS_PER_S!r} s rejected: older '
                                    f'than the last accepted {self.newest_stamp_ns / NS_PER_S!r} s')
        if stamp_ns < now_ns - s.stale_timeout_s * NS_PER_S:
            return Reaction.STALE, (f'clamp_load stamped {stamp_ns / NS_PER_S!r} s rejected: more '
                                    f'than stale_timeout_s = {s.stale_timeout_s!r} s old')
        if stamp_ns > now_ns + s.future_tolerance_s * NS_PER_S:
            return Reaction.FUTURE, (f'clamp_load stamped {stamp_ns / NS_PER_S!r} s rejected: more '
                                     f'than future_tolerance_s = {s.future_tolerance_s!r} s ahead')
        if not math.isfinite(load):
            return Reaction.NON_FINITE, f'clamp_load {load!r} N stamped {stamp_ns / NS_PER_S!r} s rejected'
        if load < 0.0:
            return Reaction.NEGATIVE, (f'negative clamp_load {load!r} N stamped '
                                       f'{stamp_ns / NS_PER_S!r} s rejected')
        if load > s.max_clamp_load_N:
            return Reaction.CLAMPED, (f'clamp_load {load!r} N stamped {stamp_ns / NS_PER_S!r} s '
                                      f'clamped to max_clamp_load_N = {s.max_clamp_load_N!r} N')
        return Reaction.ACCEPTED, ''

    def _check_driver(self, stamp_ns, demand, brake):
        """(Reaction, message) of bad driver inputs; (None, '') when they can be used
        (a brake torque above the maximum is clamped: reported as CLAMPED)."""
        if demand is not None and not math.isfinite(demand):
            return Reaction.NON_FINITE, (f'engine_torque_demand {demand!r} N m stamped '
                                         f'{stamp_ns / NS_PER_S!r} s rejected')
        if not math.isfinite(brake):
            return Reaction.NON_FINITE, (f'brake_torque {brake!r} N m stamped '
                                         f'{stamp_ns / NS_PER_S!r} s rejected')
        if brake < 0.0:
            return Reaction.NEGATIVE, (f'negative brake_torque {brake!r} N m stamped '
                                       f'{stamp_ns / NS_PER_S!r} s rejected')
        if brake > self.settings.max_brake_torque_Nm:
            return Reaction.CLAMPED, (f'brake_torque {brake!r} N m stamped {stamp_ns / NS_PER_S!r} '
                                      f's clamped to max_brake_torque_Nm = '
                                      f'{self.settings.max_brake_torque_Nm!r} N m')
        return None, ''

    def pending_commands(self):
        """The accepted commands not yet in force, in stamp order: (stamp [ns], clamp load
        [N], (engine torque demand [N m] or None, brake torque [N m]))."""
        return list(self._pending)

    def holds_input_for(self, t_ns):
        """True when an accepted command stamped >= t_ns exists (lockstep may advance)."""
        return self.newest_stamp_ns is not None and self.newest_stamp_ns >= t_ns

    def held_at(self, t_ns):
        """Clamp load [N] of the newest accepted command stamped <= t_ns (0 N before any).

        Calls must come with non-decreasing t_ns: commands that are superseded are dropped.
        """
        pending = self._pending
        while pending and pending[0][0] <= t_ns:
            _, self._held_N, self.held_driver = pending.popleft()
            self._taken += 1
        return self._held_N

    def timed_out(self, now_ns):
        """True when no command has been accepted for more than input_timeout_s."""
        timeout_ns = self.settings.input_timeout_s * NS_PER_S
        start = self.last_accept_ns if self.last_accept_ns is not None else 0
        return now_ns - start > timeout_ns

    def command_at(self, t_ns):
        """Clamp load [N] to apply from t_ns on: held_at(t_ns), or, after a silence longer than
        input_timeout_s, the held value ramped towards safe_clamp_load_N (rate-limited).

        Calls must come with non-decreasing t_ns.
        """
        held = self.held_at(t_ns)
        s = self.settings
        ramping = self._output_t_ns is not None and (
            self.timed_out(t_ns) or self._ramp_taken == self._taken)
        if ramping and self._ramp_taken is None:
            self.silences += 1
        if ramping:      # silent, or a command accepted after the silence not yet in force
            max_change = s.safe_ramp_rate_N_s * (t_ns - self._output_t_ns) / NS_PER_S
            change = s.safe_clamp_load_N - self._output_N
            output = self._output_N + max(-max_change, min(max_change, change))
            self._ramp_taken = self._taken
        else:
            output = held
            self._ramp_taken = None
        self._output_N, self._output_t_ns = output, t_ns
        return output

    def driver_at(self):
        """(engine torque demand [N m] or None, brake torque [N m]) in force with the last
        command_at / held_at: the held command's, or the closed throttle and the held brake
        before the first command and while the silence ramp runs."""
        demand, brake = self.held_driver
        if (self._taken == 0 or self.ramping) and self.settings.closed_throttle_Nm is not None:
            demand = self.settings.closed_throttle_Nm
        return demand, brake

    def longest_silence_ns(self, now_ns):
        """Longest time [ns] without an accepted command since the first one, the silence
        going on at now_ns included (0 before the first command)."""
        if self.last_accept_ns is None:
            return 0
        return max(self._longest_gap_ns, now_ns - self.last_accept_ns)

    @property
    def ramping(self):
        """True while the output follows the silence ramp instead of the commands."""
        return self._ramp_taken is not None

    @property
    def rejected(self):
        """Commands not taken into use, by reaction name."""
        return {k: v for k, v in self.counts.items() if k not in Reaction.TAKEN}
