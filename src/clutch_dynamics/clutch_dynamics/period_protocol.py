"""One definition of a period: which inputs the dynamics uses for period k, and when period
k may be computed, in both time modes. No rclpy: the dynamics node and the offline coupled
simulation (clutch_bringup.coupled) drive these objects, so the coupling rule is written
once, and the protocol is unit-tested without ROS.

The coupled step. Period k covers [t_k, t_k+1), t_k = k * period_ns (simulated time from
0; on the wire a realtime run adds the origin, the system-clock time of t = 0):
  1. clamp load F_k: the newest accepted command stamped <= t_k (zero-order hold,
     clutch_dynamics.input_guard); realtime: after a silence, the guard's ramp;
  2. lining temperature T_k: held over a *thermal coupling block* of N periods
     (N = coupling_periods >= 1, the thermal coupling period over the publish period):
     for the block that starts at period b = k - k mod N, T_b is the disc temperature
     stamped t_b (lockstep, waited for; the thermal network's initial temperature for
     b = 0), or the newest one received (realtime);
  3. the dynamics advance to t_k+1 with F_k and T_k held; the sample is stamped t_k+1.
With N = 1 the temperature lags the friction work by one period; with N > 1 the dynamics
can compute (and publish) the periods of a block as one burst while the thermal node
answers every contact of the block.

Lockstep (LockstepCoupling): period k is computed once a command stamped >= t_k is held
(so the one in force at t_k is final) and, at a block start, the block's temperature has
arrived. A thermal node that stops answering does not stall the run: after
thermal_wait_timeout_ns of wall clock without the temperature of a block start the
protocol goes on without it (the last temperature received, held for
temperature_timeout_ns of simulated time, then the default), and the first temperature
that arrives again restores the coupling.
Realtime (RealtimeCoupling): period k is due when the wall clock reaches the end of the
period (start + t_k+1); every due period is computed, at most 1 + max_catch_up_periods per
tick, lateness and overruns counted (realtime_stats.PeriodTiming).
In both modes a thermal node that answers again after it was lost (a restarted one) is
counted as a return (ThermalReturn) and followed: its temperatures are used from then on.
"""
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from clutch_dynamics.input_guard import NS_PER_S
from clutch_dynamics.realtime_stats import PeriodTiming


@dataclass(frozen=True)
class CouplingSettings:
    """Time grid and thermal coupling of a run (times in integer nanoseconds)."""

    period_ns: int
    coupling_periods: int = 1                 # thermal coupling period / publish period
    thermal_coupling: bool = True             # False: the lining stays at the default
    default_temperature_C: float = 20.0       # mu(T) temperature without the thermal node
    temperature_timeout_ns: int = 500_000_000  # hold a temperature this long, then default
    thermal_wait_timeout_ns: int = 2 * NS_PER_S   # lockstep: wall clock per block start
    future_tolerance_ns: int = NS_PER_S       # lockstep: temperatures kept at most this far ahead

    def problem(self):
        """One line on what is wrong with these settings, or ''."""
        if not (isinstance(self.period_ns, int) and self.period_ns > 0):
            return f'the period must be a whole number of nanoseconds > 0, got {self.period_ns!r}'
        if not (isinstance(self.coupling_periods, int) and self.coupling_periods >= 1):
            return ('the thermal coupling period must be a whole number (>= 1) of publish '
                    f'periods, got {self.coupling_periods!r}')
        if not math.isfinite(self.default_temperature_C):
            return f'the default lining temperature must be finite, got {self.default_temperature_C!r}'
        return ''

    @classmethod
    def from_seconds(cls, period_ns, coupling_period_s, **values):
        """Settings with the coupling period given in seconds (0: one period); ValueError
        unless it is a whole number of periods."""
        if coupling_period_s == 0:
            return cls(period_ns=period_ns, coupling_periods=1, **values)
        periods = round(coupling_period_s * NS_PER_S / period_ns)
        if periods < 1 or abs(periods * period_ns - coupling_period_s * NS_PER_S) > 1.0:
            raise ValueError(f'thermal_coupling_period_s = {coupling_period_s!r} s is not a whole '
                             f'number of publish periods ({period_ns / NS_PER_S!r} s)')
        return cls(period_ns=period_ns, coupling_periods=periods, **values)


