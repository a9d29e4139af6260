"""dynamics_node: the stick-slip driveline of Gkinis et al. (2019) as a ROS 2 node.

Subscribes ``clamp_load`` (clutch_msgs/ClampLoad, validated by clutch_dynamics.input_guard)
and ``clutch_temperatures`` (clutch_msgs/ClutchTemperatures, disc_temperature -> mu(T));
publishes ``driveline_state`` (DrivelineState), ``clutch_contact`` (ClutchContact) every
period, ``/clock`` (simulated time, from 0; the node owns it in both modes) and
``/diagnostics`` (1 Hz wall clock).

time_mode realtime: after waiting (at most start_wait_s) for subscribers of the outputs to
match, and start_settle_s more for their side of the match, a wall-clock timer; each tick advances the model by one period with the
latest accepted clamp load held; periods that fall behind the wall clock are caught up (at
most 1 + max_catch_up_periods per tick) and counted as overruns.
time_mode lockstep (docs/architecture.md): once the input peers are matched and every
subscriber of the outputs the graph knows of has matched (at most peer_timeout_s), and
start_settle_s more, publish the initial state; then publish /clock = t_k, wait for a clamp_load
stamped >= t_k (use the newest stamped <= t_k) and, with thermal_coupling, the
clutch_temperatures stamped t_k; then advance and publish the sample stamped t_k+1.
Deterministic: equal to DrivelineSimulator.advance called in a plain loop.
A thermal node that stops answering does not stall lockstep forever: after
thermal_wait_timeout_s (wall clock) without the temperatures of a period the node goes on
without them (WARN on /diagnostics), holding the last disc temperature received for
temperature_timeout_s of simulated time, then default_lining_temperature_C; the first
clutch_temperatures that arrives again restores the coupling. Without clamp_load lockstep
waits (simulated time stops), says so on /diagnostics and repeats /clock = t_k every
CLOCK_REPEAT_S of waiting, so that a restarted (or late-matched) profile player, which
publishes ahead of /clock, picks the run up again.
"""
import argparse
import math
import signal
import sys
import time

import rclpy
from clutch_msgs.msg import ClampLoad, ClutchContact, ClutchTemperatures, DrivelineState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSCompatibility, qos_check_compatible
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg

from clutch_dynamics.dynamics_ros import (LOCKSTEP_QOS, NS_PER_S, clutch_contact_msg,
                                          driveline_state_msg, stamp_ns, time_msg)
from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings, Reaction
from clutch_dynamics.parameters import load_parameters
from clutch_dynamics.realtime_stats import PeriodTiming
from clutch_dynamics.simulator import DrivelineSimulator

TIME_MODES = ('realtime', 'lockstep')
CLOCK_REPEAT_S = 0.5     # lockstep: repeat /clock this often [s, wall] while clamp_load is missing
#: at most one WARN line per this interval [ns, wall] for rejected input (a flood must not
#: flood the log; rclpy's throttle_duration_sec is not used because it inspects the caller's
#: frame on every call, which under a 10 kHz flood cost 40 % of the node's CPU)
WARN_INTERVAL_NS = 1_000_000_000
#: physics overrides exposed as ROS parameters (DrivelineParameters fields); their defaults
#: are the values of parameters_file
PHYSICS_PARAMETERS = {
    'engine_mean_torque_Nm': ('Mean engine torque T_m [N m] (Eq. 29)', -2000.0, 2000.0),
    'initial_engine_speed_rad_s': ('Engine speed at clutch actuation [rad/s]', 0.0, 1000.0),
    'max_clamp_load_N': ('Largest clamp load [N]; larger commands are clamped to it', 1.0, 1e6),
    'vehicle_mass_kg': ('Vehicle mass m_v [kg] (Eq. 26)', 1.0, 1e5),
    'grade_rad': ('Road grade delta [rad] (Eq. 27)', -0.5, 0.5),
    'step_s': ('Inner integration step [s]; at most the period (RK4 is stable below about '
               '96 us, dop853 below about 220 us)', 1e-7, 1.0),
}
GUARD_PARAMETERS = ('accepted_source_id', 'stale_timeout_s', 'future_tolerance_s',
                    'input_timeout_s', 'safe_clamp_load_N', 'safe_ramp_rate_N_s')


class DynamicsNodeConfigError(Exception):
    """Parameters the node cannot start with (the message is for the user)."""


def _float_range(description, low, high, read_only=True):
    return ParameterDescriptor(description=description, read_only=read_only, floating_point_range=[
        FloatingPointRange(from_value=low, to_value=high, step=0.0)])


