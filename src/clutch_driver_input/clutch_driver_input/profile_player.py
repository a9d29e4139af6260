"""profile_player: publishes a clamp-load profile on `clamp_load` (clutch_msgs/ClampLoad).

Time modes (parameter time_mode):
- realtime: a timer of period_s on the node clock (wall time, or /clock with
  use_sim_time:=true) publishes the profile value at the current time, stamped now;
  publish intervals are measured on the steady clock and reported on /diagnostics.
- lockstep: follows /clock (from the dynamics node). For each clock value it publishes
  every command on the period grid t0 + k·period_s (t0 = the first clock received) up to
  clock + lookahead_periods·period_s, without gaps (after ~/start it resumes at the clock's
  grid point), so the dynamics node never waits for its input. It
  publishes only once `clamp_load` has a subscriber (a message sent before the dynamics
  node's subscription matched would be lost and lockstep would deadlock).

Services (std_srvs/Trigger): ~/start, ~/stop, ~/pause, ~/resume. Pause freezes profile
time while publishing continues (the clamp load holds); stop publishes the on_shutdown
message and then nothing. Setting the `profile` parameter loads another profile (a bad
file is rejected with the loader's message) and plays it from its t = 0 at the next period.
On Ctrl-C / SIGTERM the last message is the on_shutdown one (release: 0 N, pedal 1;
hold: the last value again), then the node exits 0.
"""
import argparse
import signal
import sys
import time

import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from clutch_msgs.msg import ClampLoad
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult)
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from clutch_driver_input.interval_stats import IntervalStats
from clutch_driver_input.playhead import Playhead, PlayerState
from clutch_driver_input.profiles import ProfileError, find_profile, load_profile, shipped_names

TIME_MODES = ('realtime', 'lockstep')
ON_SHUTDOWN = ('release', 'hold')
# Lockstep contract (docs/architecture.md): RELIABLE, KEEP_LAST >= 1000, VOLATILE.
LOCKSTEP_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                          depth=1000, durability=DurabilityPolicy.VOLATILE)
LOOKAHEAD_RETRY_S = 0.01     # lockstep: how often a blocked look-ahead is retried [s]
DIAGNOSTICS_PERIOD_S = 1.0   # /diagnostics on the steady clock [s]
RATE_WARN_FRACTION = 0.9     # realtime: WARN when the achieved rate is below this × 1/period_s

# name: (default, description, read-only, range) — the one list for declaring and --help
PARAMETERS = {
    'profile': ('gkinis2019_fig2', 'profile to play: a shipped profile name or a .csv/.yaml path; '
                'setting it at run time loads and plays the new profile from its t = 0', False, None),
    'time_mode': ('realtime', "'realtime' (timer on the node clock) or 'lockstep' (publish ahead of /clock)",
                  True, None),
    'period_s': (0.001, 'publish period [s] (0.001 = 1 kHz); in lockstep the grid spacing, equal to '
                 "the dynamics node's period_s", True, FloatingPointRange(from_value=1e-5, to_value=1.0)),
    'lookahead_periods': (50, 'lockstep: commands published ahead of /clock [periods] (<= QoS depth 1000)',
                          True, IntegerRange(from_value=1, to_value=1000, step=1)),
    'source_id': ('profile_player', 'ClampLoad.source_id of every message', False, None),
    'on_shutdown': ('release', "last message on stop / Ctrl-C / SIGTERM: 'release' (0 N, pedal 1) or "
                    "'hold' (the last value again)", False, None),
    'autostart': (True, 'start playing at once (otherwise wait for ~/start)', True, None),
}


class StartupError(Exception):
    """A parameter or profile that prevents the node from starting (one line, no traceback)."""