class PeriodInputs(NamedTuple):
    """What period k is computed with."""

    k: int
    t_end_ns: int                  # t_k+1: the stamp of the sample [ns, simulated]
    clamp_load_N: float
    lining_temperature_C: float
    engine_torque_demand_Nm: object = None    # None: the engine's default demand
    brake_torque_Nm: float = 0.0


class ThermalReturn(NamedTuple):
    """clutch_temperatures again after the thermal node was lost (realtime: silent longer than
    temperature_timeout_ns; lockstep: thermal_wait_timeout_ns expired): a restarted thermal
    node, whose temperatures the dynamics follows from then on."""

    before_C: float                # the last disc temperature before the loss (nan: none)
    now_C: float                   # the first one after it


class Divergence(ArithmeticError):
    """The model state became non-finite in a period (period_index: its index among the
    periods of the call, whose earlier rows are finite)."""

    def __init__(self, message, period_index=0):
        super().__init__(message)
        self.period_index = period_index


def advance_period(simulator, inputs, row):
    """Advance simulator over the period of inputs, the state at its end into row (kernel
    record layout); raises Divergence (row then holds the non-finite state) if any number
    of the state is not finite."""
    if not simulator.advance_record(inputs.t_end_ns / NS_PER_S, inputs.clamp_load_N,
                                    inputs.lining_temperature_C, row,
                                    inputs.engine_torque_demand_Nm, inputs.brake_torque_Nm):
        raise _divergence(simulator, inputs)


def advance_periods(simulator, periods, rows):
    """advance_period for consecutive periods (a list of PeriodInputs) in one compiled call,
    with the same numbers: rows[i] (a C-contiguous slice of record rows) gets the state at
    the end of periods[i]. Raises Divergence naming the first period whose state is not
    finite (the simulator is then at the end of the last period)."""
    simulator.run([p.t_end_ns / NS_PER_S for p in periods], [p.clamp_load_N for p in periods],
                  [p.lining_temperature_C for p in periods],
                  [math.nan if p.engine_torque_demand_Nm is None else p.engine_torque_demand_Nm
                   for p in periods],
                  [p.brake_torque_Nm for p in periods], out=rows)
    finite = np.isfinite(rows).all(axis=1)
    if not finite.all():
        first = int(np.argmin(finite))
        raise _divergence(simulator, periods[first], first)


def _divergence(simulator, inputs, period_index=0):
    return Divergence(divergence_message(inputs.t_end_ns, inputs.clamp_load_N, simulator.step_s),
                      period_index)


def divergence_message(t_end_ns, clamp_load_N, step_s):
    """What a Divergence says of the first period whose state is not finite."""
    return (f'the model state became non-finite in the period ending at {t_end_ns / NS_PER_S!r} s '
            f'(clamp load {clamp_load_N!r} N, step_s {step_s!r} s)')