class DynamicsNode(Node):
    """Thin adapter: clamp_load / clutch_temperatures -> DrivelineSimulator -> samples."""

    def __init__(self, **node_kwargs):
        super().__init__('dynamics_node', **node_kwargs)
        self.declare_all_parameters()
        p = {name: param.value for name, param in self._parameters.items()}
        self.time_mode = p['time_mode']
        if self.time_mode not in TIME_MODES:
            raise DynamicsNodeConfigError(f'time_mode must be one of {TIME_MODES}, got {self.time_mode!r}')
        self.period_ns = round(NS_PER_S / p['publish_rate_hz'])
        if abs(self.period_ns * p['publish_rate_hz'] - NS_PER_S) > 1e-3:
            raise DynamicsNodeConfigError(
                f"publish_rate_hz = {p['publish_rate_hz']} gives no whole number of nanoseconds per period")
        if p['step_s'] > self.period_ns / NS_PER_S:
            raise DynamicsNodeConfigError(f"step_s = {p['step_s']} s is longer than the period "
                                          f'{self.period_ns / NS_PER_S} s')
        self.duration_ns = round(p['duration_s'] * NS_PER_S)
        self.thermal_coupling = p['thermal_coupling'] and self.time_mode == 'lockstep'
        self.default_temperature_C = p['default_lining_temperature_C']
        try:
            self.simulator = DrivelineSimulator.from_config(
                p['topology_file'] or None, p['parameters_file'] or None, p['lining'],
                damping_model=p['damping_model'], integration_method=p['integration_method'],
                **{name: p[name] for name in PHYSICS_PARAMETERS})
            self.guard = ClampLoadGuard(self.guard_settings(p))
        except ValueError as error:       # ParameterError, TopologyError, LiningError, guard
            raise DynamicsNodeConfigError(str(error)) from None
        self.get_logger().info('compiling the driveline kernel (numba; cached on disk after '
                               'the first run, which can take 10 s or more) ...')
        self.compile_kernel()
        self.add_on_set_parameters_callback(self.parameters_callback)

        self.k = 0                          # periods done; simulated time t_k = k * period_ns
        self.sample = self.simulator.sample()
        self.done = False
        self.exit_code = 0
        self.error_message = ''
        self.last_source = ''
        self.clamp_load_received = 0        # every clamp_load delivered (flood accounting)
        self.temperature_counts = dict.fromkeys(
            ('received', 'rejected', 'stale', 'future', 'off_grid', 'wait_timeouts'), 0)
        self.temperatures_by_stamp = {}     # lockstep: stamp_ns -> disc temperature [degC]
        self.last_temperature = None        # realtime: (disc temperature [degC], wall ns)
        self.lockstep_last_temperature = None   # lockstep: (disc temperature [degC], stamp ns)
        self.thermal_lost_at_ns = None      # lockstep: t_k when the thermal wait timed out
        self.steady_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.timing = PeriodTiming(self.period_ns)
        self.start_wall_ns = None
        self.wait_since_ns = None           # lockstep: wall time the current wait began
        self.next_warn_ns, self.warnings_held_back = 0, 0   # warn_throttled: wall ns, count
        self.matched_since_ns = None        # wall ns since the start condition holds

        self.state_publisher = self.create_publisher(DrivelineState, 'driveline_state', LOCKSTEP_QOS)
        self.contact_publisher = self.create_publisher(ClutchContact, 'clutch_contact', LOCKSTEP_QOS)
        self.clock_publisher = (self.create_publisher(ClockMsg, '/clock', LOCKSTEP_QOS)
                                if p['publish_clock'] else None)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.clamp_load_subscription = self.create_subscription(
            ClampLoad, 'clamp_load', self.clamp_load_callback, LOCKSTEP_QOS)
        self.temperatures_subscription = self.create_subscription(
            ClutchTemperatures, 'clutch_temperatures', self.clutch_temperatures_callback, LOCKSTEP_QOS)
        self.diagnostics_timer = self.create_timer(1.0, self.diagnostics_timer_callback,
                                                   clock=self.steady_clock)
        if self.time_mode == 'realtime':
            self.start_deadline_ns = time.monotonic_ns() + round(
                (p['start_wait_s'] + p['start_settle_s']) * NS_PER_S)
            self.start_timer = self.create_timer(0.02, self.start_timer_callback,
                                                 clock=self.steady_clock)
        else:
            self.peer_deadline_ns = time.monotonic_ns() + round(p['peer_timeout_s'] * NS_PER_S)
            self.peers_timer = self.create_timer(0.05, self.peers_timer_callback,
                                                 clock=self.steady_clock)
            self.last_clock_repeat_ns = 0
            self.lockstep_watchdog_timer = self.create_timer(
                0.05, self.lockstep_watchdog_timer_callback, clock=self.steady_clock)
        self.get_logger().info(
            f"ready: {self.time_mode}, lining {p['lining']!r}, {len(self.simulator.names)} "
            f"coordinates, period {self.period_ns / 1e6} ms, {p['integration_method']} step {p['step_s']} s, "
            f"thermal coupling {'on' if self.thermal_coupling else 'off'}, accepting clamp_load "
            f"from {self.guard.settings.accepted_source_id or 'any source'!r}")

    # ---- parameters -------------------------------------------------------------------
    def declare_all_parameters(self):
        ro = dict(read_only=True)
        self.declare_parameter('lining', 'new', ParameterDescriptor(
            description="Lining: 'new' / 'worn' (Table 1) or the path of a CSV table "
                        '(temperature_C,sliding_speed_m_s,mu)', **ro))
        self.declare_parameter('topology_file', '', ParameterDescriptor(
            description="Driveline topology YAML; '' = the paper's powertrain", **ro))
        self.declare_parameter('parameters_file', '', ParameterDescriptor(
            description="Driveline parameter YAML; '' = the paper's (gkinis2019_parameters.yaml)", **ro))
        self.declare_parameter('time_mode', 'realtime', ParameterDescriptor(
            description='realtime: step on the wall clock (HIL); lockstep: advance a period '
                        'only when its input has arrived (deterministic)', **ro))
        self.declare_parameter('publish_rate_hz', 1000.0, _float_range(
            'Periods per second of simulated time [Hz]; the period is the time grid', 1.0, 100000.0))
        self.declare_parameter('duration_s', 0.0, _float_range(
            'Simulated time to run [s], then publish the final state and exit 0; 0 = until stopped',
            0.0, 1e9))
        self.declare_parameter('thermal_coupling', True, ParameterDescriptor(
            description='lockstep: wait for the clutch_temperatures stamped t_k of every period '
                        '(off: the lining stays at default_lining_temperature_C); realtime: unused', **ro))
        self.declare_parameter('publish_clock', True, ParameterDescriptor(
            description='Publish /clock (simulated time from 0, once per period)', **ro))
        self.declare_parameter('default_lining_temperature_C', 20.0, _float_range(
            'Lining temperature for mu(T) [degC] until clutch_temperatures arrive, or after '
            'temperature_timeout_s of silence', -60.0, 400.0))
        self.declare_parameter('temperature_timeout_s', 0.5, _float_range(
            'realtime: use the default lining temperature after this silence [s] of '
            'clutch_temperatures (lockstep: of simulated time, once thermal_wait_timeout_s '
            'has expired)', 1e-3, 3600.0, read_only=False))
        self.declare_parameter('thermal_wait_timeout_s', 2.0, _float_range(
            'lockstep: wait at most this long [s, wall clock] for the clutch_temperatures of a '
            'period, then go on without the thermal node (held / default temperature) until it '
            'answers again', 1e-3, 3600.0, read_only=False))
        self.declare_parameter('max_catch_up_periods', 10, ParameterDescriptor(
            description='realtime: extra periods computed per tick when behind the wall clock',
            read_only=False, integer_range=[IntegerRange(from_value=0, to_value=1000, step=1)]))
        self.declare_parameter('peer_timeout_s', 30.0, _float_range(
            'lockstep: how long to wait for the clamp_load publisher (and the thermal node) [s]',
            0.1, 3600.0))
        self.declare_parameter('start_wait_s', 1.0, _float_range(
            'realtime: before the first period wait at most this long [s, wall clock] until '
            'driveline_state and clutch_contact have a subscriber and every subscriber the '
            'graph knows of is matched (a recorder started first misses nothing); 0 = start '
            'at once', 0.0, 60.0))
        self.declare_parameter('start_settle_s', 0.5, _float_range(
            'once every subscriber (and, lockstep, every peer) has matched, wait this long more '
            "before t = 0 [s, wall clock]: the subscriber's side of a DDS match can lag the "
            "publisher's while a suite starts, and what is sent meanwhile is lost to it",
            0.0, 10.0))
        self.declare_parameter('accepted_source_id', 'profile_player', ParameterDescriptor(
            description="ClampLoad.source_id taken; others are ignored and reported; '' = any. "
                        'Change at run time to hand control over'))
        self.declare_parameter('stale_timeout_s', 1.0, _float_range(
            'clamp_load stamped more than this before simulated time is rejected [s]',
            1e-6, 1e6, read_only=False))
        self.declare_parameter('future_tolerance_s', 1.0, _float_range(
            'clamp_load stamped more than this after simulated time is rejected [s] (>= the '
            "player's look-ahead)", 1e-6, 1e6, read_only=False))
        self.declare_parameter('input_timeout_s', 0.1, _float_range(
            'realtime: after this silence [s] of clamp_load, ramp to safe_clamp_load_N',
            1e-3, 1e6, read_only=False))
        self.declare_parameter('safe_clamp_load_N', 0.0, _float_range(
            'Clamp load [N] ramped to on silence (0 = open the clutch)', 0.0, 1e6, read_only=False))
        self.declare_parameter('safe_ramp_rate_N_s', 20000.0, _float_range(
            'Rate of the silence ramp [N/s]', 1e-3, 1e9, read_only=False))
        try:
            physics = load_parameters(self.get_parameter('parameters_file').value or None)
        except ValueError as error:
            raise DynamicsNodeConfigError(str(error)) from None
        for name, (description, low, high) in PHYSICS_PARAMETERS.items():
            self.declare_parameter(name, float(getattr(physics, name)), _float_range(
                f"{description}; default from parameters_file", low, high))
        self.declare_parameter('damping_model', physics.damping_model, ParameterDescriptor(
            description="'printed' (Table A3 c) or 'proportional' (c = beta k, Eqs. 21-23); "
                        'default from parameters_file', read_only=True))
        self.declare_parameter('integration_method', physics.integration_method, ParameterDescriptor(
            description="'dop853' (8th order, fixed step) or 'rk4' (the paper's, Section 5); "
                        'default from parameters_file', read_only=True))

    def guard_settings(self, values):
        return GuardSettings(
            max_clamp_load_N=values['max_clamp_load_N'],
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
        return SetParametersResult(successful=True)

    def compile_kernel(self):
        """Run one period on a throwaway copy so numba compiles before timing starts."""
        scratch = DrivelineSimulator(self.simulator.topology, self.simulator.params,
                                     self.simulator.lining)
        scratch.advance(self.period_ns / NS_PER_S, 1000.0, self.default_temperature_C)

    # ---- inputs -------------------------------------------------------------------------
    def now_ns(self):
        """Simulated time t_k [ns] of the period about to be computed."""
        return self.k * self.period_ns

    def clamp_load_callback(self, msg):
        self.clamp_load_received += 1
        reaction = self.guard.offer(self.now_ns(), stamp_ns(msg.header), msg.clamp_load, msg.source_id)
        if reaction in Reaction.TAKEN:
            self.last_source = msg.source_id
        else:
            self.warn_throttled(self.guard.last_message)
        if self.time_mode == 'lockstep':
            self.advance_lockstep()

    def clutch_temperatures_callback(self, msg):
        self.temperature_counts['received'] += 1
        temperature = msg.disc_temperature
        if self.thermal_coupling and math.isfinite(temperature):
            self.lockstep_last_temperature = (temperature, stamp_ns(msg.header))
            if self.thermal_lost_at_ns is not None:
                self.get_logger().info(f'lockstep: clutch_temperatures again at t = '
                                       f'{self.now_ns() / NS_PER_S!r} s; thermal coupling restored')
                self.thermal_lost_at_ns = None
        if not math.isfinite(temperature):
            self.temperature_counts['rejected'] += 1
            self.warn_throttled(f'clutch_temperatures disc_temperature {temperature!r} rejected')
            if not self.thermal_coupling:
                return
            temperature = self.lockstep_temperature_fallback()   # do not stall lockstep
        if self.thermal_coupling:
            stamp = stamp_ns(msg.header)
            problem = self.lockstep_stamp_problem(stamp)
            if problem:
                self.temperature_counts[problem] += 1
                if problem != 'stale':
                    self.warn_throttled(f'clutch_temperatures stamped {stamp / NS_PER_S!r} s '
                                        f'dropped ({problem})')
                return
            self.temperatures_by_stamp[stamp] = temperature
            self.advance_lockstep()
        else:
            self.last_temperature = (temperature, time.monotonic_ns())

    def warn_throttled(self, text):
        """WARN at most once per WARN_INTERVAL_NS; the lines held back are counted in the next."""
        now = time.monotonic_ns()
        if now < self.next_warn_ns:
            self.warnings_held_back += 1
            return
        if self.warnings_held_back:
            text += f' ({self.warnings_held_back} more rejections since the last warning)'
        self.get_logger().warn(text)
        self.next_warn_ns, self.warnings_held_back = now + WARN_INTERVAL_NS, 0

    def lockstep_stamp_problem(self, stamp):
        """Why a clutch_temperatures stamp cannot be kept for a later period ('' = keep).
        Only grid stamps in [t_k, t_k + future_tolerance_s] are kept, which bounds
        temperatures_by_stamp to future_tolerance_s / period + 1 entries."""
        if stamp < self.now_ns():
            return 'stale'
        if stamp - self.now_ns() > self.guard.settings.future_tolerance_s * NS_PER_S:
            return 'future'
        if stamp % self.period_ns:
            return 'off_grid'
        return ''

    def lockstep_temperature_fallback(self):
        return self.sample.lining_temperature if self.k > 0 else self.default_temperature_C

    def lockstep_lost_temperature(self):
        """(lining temperature [degC], source) while the thermal node is not answering."""
        timeout_s = self.get_parameter('temperature_timeout_s').value
        if self.lockstep_last_temperature is not None:
            temperature, stamp = self.lockstep_last_temperature
            if self.now_ns() - stamp <= timeout_s * NS_PER_S:
                return temperature, (f'held from clutch_temperatures stamped {stamp / NS_PER_S!r} s '
                                     '(thermal_node not answering)')
        return self.default_temperature_C, (f'default (thermal_node not answering, no clutch_'
                                            f'temperatures for > {timeout_s} s of simulated time)')

    def realtime_temperature(self):
        """(lining temperature [degC], where it comes from) for the next realtime period."""
        if self.last_temperature is None:
            return self.default_temperature_C, 'default (no clutch_temperatures yet)'
        temperature, received_ns = self.last_temperature
        timeout_s = self.get_parameter('temperature_timeout_s').value
        if time.monotonic_ns() - received_ns > timeout_s * NS_PER_S:
            return self.default_temperature_C, f'default (clutch_temperatures silent > {timeout_s} s)'
        return temperature, 'clutch_temperatures'

    # ---- stepping -----------------------------------------------------------------------
    def publish_sample(self, sample, stamp):
        self.state_publisher.publish(driveline_state_msg(sample, stamp))
        self.contact_publisher.publish(clutch_contact_msg(sample, stamp))
        if self.clock_publisher is not None:
            self.clock_publisher.publish(ClockMsg(clock=time_msg(stamp)))

    def step(self, clamp_load_N, lining_temperature_C):
        """Advance one period, publish the sample stamped t_k+1; stop on divergence or at the end."""
        t_end_ns = (self.k + 1) * self.period_ns
        sample = self.simulator.advance(t_end_ns / NS_PER_S, clamp_load_N, lining_temperature_C)
        if not sample_is_finite(sample):
            self.stop(1, f'divergence: the model state became non-finite in the period ending at '
                         f'{t_end_ns / NS_PER_S!r} s (clamp load {clamp_load_N!r} N, step_s '
                         f'{self.simulator.step_s!r} s); integration stopped, last finite state '
                         f'at {self.sample.t!r} s')
            return
        self.k += 1
        self.sample = sample
        self.publish_sample(sample, t_end_ns)
        if self.duration_ns and t_end_ns >= self.duration_ns:
            self.stop(0, '')

    def stop(self, exit_code, error_message):
        self.done, self.exit_code, self.error_message = True, exit_code, error_message
        if error_message:
            self.get_logger().error(error_message)
        else:
            self.get_logger().info(f'duration reached at t = {self.sample.t!r} s')
        self.diagnostics_timer_callback()

    def output_publishers(self):
        return [publisher for publisher in (self.state_publisher, self.contact_publisher,
                                            self.clock_publisher) if publisher is not None]

    def unmatched_subscribers(self):
        """Topics of our outputs with a subscriber the graph knows of (QoS-compatible) that
        has not matched yet: a sample published now would not reach it."""
        unmatched = []
        for publisher in self.output_publishers():
            known = [info for info in self.get_subscriptions_info_by_topic(publisher.topic_name)
                     if qos_check_compatible(publisher.qos_profile, info.qos_profile)[0]
                     is not QoSCompatibility.ERROR]
            if publisher.get_subscription_count() < len(known):
                unmatched.append(publisher.topic_name)
        return unmatched

    def start_timer_callback(self):
        """realtime: start start_settle_s after the outputs have matched subscribers, or after
        start_wait_s."""
        subscribed = all(publisher.get_subscription_count() >= 1
                         for publisher in (self.state_publisher, self.contact_publisher))
        if (self.held_for_start_settle(subscribed and not self.unmatched_subscribers())
                or time.monotonic_ns() >= self.start_deadline_ns):
            self.destroy_timer(self.start_timer)
            self.start_timer = None
            self.start_realtime()

    def held_for_start_settle(self, condition):
        """True once ``condition`` (the start condition) has held for start_settle_s."""
        now = time.monotonic_ns()
        if not condition:
            self.matched_since_ns = None
            return False
        if self.matched_since_ns is None:
            self.matched_since_ns = now
        return now - self.matched_since_ns >= self.get_parameter('start_settle_s').value * NS_PER_S

    def start_realtime(self):
        self.publish_sample(self.sample, 0)
        self.start_wall_ns = time.monotonic_ns()
        self.step_timer = self.create_timer(self.period_ns / NS_PER_S, self.step_timer_callback,
                                            clock=self.steady_clock)

    def step_timer_callback(self):
        """realtime: compute the periods due by now (one, or a bounded catch-up)."""
        if self.done:
            return
        now = time.monotonic_ns()
        due = (now - self.start_wall_ns) // self.period_ns - self.k
        self.timing.tick(now, due)
        catch_up = self.get_parameter('max_catch_up_periods').value
        for _ in range(min(due, 1 + catch_up)):
            temperature, self.temperature_source = self.realtime_temperature()
            self.step(self.guard.command_at(self.now_ns()), temperature)
            if self.done or stop_requested:
                return
            self.timing.published(time.monotonic_ns() - self.start_wall_ns - self.now_ns())

    def peers_timer_callback(self):
        """lockstep: start start_settle_s after the input publishers (and the thermal node)
        and every known output subscriber are matched."""
        missing = []
        if self.clamp_load_subscription.get_publisher_count() < 1:
            missing.append('a clamp_load publisher (profile_player or your controller)')
        if self.thermal_coupling:
            if self.temperatures_subscription.get_publisher_count() < 1:
                missing.append('a clutch_temperatures publisher (thermal_node; or set '
                               'thermal_coupling:=false)')
            if self.contact_publisher.get_subscription_count() < 1:
                missing.append('a clutch_contact subscriber (thermal_node)')
        unmatched = [] if missing else self.unmatched_subscribers()
        timed_out = time.monotonic_ns() > self.peer_deadline_ns
        if self.held_for_start_settle(not missing and (not unmatched or timed_out)):
            self.destroy_timer(self.peers_timer)
            self.peers_timer = None
            if unmatched:
                self.get_logger().warn(f"lockstep: subscribers of {', '.join(unmatched)} not "
                                       f'matched after peer_timeout_s; they miss t = 0')
            self.get_logger().info('lockstep: peers matched, publishing the initial state at t = 0')
            self.publish_sample(self.sample, 0)
            self.wait_since_ns = time.monotonic_ns()
            self.advance_lockstep()
        elif missing and timed_out:
            self.stop(1, f"lockstep: no {' and no '.join(missing)} after peer_timeout_s = "
                         f"{self.get_parameter('peer_timeout_s').value} s")

    def lockstep_waiting_for(self):
        """What period k still needs ('' when it can be computed)."""
        t_k = self.now_ns()
        if not self.guard.holds_input_for(t_k):
            return f'clamp_load stamped >= {t_k / NS_PER_S!r} s'
        if self.waits_for_thermal() and t_k not in self.temperatures_by_stamp:
            return f'clutch_temperatures stamped {t_k / NS_PER_S!r} s'
        return ''

    def waits_for_thermal(self):
        return self.thermal_coupling and self.thermal_lost_at_ns is None

    def lockstep_watchdog_timer_callback(self):
        """lockstep: repeat /clock while clamp_load is missing; stop waiting for a thermal
        node that does not answer (see the module docstring)."""
        if self.wait_since_ns is None or self.done:
            return
        waiting = self.lockstep_waiting_for()
        now = time.monotonic_ns()
        repeat_ns = CLOCK_REPEAT_S * NS_PER_S
        if (waiting.startswith('clamp_load') and self.clock_publisher is not None
                and now - self.wait_since_ns > repeat_ns and now - self.last_clock_repeat_ns > repeat_ns):
            self.clock_publisher.publish(ClockMsg(clock=time_msg(self.now_ns())))
            self.last_clock_repeat_ns = now
        if not (self.waits_for_thermal() and waiting.startswith('clutch_temperatures')):
            return
        timeout_s = self.get_parameter('thermal_wait_timeout_s').value
        if now - self.wait_since_ns > timeout_s * NS_PER_S:
            self.temperature_counts['wait_timeouts'] += 1
            self.thermal_lost_at_ns = self.now_ns()
            self.get_logger().warn(
                f'lockstep: no clutch_temperatures stamped {self.now_ns() / NS_PER_S!r} s after '
                f'thermal_wait_timeout_s = {timeout_s} s; going on without the thermal node')
            self.advance_lockstep()

    def advance_lockstep(self):
        """Compute every period whose inputs are held (the coupled step of docs/architecture.md)."""
        if self.wait_since_ns is None:          # peers not matched yet: inputs are queued
            return
        while not self.done and not stop_requested and not self.lockstep_waiting_for():
            t_k = self.now_ns()
            if self.waits_for_thermal():
                temperature = self.temperatures_by_stamp.pop(t_k)
            elif self.thermal_coupling:
                temperature, self.temperature_source = self.lockstep_lost_temperature()
            else:
                temperature = self.default_temperature_C
            self.step(self.guard.held_at(t_k), temperature)
            self.wait_since_ns = time.monotonic_ns()
            self.prune_temperatures()

    def prune_temperatures(self):
        """Forget clutch_temperatures stamped before the current period (never used now)."""
        for stamp in [stamp for stamp in self.temperatures_by_stamp if stamp < self.now_ns()]:
            del self.temperatures_by_stamp[stamp]

    # ---- diagnostics --------------------------------------------------------------------
    def temperature_source_text(self):
        if self.time_mode == 'realtime':
            return getattr(self, 'temperature_source', 'default (no clutch_temperatures yet)')
        if self.thermal_coupling and self.thermal_lost_at_ns is not None:
            return getattr(self, 'temperature_source', 'default (thermal_node not answering)')
        if self.thermal_coupling:
            return 'clutch_temperatures stamped t_k (lockstep coupling)'
        return 'default (thermal_coupling off)'

    def diagnostics_timer_callback(self):
        status = DiagnosticStatus(name='dynamics_node: driveline', hardware_id='clutch_dynamics')
        guard = self.guard
        counts = guard.counts
        rejected = sum(guard.rejected.values())
        figures = self.timing.window() if self.time_mode == 'realtime' else {}
        waiting = ''
        if self.time_mode == 'lockstep' and not self.done:
            waiting = ('peers (see log)' if self.wait_since_ns is None
                       else self.lockstep_waiting_for())
        status.level, status.message = DiagnosticStatus.OK, 'running'
        if self.error_message:
            status.level, status.message = DiagnosticStatus.ERROR, self.error_message
        elif guard.ramping:
            status.level = DiagnosticStatus.WARN
            status.message = (f'no clamp_load for more than input_timeout_s: ramping to '
                              f'{guard.settings.safe_clamp_load_N} N')
        elif rejected or counts[Reaction.CLAMPED]:
            status.level = DiagnosticStatus.WARN
            status.message = f'clamp_load input problems: {guard.last_message}'
        elif self.time_mode == 'realtime' and self.timing.late_periods:
            status.level = DiagnosticStatus.WARN
            status.message = f'{self.timing.late_periods} late periods, {self.timing.overruns} overruns'
        elif self.thermal_lost_at_ns is not None:
            status.level = DiagnosticStatus.WARN
            status.message = (f'lockstep: thermal_node lost at t = {self.thermal_lost_at_ns / NS_PER_S!r}'
                              f' s; lining temperature {self.temperature_source_text()}')
        elif waiting:
            status.message = f'lockstep: waiting for {waiting}'
        if self.temperature_source_text().startswith('default') and self.time_mode == 'realtime' \
                and status.level == DiagnosticStatus.OK:
            status.message = f'running; lining temperature: {self.temperature_source_text()}'
        if self.done and not self.error_message:
            status.message = f'finished at t = {self.sample.t!r} s; {status.message}'
        sample = self.sample
        values = {
            'time_mode': self.time_mode, 't [s]': repr(sample.t), 'periods': str(self.k),
            'period [ms]': str(self.period_ns / 1e6), 'friction mode': sample.mode.name,
            'clamp load in use [N]': repr(sample.clamp_load),
            'lining temperature [degC]': repr(sample.lining_temperature),
            'temperature source': self.temperature_source_text(),
            'accepted source': guard.settings.accepted_source_id or '(any)',
            'current source': self.last_source,
            'silence ramp active': str(guard.ramping),
            'last input problem': guard.last_message,
            'engine speed [rad/s]': repr(float(sample.omega[0])),
            'vehicle speed [m/s]': repr(sample.vehicle_speed),
        }
        values.update({f'clamp_load {name}': str(n) for name, n in counts.items()})
        values['clamp_load received'] = str(self.clamp_load_received)
        # more commands than periods: all but the newest per period never take effect
        values['clamp_load excess over periods'] = str(max(0, self.clamp_load_received - self.k))
        values.update({f'clutch_temperatures {name}': str(n)
                       for name, n in self.temperature_counts.items()})
        values['clutch_temperatures pending'] = str(len(self.temperatures_by_stamp))
        if self.time_mode == 'realtime':
            values.update({'overruns': str(self.timing.overruns),
                           'late periods': str(self.timing.late_periods),
                           'max lag [periods]': str(self.timing.max_lag_periods),
                           'lag now [periods]': str(self.lag_now_periods())})
            values.update({name: f'{value:.3f}' for name, value in figures.items()})
        else:
            values['waiting for'] = waiting
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = time_msg(self.now_ns())
        self.diagnostics_publisher.publish(array)

    def lag_now_periods(self):
        """realtime: periods due and not computed, beyond the one whose tick is due right now
        (the 1 s diagnostics timer often runs just before a step tick: that is no lag; like
        late_periods, lag means more than one period behind the wall clock)."""
        if self.start_wall_ns is None:
            return 0
        due = (time.monotonic_ns() - self.start_wall_ns) // self.period_ns - self.k
        return max(0, due - 1)

    def flush(self, timeout_s=2.0):
        """Wait until subscribers have acknowledged what was published (exit after duration)."""
        for publisher in (self.state_publisher, self.contact_publisher, self.clock_publisher,
                          self.diagnostics_publisher):
            if publisher is not None:
                publisher.wait_for_all_acked(Duration(nanoseconds=round(timeout_s * NS_PER_S)))


def sample_is_finite(sample):
    """True when every number of a DynamicsSample is finite (the divergence guard)."""
    total = (float(sample.angle.sum()) + float(sample.omega.sum()) + float(sample.alpha.sum())
             + sample.engine_torque + sample.resistive_torque + sample.friction_torque
             + sample.friction_coefficient + sample.friction_power + sample.friction_work)
    return math.isfinite(total)


stop_requested = False


def request_stop(signum, frame):
    """SIGINT / SIGTERM: finish the period in progress, then leave the spin loop."""
    global stop_requested
    stop_requested = True


def parse_arguments(argv):
    """--help for a tool that is otherwise configured with ROS parameters."""
    parser = argparse.ArgumentParser(
        prog='dynamics_node', formatter_class=argparse.RawDescriptionHelpFormatter,
        description=__doc__,
        epilog='Parameters (--ros-args -p name:=value, or --params-file FILE; example file:\n'
               '  share/clutch_dynamics/config/dynamics.yaml): lining (new|worn|CSV),\n'
               '  topology_file, parameters_file, time_mode (realtime|lockstep), publish_rate_hz\n'
               '  (1000), duration_s (0 = until stopped), thermal_coupling (true),\n'
               '  publish_clock (true), default_lining_temperature_C (20), temperature_timeout_s\n'
               '  (0.5), thermal_wait_timeout_s (2, lockstep), max_catch_up_periods (10),\n'
               '  peer_timeout_s (30), start_wait_s (1, realtime), start_settle_s (0.5),\n'
               '  accepted_source_id\n'
               "  (profile_player; '' = any), stale_timeout_s (1), future_tolerance_s (1),\n"
               '  input_timeout_s (0.1), safe_clamp_load_N (0), safe_ramp_rate_N_s (20000),\n'
               '  engine_mean_torque_Nm, initial_engine_speed_rad_s, max_clamp_load_N,\n'
               '  vehicle_mass_kg, grade_rad, step_s, damping_model, integration_method\n'
               '  (defaults: parameters_file).\n'
               'Exit codes: 0 done or Ctrl-C, 1 divergence or lockstep peers missing,\n'
               '  2 invalid parameters.\n'
               'Example: dynamics_node --ros-args -p lining:=worn -p time_mode:=lockstep')
    return parser.parse_args(argv)


def main(args=None):
    argv = sys.argv if args is None else args
    try:
        parse_arguments(rclpy.utilities.remove_ros_args(argv)[1:])
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as error:       # e.g. an unreadable --params-file
        print(f'dynamics_node: error: {str(error).splitlines()[0]}', file=sys.stderr)
        return 2
    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    node = None
    try:
        node = DynamicsNode()
        executor = EventsExecutor()
        executor.add_node(node)
        while not node.done and not stop_requested:
            executor.spin_once(timeout_sec=0.1)
        if node.done:
            node.flush()
        return node.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except (DynamicsNodeConfigError, ParameterException) as error:
        print(f'dynamics_node: error: {error}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
