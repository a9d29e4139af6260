"""dynamics_node: the stick-slip driveline of Gkinis et al. (2019) as a ROS 2 node.

Subscribes ``clamp_load`` (clutch_msgs/ClampLoad, untrusted: clutch_dynamics.input_guard)
and ``clutch_temperatures`` (disc_temperature -> mu(T)); publishes ``driveline_state`` and
``clutch_contact`` every period, ``/clock`` (lockstep: the simulated time it owns) and
``/diagnostics`` (1 Hz). Which inputs a period uses and when it is computed is the period
protocol (clutch_dynamics.period_protocol), the same code the offline simulation runs;
this node maps parameters, topics and diagnostics onto it and publishes CDR bytes.

time_mode realtime (HIL): stamps are this machine's system clock (what a controller's
node.get_clock().now() gives without use_sim_time); t = 0 is the first clamp_load of the
accepted source. Start: wait (start_wait_s) until the outputs' subscribers (and the nodes
named in wait_for_subscribers) have matched, start_settle_s more; then subscribe
clamp_load and wait (controller_wait_s) for the controller's first command: t = 0 is the
first point of its period grid (its stamp + whole periods) not yet past (none within
controller_wait_s: t = 0 at once, clutch open, throttle closed). Each period is computed
when the steady clock reaches its end (an absolute deadline), behind periods caught up
(1 + max_catch_up_periods per tick) and counted.
time_mode lockstep (deterministic): once the input peers and every output subscriber the
graph knows of have matched (peer_timeout_s) and start_settle_s more, publish the initial
state at t = 0; then compute every period whose inputs are held and publish /clock = the
time reached at the start of every thermal coupling block and at the end (deterministic:
the same /clock messages every run; a controller may answer each). A thermal node that stops answering does not
stall the run (thermal_wait_timeout_s); without clamp_load time stops and /clock is
repeated every CLOCK_REPEAT_S so that a restarted player picks the run up.
"""
import math
import sys
import time
import warnings

import numpy as np

from clutch_msgs.msg import ClampLoad, ClutchContact, ClutchTemperatures, DrivelineState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg

from clutch_common import cdr, realtime
from clutch_common.node_main import SuiteNode, run_nodes
from clutch_common.parameters import StartupError
from clutch_common.qos import DIAGNOSTICS_QOS, SUITE_QOS, SUITE_WRITER_QOS
from clutch_common.start_gate import StartGate, node_names
from clutch_common.stamps import NS_PER_S, period_ns_of, split_ns
from clutch_dynamics import kernel
from clutch_dynamics.dynamics_messages import SampleWriters
from clutch_dynamics.friction import FrictionMode
from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings, Reaction
from clutch_dynamics.node_parameters import FILE_DEFAULTS, PARAMETERS, PHYSICS
from clutch_dynamics.parameters import load_parameters
from clutch_dynamics.period_protocol import (CouplingSettings, Divergence, LockstepCoupling,
                                             PeriodInputs, RealtimeCoupling, advance_period,
                                             advance_periods)
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_dynamics.stability import StepStabilityWarning

CLOCK_REPEAT_S = 0.5        # lockstep: repeat /clock this often [s, wall] while clamp_load is missing
#                             (a player that missed /clock 0, whose subscription matched late, or
#                             a restarted one picks the run up)
FLUSH_S = 10                # at the end: wait at most this long for acknowledgements [s] (a reader
#                             that fell behind catches up from the 10 s the publishers keep)
#: stamps this far from the system clock are not a clock problem of a few ms [ns]
FOREIGN_CLOCK_NS = 1000 * NS_PER_S
GUARD_PARAMETERS = ('accepted_source_id', 'stale_timeout_s', 'future_tolerance_s',
                    'input_timeout_s', 'safe_clamp_load_N', 'safe_ramp_rate_N_s')


def physics_defaults(parameters_file):
    """Defaults of the physics parameters: the values of parameters_file."""
    physics = load_parameters(parameters_file or None)
    defaults = {name: float(getattr(physics, name) or 0.0) for name in PHYSICS}   # step_s None: 0
    defaults.update(damping_model=physics.damping_model,
                    integration_method=physics.integration_method)
    return defaults