class _Coupling:
    """What both modes share: the grid, the guard, the held block temperature."""

    TEMPERATURE_COUNTS = ('received', 'rejected', 'stale', 'future', 'off_grid', 'wait_timeouts',
                          'returns')

    def __init__(self, settings, guard, first_period=0):
        problem = settings.problem()
        if problem:
            raise ValueError(problem)
        self.settings = settings
        self.guard = guard
        self.first_period = first_period       # blocks count from here (0: from t = 0)
        self.k = first_period
        self.block_temperature_C = settings.default_temperature_C
        self.temperature_source = ('default (thermal_coupling off)' if not settings.thermal_coupling
                                   else 'default (no clutch_temperatures yet)')
        self.temperature_counts = dict.fromkeys(self.TEMPERATURE_COUNTS, 0)
        self.last_return = None              # ThermalReturn: the thermal node's latest return

    def _returned(self, before_C, now_C):
        """clutch_temperatures came again after the thermal node was lost (a restart?)."""
        self.temperature_counts['returns'] += 1
        self.last_return = ThermalReturn(before_C, now_C)

    def t_ns(self, k=None):
        """t_k [ns, simulated] (of the period about to be computed by default)."""
        return (self.k if k is None else k) * self.settings.period_ns

    def at_block_start(self):
        return (self.k - self.first_period) % self.settings.coupling_periods == 0

    def _take(self, clamp_load_N, temperature_C):
        inputs = PeriodInputs(self.k, self.t_ns(self.k + 1), clamp_load_N, temperature_C,
                              *self.guard.driver_at())
        self.k += 1
        return inputs