class ProfilePlayer(Node):
    def __init__(self):
        super().__init__('profile_player')
        for name, (default, description, read_only, value_range) in PARAMETERS.items():
            descriptor = ParameterDescriptor(description=description, read_only=read_only)
            if isinstance(value_range, FloatingPointRange):
                descriptor.floating_point_range = [value_range]
            elif isinstance(value_range, IntegerRange):
                descriptor.integer_range = [value_range]
            self.declare_parameter(name, default, descriptor)
        self._time_mode = self.get_parameter('time_mode').value
        self._on_shutdown = self.get_parameter('on_shutdown').value
        self._source_id = self.get_parameter('source_id').value
        for name, value, allowed in (('time_mode', self._time_mode, TIME_MODES),
                                     ('on_shutdown', self._on_shutdown, ON_SHUTDOWN)):
            if value not in allowed:
                raise StartupError(f"parameter {name} is '{value}'; expected one of: {', '.join(allowed)}")
        self._period_ns = round(self.get_parameter('period_s').value * 1e9)
        self._lookahead_ns = self.get_parameter('lookahead_periods').value * self._period_ns
        try:
            self._profile_name = self.get_parameter('profile').value
            self._profile = load_profile(find_profile(self._profile_name))
        except ProfileError as error:
            raise StartupError(str(error)) from None
        self._validated_profiles = {}
        self._playhead = Playhead()
        self._stats = IntervalStats(self._period_ns)
        self._last_message = None          # the last ClampLoad published, and its stamp [ns]
        self._last_stamp_ns = None
        self._grid_origin_ns = None        # lockstep: first /clock [ns]
        self._next_stamp_ns = None         # lockstep: next grid stamp to publish [ns]
        self._clock_ns = None              # lockstep: latest /clock [ns]
        self._resync_to_clock = False      # lockstep: started again, skip to the clock

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._time_mode == 'lockstep':
            # before the clamp_load publisher: the dynamics node publishes /clock = 0 as soon as it
            # sees that publisher, and this subscription must already be there to receive it
            self.create_subscription(ClockMsg, '/clock', self.clock_callback, LOCKSTEP_QOS)
        self._clamp_load_publisher = self.create_publisher(ClampLoad, 'clamp_load', LOCKSTEP_QOS)
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        for name, callback in (('start', self.start_callback), ('stop', self.stop_callback),
                               ('pause', self.pause_callback), ('resume', self.resume_callback)):
            self.create_service(Trigger, f'~/{name}', callback)
        if self._time_mode == 'realtime':
            self.create_timer(self._period_ns / 1e9, self.publish_timer_callback)
        else:
            self.create_timer(LOOKAHEAD_RETRY_S, self.lookahead_timer_callback, clock=steady)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self.diagnostics_timer_callback, clock=steady)
        self.add_on_set_parameters_callback(self.validate_parameters_callback)
        self.add_post_set_parameters_callback(self.apply_parameters_callback)
        if self.get_parameter('autostart').value:
            self._playhead.start()
        self.get_logger().info(
            f"{self._playhead.state.value} '{self._profile_name}' ({self._profile.signal}, "
            f'{self._profile.duration:.3f} s) every {self._period_ns / 1e6:g} ms, {self._time_mode}')

    # --- publishing ------------------------------------------------------------------
    def _publish_at(self, stamp_ns):
        """Publish the profile value for a stamp [ns] (the held value while paused)."""
        t_s = self._playhead.profile_time_s(stamp_ns)
        self._publish(stamp_ns, self._profile.clamp_load(t_s), self._profile.pedal_position(t_s))

    def _publish(self, stamp_ns, clamp_load_N, pedal_position):
        message = ClampLoad(clamp_load=clamp_load_N, pedal_position=pedal_position, source_id=self._source_id)
        message.header.stamp = TimeMsg(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
        # bookkeeping first: a Ctrl-C between the two lines must not let the final message repeat a stamp
        self._last_message, self._last_stamp_ns = message, stamp_ns
        self._clamp_load_publisher.publish(message)
        self._stats.record(time.monotonic_ns())

    def publish_timer_callback(self):
        if self._playhead.state is not PlayerState.STOPPED:
            self._publish_at(self.get_clock().now().nanoseconds)

    def clock_callback(self, message):
        self._clock_ns = message.clock.sec * 1_000_000_000 + message.clock.nanosec
        if self._grid_origin_ns is None:
            self._grid_origin_ns = self._clock_ns
        self._publish_lookahead()

    def lookahead_timer_callback(self):
        self._publish_lookahead()

    def _next_grid_stamp_ns(self):
        """Next stamp to publish: the grid continues without gaps; only the first stamp
        after a (re)start jumps forward to the grid point at or after the latest clock."""
        if self._next_stamp_ns is not None and not self._resync_to_clock:
            return self._next_stamp_ns
        behind_ns = self._clock_ns - self._grid_origin_ns
        at_clock_ns = self._grid_origin_ns + -(-behind_ns // self._period_ns) * self._period_ns
        return at_clock_ns if self._next_stamp_ns is None else max(self._next_stamp_ns, at_clock_ns)

    def _publish_lookahead(self):
        if (self._clock_ns is None or self._playhead.state is PlayerState.STOPPED
                or self._clamp_load_publisher.get_subscription_count() == 0):
            return
        stamp_ns = self._next_grid_stamp_ns()
        while stamp_ns <= self._clock_ns + self._lookahead_ns:
            self._next_stamp_ns, self._resync_to_clock = stamp_ns + self._period_ns, False
            self._publish_at(stamp_ns)
            stamp_ns += self._period_ns

    def _control_stamp_ns(self):
        """The stamp at which a service request takes effect: now (realtime) or the next
        unpublished grid stamp (lockstep)."""
        if self._time_mode == 'realtime':
            return self.get_clock().now().nanoseconds
        if self._clock_ns is None:
            return 0
        return self._next_grid_stamp_ns()

    def publish_final(self, reason):
        """The last message: release (0 N, pedal 1) or hold (the last value), per on_shutdown."""
        if self._time_mode == 'lockstep' and self._clock_ns is None:
            return     # no grid yet: nothing was published, and no stamp would be right
        stamp_ns = self._control_stamp_ns()
        if self._last_message is not None:
            stamp_ns = max(stamp_ns, self._last_stamp_ns + (self._period_ns if self._time_mode == 'lockstep' else 1))
        if self._on_shutdown == 'release' or self._last_message is None:
            load_N, pedal = 0.0, 1.0
        else:
            load_N, pedal = self._last_message.clamp_load, self._last_message.pedal_position
        self._publish(stamp_ns, load_N, pedal)
        self._next_stamp_ns = stamp_ns + self._period_ns
        acked = self._clamp_load_publisher.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info(f'{reason}: published final clamp_load {load_N:g} N, pedal {pedal:g} '
                               f'(on_shutdown={self._on_shutdown}){"" if acked else ", not acknowledged"}')

    # --- services -----------------------------------------------------------------------
    def _answer(self, response, accepted_message):
        response.success, response.message = accepted_message
        self.get_logger().info(f'{response.message}' if response.success else f'refused: {response.message}')
        return response

    def start_callback(self, request, response):
        accepted, message = self._playhead.start()
        self._resync_to_clock = self._resync_to_clock or accepted
        return self._answer(response, (accepted, message))

    def stop_callback(self, request, response):
        if self._playhead.state is PlayerState.STOPPED:
            return self._answer(response, (False, 'already stopped'))
        self.publish_final('stop')
        return self._answer(response, self._playhead.stop())

    def pause_callback(self, request, response):
        return self._answer(response, self._playhead.pause(self._control_stamp_ns()))

    def resume_callback(self, request, response):
        return self._answer(response, self._playhead.resume(self._control_stamp_ns()))

    # --- parameters ---------------------------------------------------------------------
    def validate_parameters_callback(self, parameters):
        for parameter in parameters:
            if parameter.name == 'profile':
                try:
                    self._validated_profiles[parameter.value] = load_profile(find_profile(parameter.value))
                except ProfileError as error:
                    return SetParametersResult(successful=False, reason=str(error))
            elif parameter.name == 'on_shutdown' and parameter.value not in ON_SHUTDOWN:
                return SetParametersResult(successful=False, reason=f"on_shutdown must be one of: {', '.join(ON_SHUTDOWN)}")
            elif parameter.name == 'source_id' and not str(parameter.value).strip():
                return SetParametersResult(successful=False, reason='source_id must not be empty')
        return SetParametersResult(successful=True)

    def apply_parameters_callback(self, parameters):
        for parameter in parameters:
            if parameter.name == 'profile':
                self._profile_name = parameter.value
                self._profile = self._validated_profiles.pop(parameter.value)
                if self._playhead.state is not PlayerState.STOPPED:
                    self._playhead.restart()
                self.get_logger().info(f"loaded '{parameter.value}' ({self._profile.duration:.3f} s)")
            elif parameter.name == 'on_shutdown':
                self._on_shutdown = parameter.value
            elif parameter.name == 'source_id':
                self._source_id = parameter.value
        self._validated_profiles.clear()

    # --- diagnostics --------------------------------------------------------------------
    def diagnostics_timer_callback(self):
        self.publish_diagnostics(self._playhead.state.value)

    def publish_diagnostics(self, state):
        stats = self._stats.summary()
        status = DiagnosticStatus(name=self.get_fully_qualified_name(), hardware_id='clutch_driver_input',
                                  level=DiagnosticStatus.OK, message=state)
        playing = self._playhead.state is PlayerState.PLAYING
        if (self._time_mode == 'realtime' and playing and stats['count'] > 0
                and stats['rate_hz'] < RATE_WARN_FRACTION * 1e9 / self._period_ns):
            status.level, status.message = DiagnosticStatus.WARN, f'{state}, publish rate below target'
        values = {'state': state, 'profile': self._profile_name, 'profile_duration_s': f'{self._profile.duration:g}',
                  'time_mode': self._time_mode, 'target_rate_hz': f'{1e9 / self._period_ns:g}',
                  'published_count': str(self._stats.total), 'rate_achieved_hz': f'{stats["rate_hz"]:.1f}'}
        if self._time_mode == 'realtime':
            values.update({key: f'{value:.3f}' for key, value in stats.items() if key.startswith(('interval', 'jitter'))})
        if self._last_message is not None:
            values['last_clamp_load_N'] = f'{self._last_message.clamp_load:g}'
            values['last_stamp_s'] = f'{self._last_stamp_ns / 1e9:.9f}'
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_publisher.publish(array)


def parse_command_line(argv):
    """--help and --list-profiles; everything after --ros-args belongs to ROS."""
    parameters = '\n'.join(f'  {name} (default {default!r}): {description}'
                           for name, (default, description, _, _) in PARAMETERS.items())
    parser = argparse.ArgumentParser(
        prog='profile_player', formatter_class=argparse.RawDescriptionHelpFormatter,
        description='Publish a clutch clamp-load profile on clamp_load (clutch_msgs/ClampLoad).',
        epilog=f'parameters (--ros-args -p name:=value):\n{parameters}\n\n'
               'services (std_srvs/Trigger): ~/start ~/stop ~/pause ~/resume; state on /diagnostics (1 Hz)\n'
               f'shipped profiles: {", ".join(shipped_names())}\n\n'
               'example: profile_player --ros-args -p profile:=hurried_takeoff -p on_shutdown:=hold')
    parser.add_argument('--list-profiles', action='store_true', help='print the shipped profile names and exit')
    return parser.parse_args(argv)


stop_requested = False


def _request_stop(signum, frame):
    """SIGINT / SIGTERM: leave the spin loop (an exception raised inside a callback would be
    logged by the executor as an error before it reached main)."""
    global stop_requested
    stop_requested = True


def main(args=None):
    argv = sys.argv if args is None else args
    if parse_command_line(remove_ros_args(argv)[1:]).list_profiles:
        print('\n'.join(shipped_names()))
        return 0
    # rclpy's own handlers would shut the context down before the final message is sent.
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _request_stop)
    signal.signal(signal.SIGTERM, _request_stop)
    node, exit_code = None, 0
    try:
        node = ProfilePlayer()
        executor = EventsExecutor()
        executor.add_node(node)
        # EventsExecutor.spin() hangs in rclpy 7.1.6 without dispatching; spin_once in a loop
        # works (and is about 2x cheaper than the default executor on the lockstep pipeline)
        while rclpy.ok() and not stop_requested:
            executor.spin_once(timeout_sec=0.1)
    except StartupError as error:
        print(f'profile_player: error: {error}', file=sys.stderr)
        exit_code = 2      # like every node of the suite: 2 = cannot start with these parameters
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)    # a second Ctrl-C must not cut the final message
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            if rclpy.ok():
                node.publish_final('shutdown')
                node.publish_diagnostics('shut down')
            node.destroy_node()
        rclpy.try_shutdown()
    return exit_code


if __name__ == '__main__':
    sys.exit(main())