class DynamicsNode(SuiteNode):
    """Thin shell: parameters, topics and diagnostics around the period protocol."""

    NODE_NAME = 'dynamics_node'
    PARAMETERS = PARAMETERS

    @classmethod
    def example_defaults(cls):
        return physics_defaults('')

    def __init__(self):
        super().__init__(self.NODE_NAME)
        p = PARAMETERS.declare(self, names=[q.name for q in PARAMETERS if q.name not in FILE_DEFAULTS])
        try:
            defaults = physics_defaults(p['parameters_file'])
        except ValueError as error:
            raise StartupError(str(error)) from None
        p = PARAMETERS.declare(self, defaults, names=FILE_DEFAULTS)
        self.time_mode = p['time_mode']
        try:
            self.period_ns = period_ns_of(p['publish_rate_hz'])
            if p['step_s'] > self.period_ns / NS_PER_S:
                raise ValueError(f"step_s = {p['step_s']} s is longer than the period "
                                 f'{self.period_ns / NS_PER_S} s')
            with warnings.catch_warnings(record=True) as said:
                warnings.simplefilter('always', StepStabilityWarning)
                self.simulator = DrivelineSimulator.from_config(
                    p['topology_file'] or None, p['parameters_file'] or None, p['lining'],
                    period_s=self.period_ns / NS_PER_S, **{name: p[name] for name in FILE_DEFAULTS})
            for warning in said:
                self.get_logger().warn(str(warning.message))
            self.guard = ClampLoadGuard(self.guard_settings(p))
            settings = CouplingSettings.from_seconds(
                self.period_ns, p['thermal_coupling_period_s'],
                thermal_coupling=p['thermal_coupling'],
                default_temperature_C=p['default_lining_temperature_C'],
                temperature_timeout_ns=round(p['temperature_timeout_s'] * NS_PER_S),
                thermal_wait_timeout_ns=round(p['thermal_wait_timeout_s'] * NS_PER_S),
                future_tolerance_ns=round(p['future_tolerance_s'] * NS_PER_S))
        except ValueError as error:      # ParameterError, TopologyError, LiningError, guard
            raise StartupError(str(error)) from None
        self.duration_ns = round(p['duration_s'] * NS_PER_S)
        if self.time_mode == 'realtime':
            self.coupling = RealtimeCoupling(settings, self.guard, p['max_catch_up_periods'],
                                             -(-self.duration_ns // self.period_ns) or None)
        else:
            self.coupling = LockstepCoupling(settings, self.guard)
        if self.time_mode == 'realtime':
            realtime.apply(p['realtime_priority'], self.get_logger())
        self.get_logger().info('loading the driveline kernel (numba: compiled once and cached '
                               'on disk; the first run can take a minute) ...')
        self.compile_kernel()
        self.add_on_set_parameters_callback(self.parameters_callback)

        self.writers = SampleWriters(self.simulator)
        self.row = self.simulator.record()       # the last state published
        self.origin_ns = 0                       # stamp of t = 0 (realtime: system clock)
        self.phase = 'matching'                  # -> (realtime: 'controller') -> 'running'
        self.error_message = ''
        self.last_source = ''
        self.clamp_load_received = 0
        self.malformed = 0
        self.steady_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.phase_since_ns = time.monotonic_ns()
        self.last_clock_repeat_ns = 0
        self.last_clock = b''         # the /clock message published last (CDR), for repeats
        self.last_thermal_return = ''            # when the thermal node came back last

        self.state_publisher = self.create_suite_publisher(DrivelineState, 'driveline_state', SUITE_WRITER_QOS)
        self.contact_publisher = self.create_suite_publisher(ClutchContact, 'clutch_contact', SUITE_WRITER_QOS)
        self.clock_publisher = (self.create_suite_publisher(ClockMsg, '/clock', SUITE_WRITER_QOS)
                                if self.time_mode == 'lockstep' else None)
        self.start_gate = StartGate(self, self.output_publishers(),
                                    node_names(p['wait_for_subscribers']))
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics',
                                                           DIAGNOSTICS_QOS)
        self.temperatures_subscription = self.create_suite_subscription(
            ClutchTemperatures, 'clutch_temperatures', self.clutch_temperatures_callback, SUITE_QOS)
        self.clamp_load_subscription = None
        if self.time_mode == 'lockstep':
            self.subscribe_clamp_load()     # lockstep waits for its peers, so subscribe now
        self.create_housekeeping(1.0, self.diagnostics_timer_callback)
        self.start_timer = self.create_timer(0.02, self.start_timer_callback,
                                             clock=self.steady_clock)
        if self.time_mode == 'lockstep':
            self.create_housekeeping(0.05, self.lockstep_watchdog_timer_callback)
        self.get_logger().info(
            f"ready: {self.time_mode}, lining {p['lining']!r}, {len(self.simulator.names)} "
            f'coordinates, period {self.period_ns / 1e6} ms, thermal coupling '
            f"{'every ' + str(settings.coupling_periods) + ' period(s)' if p['thermal_coupling'] else 'off'}, "
            f"{p['integration_method']} step {self.step_text()}, accepting clamp_load from "
            f"{self.guard.settings.accepted_source_id or 'any source'!r}")

    def step_text(self):
        """The integration step and where it comes from, for the start-up line."""
        sim, chosen = self.simulator, self.simulator.model_step
        if sim.step_s != chosen.step_s or sim.params.step_s is not None:
            return f'{sim.step_s:.6g} s (step_s; the model\'s would be {chosen.step_s:.6g} s)'
        return (f'{sim.step_s:.6g} s from the model (period / {chosen.steps_per_period}: '
                f'{sim.step_s / chosen.stability_limit_s:.2f} of the stability limit '
                f'{chosen.stability_limit_s:.3g} s, amplification error {chosen.amplification_error:.2g})')

    # ---- parameters -------------------------------------------------------------------
    def guard_settings(self, values):
        return GuardSettings(
            max_clamp_load_N=values['max_clamp_load_N'],
            max_brake_torque_Nm=self.simulator.params.max_brake_torque_Nm,
            closed_throttle_Nm=-self.simulator.params.engine_motoring_torque_Nm,
            accepted_source_id=values['accepted_source_id'],
            stale_timeout_s=values['stale_timeout_s'],
            future_tolerance_s=values['future_tolerance_s'],
            # lockstep: simulated time stops while input is missing, so no silence ramp
            input_timeout_s=values['input_timeout_s'] if self.time_mode == 'realtime' else math.inf,
            safe_clamp_load_N=values['safe_clamp_load_N'],
            safe_ramp_rate_N_s=values['safe_ramp_rate_N_s'])

    def parameters_callback(self, parameters):
        values = {name: param.value for name, param in self._parameters.items()}
        values.update({param.name: param.value for param in parameters})
        if any(param.name in GUARD_PARAMETERS for param in parameters):
            settings = self.guard_settings(values)
            problem = settings.problem()
            if problem:
                return SetParametersResult(successful=False, reason=problem)
            self.guard.configure(settings)
            self.get_logger().info(f'input guard: {settings}')
        if 'max_catch_up_periods' in values and self.time_mode == 'realtime':
            self.coupling.max_catch_up_periods = values['max_catch_up_periods']
        return SetParametersResult(successful=True)

    def compile_kernel(self):
        """Run periods the ways compute() runs them (one, and a block in one call) and
        restart, so that numba has compiled (or loaded from its cache) every function before
        timing starts: loading the block loop at the first catch-up made it 30 ms late."""
        width = self.simulator.record().size
        self.advance([PeriodInputs(0, self.period_ns, 1000.0, 20.0)], np.empty((1, width)))
        self.advance([PeriodInputs(k, (k + 1) * self.period_ns, 1000.0, 20.0) for k in (1, 2)],
                     np.empty((2, width)))
        self.simulator.restart(0.0)

    def advance(self, periods, rows):
        """rows[i] = the state at the end of periods[i] (PeriodInputs), several periods in one
        compiled call; raises period_protocol.Divergence."""
        if len(periods) == 1:            # a call per period costs less than a batch of one
            advance_period(self.simulator, periods[0], rows[0])
        else:
            advance_periods(self.simulator, periods, rows)

    # ---- inputs -------------------------------------------------------------------------
    def subscribe_clamp_load(self):
        self.clamp_load_subscription = self.create_suite_subscription(
            ClampLoad, 'clamp_load', self.clamp_load_callback, SUITE_QOS)

    def clamp_load_callback(self, data):
        self.clamp_load_received += 1
        try:
            command = cdr.read_clamp_load(data)
        except cdr.CdrError as error:
            self.malformed += 1
            self.warn_throttled(f'clamp_load bytes rejected: {error}')
            return
        if self.time_mode == 'lockstep':
            reaction = self.coupling.offer_clamp_load(command.stamp_ns, command.clamp_load,
                                                      command.source_id, *command[4:])
        else:
            reaction = self.offer_realtime_command(command)
        if reaction in Reaction.TAKEN:
            self.last_source = command.source_id
        elif reaction is not None:
            self.warn_throttled(self.guard.last_message + self.clock_hint(command.stamp_ns))
        if self.time_mode == 'lockstep':
            self.advance_lockstep()

    def offer_realtime_command(self, command):
        """Realtime: the first command of the accepted source fixes t = 0: on its grid (its
        stamp plus whole periods), at the first grid point not yet past, so the run starts
        on the controller's period grid and not behind the wall clock."""
        now = time.monotonic_ns()
        if self.phase == 'controller' and self.accepts_source(command.source_id):
            behind = self.system_now_ns() - command.stamp_ns
            if abs(behind) <= self.guard.settings.future_tolerance_s * NS_PER_S:
                origin = command.stamp_ns + -(-max(behind, 0) // self.period_ns) * self.period_ns
                self.start_realtime(origin, f'the grid of the first clamp_load of '
                                            f'{command.source_id!r}')
        if self.phase != 'running':     # not started: judged against the system clock
            return self.guard.offer(0, command.stamp_ns - self.system_now_ns(),
                                    command.clamp_load, command.source_id, *command[4:])
        return self.coupling.offer_clamp_load(command.stamp_ns - self.origin_ns,
                                              command.clamp_load, command.source_id, now,
                                              *command[4:])

    def accepts_source(self, source_id):
        accepted = self.guard.settings.accepted_source_id
        return not accepted or source_id == accepted

    def clock_hint(self, stamp_ns):
        """A hint when a rejected stamp is far from this node's time base."""
        if self.time_mode != 'realtime' or abs(stamp_ns - self.system_now_ns()) < FOREIGN_CLOCK_NS:
            return ''
        return (' (realtime stamps are this machine\'s system clock: stamp with your node\'s '
                'get_clock().now() and without use_sim_time)')

    def clutch_temperatures_callback(self, data):
        try:
            reading = cdr.read_clutch_temperatures(data)
        except cdr.CdrError as error:
            self.malformed += 1
            self.warn_throttled(f'clutch_temperatures bytes rejected: {error}')
            return
        temperature = reading.values[0]
        returns = self.coupling.temperature_counts['returns']
        if self.time_mode == 'lockstep':
            problem = self.coupling.offer_temperature(reading.stamp_ns, temperature)
        else:
            problem = self.coupling.offer_temperature(temperature, time.monotonic_ns())
        if problem and problem != 'stale':
            self.warn_throttled(f'clutch_temperatures stamped {reading.stamp_ns / NS_PER_S!r} s '
                                f'(disc {temperature!r} degC) dropped ({problem})')
        if self.coupling.temperature_counts['returns'] > returns:
            back = self.coupling.last_return
            self.last_thermal_return = (f't = {self.coupling.t_ns() / NS_PER_S!r} s: disc '
                                        f'{back.now_C!r} degC (before the loss {back.before_C!r} degC)')
            self.get_logger().warn(f'clutch_temperatures again after the thermal node was lost '
                                   f'(restarted?) at {self.last_thermal_return}; thermal coupling '
                                   'restored, following its temperatures')
        if self.time_mode == 'lockstep':
            self.advance_lockstep()

    # ---- start --------------------------------------------------------------------------
    def system_now_ns(self):
        return time.time_ns()

    def output_publishers(self):
        return [pub for pub in (self.state_publisher, self.contact_publisher, self.clock_publisher)
                if pub is not None]

    def missing_peers(self):
        """lockstep: the input peers not there yet."""
        missing = []
        if self.clamp_load_subscription.get_publisher_count() < 1:
            missing.append('a clamp_load publisher (profile_player or your controller)')
        if self.coupling.settings.thermal_coupling:
            if self.temperatures_subscription.get_publisher_count() < 1:
                missing.append('a clutch_temperatures publisher (thermal_node; or set '
                               'thermal_coupling:=false)')
            if self.contact_publisher.get_subscription_count() < 1:
                missing.append('a clutch_contact subscriber (thermal_node)')
        return missing

    def held_for_start_settle(self, condition):
        """True once condition has held for start_settle_s."""
        return self.start_gate.held(condition, self.get_parameter('start_settle_s').value)

    def start_timer_callback(self):
        """The start sequence of the module doc, one condition at a time."""
        now = time.monotonic_ns()
        waited_s = (now - self.phase_since_ns) / NS_PER_S
        if self.phase == 'matching':
            if self.time_mode == 'lockstep':
                self.lockstep_start_check(waited_s)
            else:
                self.realtime_match_check(waited_s)
        elif self.phase == 'controller':
            limit_s = self.get_parameter('controller_wait_s').value
            if waited_s >= limit_s:
                if limit_s > 0:
                    self.get_logger().warn(
                        f'no clamp_load from {self.guard.settings.accepted_source_id or "any source"!r} '
                        f'within controller_wait_s = {limit_s} s; starting with the clutch open')
                self.start_realtime(self.system_now_ns(), 'controller_wait_s')

    def realtime_match_check(self, waited_s):
        subscribed = self.start_gate.subscribed()
        unmatched = self.start_gate.unmatched()
        timed_out = waited_s >= self.get_parameter('start_wait_s').value
        if self.held_for_start_settle(subscribed and not unmatched) or timed_out:
            if timed_out and (unmatched or not subscribed):
                self.get_logger().warn(f"realtime: {', '.join(unmatched) or 'no output subscriber'} "
                                       f'after start_wait_s; starting anyway')
            self.subscribe_clamp_load()
            self.phase, self.phase_since_ns = 'controller', time.monotonic_ns()
            if self.get_parameter('controller_wait_s').value > 0:
                self.get_logger().info(
                    f'realtime: waiting for the first clamp_load of '
                    f'{self.guard.settings.accepted_source_id or "any source"!r} (its stamp is t = 0)')

    def start_realtime(self, origin_ns, why):
        """t = 0 is origin_ns on the system clock: publish the initial state, start ticking."""
        self.origin_ns = origin_ns
        self.phase = 'running'
        self.destroy_timer(self.start_timer)
        wall_now, system_now = time.monotonic_ns(), self.system_now_ns()
        self.coupling.start(wall_now - (system_now - origin_ns))
        self.publish_row(self.row, origin_ns)
        self.get_logger().info(f'realtime: t = 0 at {origin_ns / NS_PER_S:.6f} s system time '
                               f'({why})')

    def lockstep_start_check(self, waited_s):
        missing = self.missing_peers()
        unmatched = [] if missing else self.start_gate.unmatched()
        timed_out = waited_s > self.get_parameter('peer_timeout_s').value
        if self.held_for_start_settle(not missing and (not unmatched or timed_out)):
            if unmatched:
                self.get_logger().warn(f"lockstep: {', '.join(unmatched)} after peer_timeout_s; "
                                       'starting anyway')
            self.get_logger().info('lockstep: peers matched, publishing the initial state at t = 0')
            self.phase = 'running'
            self.destroy_timer(self.start_timer)
            self.publish_row(self.row, 0)
            self.coupling.start(time.monotonic_ns())
            self.publish_clock(0)
            self.advance_lockstep()
        elif missing and timed_out:
            self.stop(1, f"lockstep: no {' and no '.join(missing)} after peer_timeout_s = "
                         f"{self.get_parameter('peer_timeout_s').value} s")

    # ---- stepping -----------------------------------------------------------------------
    def publish_row(self, row, stamp_ns):
        state, contact = self.writers.messages(row, stamp_ns)
        self.state_publisher.publish(state)
        self.contact_publisher.publish(contact)

    def compute(self, periods):
        """Advance consecutive periods (a list of PeriodInputs; several in one compiled call)
        and publish their samples; False when the run has ended (duration reached, or a
        divergence: then the last finite sample is the last published)."""
        rows = np.empty((len(periods), self.row.size))
        try:
            self.advance(periods, rows)
        except Divergence as error:
            self.publish_rows(periods[:error.period_index], rows)
            self.stop(1, f'divergence: {error}; integration stopped, last finite state at '
                         f'{float(self.row[kernel.R_T])!r} s')
            return False
        self.publish_rows(periods, rows)
        if self.duration_ns and periods[-1].t_end_ns >= self.duration_ns:
            self.stop(0, '')
            return False
        return True

    def publish_rows(self, periods, rows):
        realtime_mode = self.time_mode == 'realtime'
        for inputs, row in zip(periods, rows):
            self.row = row
            self.publish_row(row, self.origin_ns + inputs.t_end_ns)
            if realtime_mode:
                self.coupling.published(time.monotonic_ns())

    def deadline_ns(self):
        if self.time_mode != 'realtime' or self.done:
            return None
        return self.coupling.deadline_ns()

    def deadline_callback(self, now_ns):
        """realtime: compute the periods due by now (one, or a bounded catch-up in one
        compiled call, their inputs those each period would have had one by one)."""
        due = self.coupling.due_periods(now_ns)
        if due:
            self.compute([self.coupling.next_period(now_ns) for _ in range(due)])

    def advance_lockstep(self):
        """Compute every period whose inputs are held, a thermal coupling block (or what of
        it is held) in one compiled call; /clock = the time reached at each block's start
        and at the end (the same messages every run)."""
        if self.phase != 'running' or self.done:
            return
        while True:
            block = []
            while (inputs := self.coupling.next_period(time.monotonic_ns())) is not None:
                block.append(inputs)
                if self.coupling.at_block_start() or (
                        self.duration_ns and inputs.t_end_ns >= self.duration_ns):
                    break
            if not block:
                return
            running = self.compute(block)
            if self.exit_code == 0 and (self.coupling.at_block_start() or not running):
                self.publish_clock(self.coupling.t_ns())
            if not running:
                return

    def publish_clock(self, t_ns):
        self.last_clock = cdr.write_clock(t_ns)
        self.clock_publisher.publish(self.last_clock)

    def lockstep_watchdog_timer_callback(self):
        """lockstep: repeat /clock while clamp_load is missing; give up on a silent thermal node."""
        if self.phase != 'running' or self.done:
            return
        now = time.monotonic_ns()
        repeat_ns = CLOCK_REPEAT_S * NS_PER_S
        if (self.coupling.waiting_for_clamp_load_since(now) > repeat_ns
                and now - self.last_clock_repeat_ns > repeat_ns):
            self.clock_publisher.publish(self.last_clock)   # the same time, not a new one
            self.last_clock_repeat_ns = now
        if self.coupling.thermal_wait_expired(now):
            self.get_logger().warn(
                f'lockstep: no clutch_temperatures stamped {self.coupling.t_ns() / NS_PER_S!r} s '
                f"after thermal_wait_timeout_s = {self.get_parameter('thermal_wait_timeout_s').value} s;"
                ' going on without the thermal node')
            self.advance_lockstep()

    def stop(self, exit_code, error_message):
        self.error_message = error_message
        self.end(exit_code)
        if error_message:
            self.get_logger().error(error_message)
        else:
            self.get_logger().info(f'duration reached at t = {float(self.row[kernel.R_T])!r} s')
        self.diagnostics_timer_callback()

    def finish(self, reason):
        """At the end of the run: wait (at most FLUSH_S in all) until the subscribers have
        acknowledged what was published, so that a lost sample can still be resent."""
        if reason == 'done':
            deadline = time.monotonic_ns() + FLUSH_S * NS_PER_S
            for publisher in self.output_publishers():
                left_ns = max(0, deadline - time.monotonic_ns())
                publisher.wait_for_all_acked(Duration(nanoseconds=left_ns))
        self.diagnostics_timer_callback()

    # ---- diagnostics --------------------------------------------------------------------
    def waiting_text(self):
        if self.phase == 'matching':
            return 'peers (see log)' if self.time_mode == 'lockstep' else 'output subscribers'
        if self.phase == 'controller':
            return f'the first clamp_load of {self.guard.settings.accepted_source_id or "any source"!r}'
        if self.time_mode == 'lockstep' and not self.done:
            return self.coupling.waiting_for()
        return ''

    def diagnostics_timer_callback(self):
        status = DiagnosticStatus(name=f'{self.get_fully_qualified_name()}: driveline',
                                  hardware_id='clutch_dynamics')
        guard, coupling = self.guard, self.coupling
        counts = guard.counts
        rejected = sum(guard.rejected.values())
        realtime_mode = self.time_mode == 'realtime'
        figures = coupling.timing.window() if realtime_mode else {}
        waiting = self.waiting_text()
        lost = not realtime_mode and coupling.thermal_lost_at_ns is not None
        status.level, status.message = DiagnosticStatus.OK, 'running'
        if self.error_message:
            status.level, status.message = DiagnosticStatus.ERROR, self.error_message
        elif guard.ramping:
            status.level = DiagnosticStatus.WARN
            status.message = (f'no clamp_load for more than input_timeout_s: ramping to '
                              f'{guard.settings.safe_clamp_load_N} N, throttle closed')
        elif rejected or counts[Reaction.CLAMPED] or self.malformed:
            status.level = DiagnosticStatus.WARN
            status.message = f'clamp_load input problems: {guard.last_message}'
        elif realtime_mode and coupling.timing.late_periods:
            status.level = DiagnosticStatus.WARN
            status.message = (f'{coupling.timing.late_periods} late periods, '
                              f'{coupling.timing.overruns} overruns')
        elif lost:
            status.level = DiagnosticStatus.WARN
            status.message = (f'lockstep: thermal_node lost at t = {coupling.thermal_lost_at_ns / NS_PER_S!r}'
                              f' s; lining temperature {coupling.temperature_source}')
        elif waiting:
            status.message = f'waiting for {waiting}'
        if (realtime_mode and status.level == DiagnosticStatus.OK
                and coupling.temperature_source.startswith('default')):
            status.message = f'running; lining temperature: {coupling.temperature_source}'
        row = self.row
        if self.done and not self.error_message:
            status.message = f'finished at t = {float(row[kernel.R_T])!r} s; {status.message}'
        v0 = kernel.R_SCALARS + len(self.simulator.names)
        values = {
            'time_mode': self.time_mode, 't [s]': repr(float(row[kernel.R_T])),
            'periods': str(coupling.k), 'period [ms]': str(self.period_ns / 1e6),
            'thermal coupling [periods]': str(coupling.settings.coupling_periods),
            'time origin [ns]': str(self.origin_ns),
            'friction mode': FrictionMode(int(row[kernel.R_MODE])).name,
            'clamp load in use [N]': repr(float(row[kernel.R_CLAMP])),
            'lining temperature [degC]': repr(float(row[kernel.R_TEMPERATURE])),
            'temperature source': coupling.temperature_source,
            'accepted source': guard.settings.accepted_source_id or '(any)',
            'current source': self.last_source,
            'silence ramp active': str(guard.ramping),
            'last input problem': guard.last_message,
            'engine speed [rad/s]': repr(float(row[v0])),
            'vehicle speed [m/s]': repr(float(row[kernel.R_VEHICLE_SPEED])),
        }
        values.update({f'clamp_load {name}': str(n) for name, n in counts.items()})
        values['clamp_load received'] = str(self.clamp_load_received)
        values['clamp_load malformed'] = str(self.malformed)
        # more commands than periods: all but the newest per period never take effect
        values['clamp_load excess over periods'] = str(max(0, self.clamp_load_received - coupling.k))
        values.update({f'clutch_temperatures {name}': str(n)
                       for name, n in coupling.temperature_counts.items()})
        values['last thermal return'] = self.last_thermal_return
        if realtime_mode:
            now = time.monotonic_ns()
            values.update({'clamp_load silences': str(guard.silences),
                           'longest clamp_load silence [s]':
                               f'{guard.longest_silence_ns(coupling.now_ns(now)) / NS_PER_S:.3f}'})
            values.update({'overruns': str(coupling.timing.overruns),
                           'late periods': str(coupling.timing.late_periods),
                           'max lag [periods]': str(coupling.timing.max_lag_periods),
                           'lag now [periods]': str(coupling.lag_now_periods(now))})
            values.update({name: f'{value:.3f}' for name, value in figures.items()})
        else:
            values['clutch_temperatures pending'] = str(len(coupling.temperatures))
            values['waiting for'] = waiting
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        stamp = (self.system_now_ns() if realtime_mode else coupling.t_ns())
        array.header.stamp.sec, array.header.stamp.nanosec = split_ns(stamp)
        self.diagnostics_publisher.publish(array)


def main(args=None):
    return run_nodes([DynamicsNode], args, prog='dynamics_node', description=__doc__,
                     epilog='example: dynamics_node --ros-args -p lining:=worn -p time_mode:=lockstep')


if __name__ == '__main__':
    sys.exit(main())