class LockstepCoupling(_Coupling):
    """Lockstep periods: computed once their inputs are held (module doc)."""

    def __init__(self, settings, guard, initial_temperature_C=None, first_period=0,
                 commands_at_hand=False):
        super().__init__(settings, guard, first_period)
        #: offline: the command stamped at a period's start is offered before the period and
        #: no later one can change what is in force then, so a period never waits for one
        #: (a rejected command leaves the one before it in force, as in a node, which waits
        #: for the next command and then computes the period with the same held one)
        self.commands_at_hand = commands_at_hand
        self.temperatures = {}                 # block-start stamp [ns] -> disc temperature [degC]
        self.last_received = None              # (disc temperature [degC], stamp [ns])
        self.thermal_lost_at_ns = None         # t_k at which the thermal node was given up
        self.wait_since_ns = None              # wall clock [ns] the current wait began
        if settings.thermal_coupling and initial_temperature_C is not None:
            # offline: the temperature of the first period is known, nobody answers for it
            self.temperatures[self.t_ns()] = float(initial_temperature_C)

    def start(self, wall_ns):
        """The initial state (t = 0) has been published: period 0 is awaited from now."""
        self.wait_since_ns = wall_ns

    @property
    def started(self):
        return self.wait_since_ns is not None

    def offer_clamp_load(self, stamp_ns, clamp_load_N, source_id, *driver):
        """A clamp_load command (stamp on the simulated axis; driver: engine torque demand
        or None, brake torque); its input_guard Reaction."""
        return self.guard.offer(self.t_ns(), stamp_ns, clamp_load_N, source_id, *driver)

    def offer_temperature(self, stamp_ns, temperature_C):
        """A clutch_temperatures disc temperature; returns '' when kept (or of no use: stamped
        inside a block), else the name of its problem, counted: 'rejected' (not finite),
        'off_grid', 'stale' (a block start already passed), 'future' (beyond
        future_tolerance_ns). Every finite one is remembered as the latest received."""
        counts = self.temperature_counts
        counts['received'] += 1
        if not math.isfinite(temperature_C):
            counts['rejected'] += 1
            if (self.settings.thermal_coupling and self._is_block_start(stamp_ns)
                    and not self._stamp_problem(stamp_ns)):
                # do not stall on a broken answer: hold what the dynamics used last
                self.temperatures[stamp_ns] = self.block_temperature_C
            return 'rejected'
        if not self.settings.thermal_coupling:
            return ''
        if self.thermal_lost_at_ns is not None:   # the thermal node answers: coupled again
            self._returned(math.nan if self.last_received is None else self.last_received[0],
                           float(temperature_C))
        self.last_received = (float(temperature_C), stamp_ns)
        self.thermal_lost_at_ns = None
        problem = self._stamp_problem(stamp_ns)
        if problem:
            counts[problem] += 1
            return problem
        if self._is_block_start(stamp_ns):
            self.temperatures[stamp_ns] = float(temperature_C)
        return ''

    def _is_block_start(self, stamp_ns):
        k = stamp_ns // self.settings.period_ns
        return (k - self.first_period) % self.settings.coupling_periods == 0

    def _stamp_problem(self, stamp_ns):
        """'' when a temperature stamped stamp_ns is on the grid and, if it is a block
        start, still ahead; else why it cannot be used."""
        if stamp_ns % self.settings.period_ns:
            return 'off_grid'
        if not self._is_block_start(stamp_ns):
            return ''
        t_k = self.t_ns()
        if stamp_ns < t_k or (stamp_ns == t_k and not self.at_block_start()):
            return 'stale'
        if stamp_ns - t_k > self.settings.future_tolerance_ns:
            return 'future'
        return ''

    def waits_for_thermal(self):
        return self.settings.thermal_coupling and self.thermal_lost_at_ns is None

    def waiting_for(self):
        """What period k still needs: '' when it can be computed, else what is missing."""
        t_k = self.t_ns()
        if not (self.commands_at_hand or self.guard.holds_input_for(t_k)):
            return f'clamp_load stamped >= {t_k / NS_PER_S!r} s'
        if self.at_block_start() and self.waits_for_thermal() and t_k not in self.temperatures:
            return f'clutch_temperatures stamped {t_k / NS_PER_S!r} s'
        return ''

    def next_period(self, wall_ns):
        """PeriodInputs of period k and k += 1, or None while an input is missing."""
        if not self.started or self.waiting_for():
            return None
        t_k = self.t_ns()
        if self.at_block_start():
            self._take_block_temperature(t_k)
        self.wait_since_ns = wall_ns
        return self._take(self.guard.held_at(t_k), self.block_temperature_C)

    def _take_block_temperature(self, t_k):
        if self.waits_for_thermal():
            self.block_temperature_C = self.temperatures.pop(t_k)
            self.temperature_source = f'clutch_temperatures stamped t_b = {t_k / NS_PER_S!r} s'
        elif self.settings.thermal_coupling:
            self.block_temperature_C, self.temperature_source = self._lost_temperature(t_k)
        for stamp in [s for s in self.temperatures if s <= t_k]:
            del self.temperatures[stamp]

    def _lost_temperature(self, t_k):
        """(temperature [degC], source) while the thermal node is not answering."""
        timeout_ns = self.settings.temperature_timeout_ns
        if self.last_received is not None:
            temperature, stamp = self.last_received
            if t_k - stamp <= timeout_ns:
                return temperature, (f'held from clutch_temperatures stamped {stamp / NS_PER_S!r} s '
                                     '(thermal_node not answering)')
        return self.settings.default_temperature_C, (
            f'default (thermal_node not answering, no clutch_temperatures for > '
            f'{timeout_ns / NS_PER_S!r} s of simulated time)')

    def thermal_wait_expired(self, wall_ns):
        """True (once per loss) when the wait for a block's temperature has lasted
        thermal_wait_timeout_ns: the run goes on without the thermal node."""
        waiting = self.waiting_for()
        if not (self.started and self.waits_for_thermal() and waiting.startswith('clutch_temperatures')):
            return False
        if wall_ns - self.wait_since_ns <= self.settings.thermal_wait_timeout_ns:
            return False
        self.temperature_counts['wait_timeouts'] += 1
        self.thermal_lost_at_ns = self.t_ns()
        return True

    def waiting_for_clamp_load_since(self, wall_ns):
        """Wall time [ns] spent waiting for clamp_load (0 when not waiting for it)."""
        if not self.started or not self.waiting_for().startswith('clamp_load'):
            return 0
        return wall_ns - self.wait_since_ns


class RealtimeCoupling(_Coupling):
    """Realtime periods: due when the wall clock reaches their end (module doc).

    Wall times are time.monotonic_ns() values; stamps and the guard's axis are simulated
    time (the node converts the wire's system-clock stamps by subtracting the origin)."""

    def __init__(self, settings, guard, max_catch_up_periods=10, periods=None):
        super().__init__(settings, guard)
        self.max_catch_up_periods = max_catch_up_periods
        self.periods = periods                 # the run's periods (None: until stopped)
        self.start_wall_ns = None
        self.latest = None                     # (disc temperature [degC], wall ns received)
        self.timing = PeriodTiming(settings.period_ns)

    def start(self, wall_ns):
        """t = 0 is wall_ns: the initial state has been published."""
        self.start_wall_ns = wall_ns

    @property
    def started(self):
        return self.start_wall_ns is not None

    def now_ns(self, wall_ns):
        """Simulated time [ns] of a wall time (0 before the start)."""
        return 0 if self.start_wall_ns is None else wall_ns - self.start_wall_ns

    def offer_clamp_load(self, stamp_ns, clamp_load_N, source_id, wall_ns, *driver):
        """A clamp_load command (stamp on the simulated axis; driver: engine torque demand
        or None, brake torque), judged at the simulated time of its arrival; its Reaction."""
        return self.guard.offer(self.now_ns(wall_ns), stamp_ns, clamp_load_N, source_id, *driver)

    def offer_temperature(self, temperature_C, wall_ns):
        """The newest clutch_temperatures disc temperature; '' or 'rejected' (not finite)."""
        self.temperature_counts['received'] += 1
        if not math.isfinite(temperature_C):
            self.temperature_counts['rejected'] += 1
            return 'rejected'
        if self.settings.thermal_coupling:
            if self.latest is not None and wall_ns - self.latest[1] > self.settings.temperature_timeout_ns:
                self._returned(self.latest[0], float(temperature_C))
            self.latest = (float(temperature_C), wall_ns)
        return ''

    def deadline_ns(self):
        """Wall time at which period k is due (its end), or None before the start."""
        if self.start_wall_ns is None:
            return None
        return self.start_wall_ns + (self.k + 1) * self.settings.period_ns

    def due_periods(self, wall_ns):
        """How many periods to compute at this tick (bounded catch-up, none past the run's
        last period); counts the tick."""
        behind = (wall_ns - self.start_wall_ns) // self.settings.period_ns - self.k
        self.timing.tick(wall_ns, behind)
        due = min(behind, 1 + self.max_catch_up_periods)
        if self.periods is not None:
            due = min(due, self.periods - self.k)
        return max(0, due)

    def next_period(self, wall_ns):
        """PeriodInputs of period k (always available: the latest input is held)."""
        if self.at_block_start():
            self._take_block_temperature(wall_ns)
        return self._take(self.guard.command_at(self.t_ns()), self.block_temperature_C)

    def _take_block_temperature(self, wall_ns):
        s = self.settings
        if not s.thermal_coupling:
            return
        if self.latest is None:
            self.block_temperature_C = s.default_temperature_C
            self.temperature_source = 'default (no clutch_temperatures yet)'
        elif wall_ns - self.latest[1] > s.temperature_timeout_ns:
            self.block_temperature_C = s.default_temperature_C
            self.temperature_source = (f'default (clutch_temperatures silent > '
                                       f'{s.temperature_timeout_ns / NS_PER_S!r} s)')
        else:
            self.block_temperature_C = self.latest[0]
            self.temperature_source = 'clutch_temperatures (newest received)'

    def published(self, wall_ns):
        """The sample of the period just computed was published at wall_ns."""
        self.timing.published(wall_ns - self.start_wall_ns - self.t_ns())

    def lag_now_periods(self, wall_ns):
        """Periods due and not computed beyond the one whose tick is due now."""
        if self.start_wall_ns is None:
            return 0
        return max(0, (wall_ns - self.start_wall_ns) // self.settings.period_ns - self.k - 1)
