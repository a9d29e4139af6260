"""profile_player: publishes a clamp-load profile on `clamp_load` (clutch_msgs/ClampLoad).

One command per period of the grid, stamped on the grid, in both time modes. The first
command waits until the nodes named in wait_for_subscriber (the dynamics node; run_suite
adds the recorder) have subscribed to clamp_load, every subscriber the graph knows of has
matched, and start_settle_s more has passed: the subscriber's side of a DDS match lags the
publisher's, and a command sent meanwhile is lost to it. Then:
- realtime: stamps are this machine's system clock (the dynamics node's realtime time
  base); the first command is the dynamics node's t = 0; then every grid stamp
  origin + k * period_s is published when the steady clock reaches it (an absolute
  deadline), and stamps a busy moment delayed are all published at once with their own
  stamps (catch-up), never skipped.
- lockstep: follows /clock (from the dynamics node). For each clock value it publishes
  every command on the period grid t0 + k * period_s (t0 = the first clock received) up to
  clock + lookahead_periods * period_s, without gaps (after ~/start it resumes at the
  clock's grid point), so the dynamics node never waits for its input. A /clock that goes
  back is a restarted dynamics node: the profile plays from its start on the new clock
  (WARN; 'dynamics sessions' on /diagnostics), after the start gate again.

Services (std_srvs/Trigger): ~/start, ~/stop, ~/pause, ~/resume. Pause freezes profile
time while publishing continues (the clamp load holds); stop publishes the on_shutdown
message and then nothing. Setting the `profile` parameter loads another profile (a bad
file is rejected with the loader's message) and plays it from its t = 0 at the next period.
A profile may also be a recorded bag: its clamp_load commands replayed on the grid.
On Ctrl-C / SIGTERM the last message is the on_shutdown one (release: 0 N, pedal 1;
hold: the last value again), then the node exits 0. When the profile has ended (the first
command at or after its last sample's time is out) on_end decides: 'exit' publishes the
on_shutdown message at the next grid stamp and exits 0; 'hold' goes on publishing the
profile's last value until stopped (run_suite and the launch file: the dynamics node ends
the run at duration_s).
"""
import sys
import time

from clutch_msgs.msg import ClampLoad
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from clutch_common import cdr
from clutch_common.node_main import SuiteNode, run_nodes
from clutch_common.parameters import StartupError, period_parameter
from clutch_common.qos import DIAGNOSTICS_QOS, SUITE_QOS, SUITE_WRITER_QOS
from clutch_common.start_gate import StartGate, node_names
from clutch_common.stamps import NS_PER_S, split_ns
from clutch_driver_input.interval_stats import IntervalStats
from clutch_driver_input.node_parameters import PARAMETERS
from clutch_driver_input.playhead import Playhead, PlayerState
from clutch_driver_input.profiles import ProfileError, find_profile, load_profile, shipped_names

LOOKAHEAD_RETRY_S = 0.01     # lockstep: how often a blocked look-ahead is retried [s]
START_POLL_S = 0.02          # realtime: how often the start condition is looked at [s]
DIAGNOSTICS_PERIOD_S = 1.0   # /diagnostics on the steady clock [s]
RATE_WARN_FRACTION = 0.9     # realtime: WARN when the achieved rate is below this x 1/period_s


class ProfilePlayer(SuiteNode):
    NODE_NAME = 'profile_player'
    PARAMETERS = PARAMETERS

    def __init__(self):
        super().__init__(self.NODE_NAME)
        p = PARAMETERS.declare(self)
        self._time_mode = p['time_mode']
        self._on_shutdown = p['on_shutdown']
        self._on_end = p['on_end']
        self._source_id = p['source_id']
        self._period_ns = period_parameter(p, 'period_s').ns
        self._lookahead_ns = p['lookahead_periods'] * self._period_ns
        self._wait_for = node_names(p['wait_for_subscriber'])
        try:
            self._profile_name = p['profile']
            self._profile = load_profile(find_profile(self._profile_name), p['profile_source_id'])
        except ProfileError as error:
            raise StartupError(str(error)) from None
        self._validated_profiles = {}
        self._playhead = Playhead()
        self._stats = IntervalStats(self._period_ns)
        self._last_command = None          # (clamp load, pedal, demand, brake) last published
        self._last_stamp_ns = None
        self._grid_origin_ns = None        # first grid stamp [ns] (lockstep: first /clock)
        self._next_stamp_ns = None         # next grid stamp to publish [ns]
        self._clock_ns = None              # lockstep: latest /clock [ns]
        self._resync_to_clock = False      # lockstep: started again, skip to the clock
        self._sessions = 1                 # lockstep: sessions of the dynamics (/clock went back)
        self._start_wall_ns = None         # realtime: steady clock of the first grid stamp
        self._subscribers_ready = False    # the first command may go out

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._time_mode == 'lockstep':
            # before the clamp_load publisher: the dynamics node publishes /clock = 0 as soon as it
            # sees that publisher, and this subscription must already be there to receive it
            self.create_suite_subscription(ClockMsg, '/clock', self.clock_callback, SUITE_QOS)
        self._clamp_load_publisher = self.create_suite_publisher(ClampLoad, 'clamp_load', SUITE_WRITER_QOS)
        self._start_gate = StartGate(self, [self._clamp_load_publisher], self._wait_for)
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics',
                                                            DIAGNOSTICS_QOS)
        for name, callback in (('start', self.start_callback), ('stop', self.stop_callback),
                               ('pause', self.pause_callback), ('resume', self.resume_callback)):
            self.create_service(Trigger, f'~/{name}', callback)
        if self._time_mode == 'realtime':
            self._start_timer = self.create_timer(START_POLL_S, self.start_timer_callback, clock=steady)
        else:
            self.create_housekeeping(LOOKAHEAD_RETRY_S, self.lookahead_timer_callback)
        self.create_housekeeping(DIAGNOSTICS_PERIOD_S, self.diagnostics_timer_callback)
        self.add_on_set_parameters_callback(self.validate_parameters_callback)
        self.add_post_set_parameters_callback(self.apply_parameters_callback)
        if p['autostart']:
            self._playhead.start()
        waiting = f", starting when {', '.join(self._wait_for)} subscribe" if self._wait_for else ''
        self.get_logger().info(
            f"{self._playhead.state.value} '{self._profile_name}' ({self._profile.signal}, "
            f'{self._profile.duration:.3f} s) every {self._period_ns / 1e6:g} ms, '
            f'{self._time_mode}{waiting}')

    # --- publishing ------------------------------------------------------------------
    def _publish_at(self, stamp_ns):
        """Publish the profile's values for a grid stamp [ns] (the held ones while paused)."""
        t_s = self._playhead.profile_time_s(stamp_ns)
        profile = self._profile
        self._publish(stamp_ns, *profile.command(t_s))
        if (self._on_end == 'exit' and t_s >= profile.duration
                and self._playhead.state is PlayerState.PLAYING):
            self.publish_final('profile ended')
            self._playhead.stop()
            self.end()

    def _publish(self, stamp_ns, clamp_load_N, pedal_position, engine_torque_demand_Nm=None,
                 brake_torque_Nm=0.0):
        # bookkeeping first: a stop between the two lines must not let the final message repeat a stamp
        self._last_command = (clamp_load_N, pedal_position, engine_torque_demand_Nm, brake_torque_Nm)
        self._last_stamp_ns = stamp_ns
        self._clamp_load_publisher.publish(cdr.write_clamp_load(
            stamp_ns, clamp_load_N, pedal_position, self._source_id, engine_torque_demand_Nm,
            brake_torque_Nm))
        self._stats.record(time.monotonic_ns())

    # start: the subscribers first (both modes) -----------------------------------------
    def subscribers_ready(self):
        """True once the wait_for_subscriber nodes have subscribed to clamp_load, every
        subscriber the graph knows of has matched our publisher, and start_settle_s has
        passed since (then for good)."""
        if self._subscribers_ready or (not self._wait_for and self._time_mode == 'realtime'):
            return True       # realtime with no node to wait for: at once
        gate = self._start_gate
        self._subscribers_ready = gate.held(gate.subscribed() and not gate.unmatched(),
                                            self.get_parameter('start_settle_s').value)
        if self._subscribers_ready:
            self.get_logger().info(f'{self._clamp_load_publisher.get_subscription_count()} '
                                   'subscriber(s) of clamp_load matched: publishing')
        return self._subscribers_ready

    # realtime ------------------------------------------------------------------------
    def start_timer_callback(self):
        if not self.subscribers_ready():
            return
        self.destroy_timer(self._start_timer)
        self._grid_origin_ns = self._next_stamp_ns = time.time_ns()
        self._start_wall_ns = time.monotonic_ns()
        self.get_logger().info(f'playing from {self._grid_origin_ns / NS_PER_S:.6f} s system time')

    def deadline_ns(self):
        """realtime: the steady-clock time of the next grid stamp."""
        if self._start_wall_ns is None:
            return None
        return self._start_wall_ns + (self._next_stamp_ns - self._grid_origin_ns)

    def deadline_callback(self, now_ns):
        """realtime: publish every grid stamp due by now (catch-up keeps every command)."""
        due_ns = self._grid_origin_ns + (now_ns - self._start_wall_ns)
        while self._next_stamp_ns <= due_ns:
            stamp_ns = self._next_stamp_ns
            self._next_stamp_ns += self._period_ns
            if self._playhead.state is not PlayerState.STOPPED:
                self._publish_at(stamp_ns)

    # lockstep ------------------------------------------------------------------------
    def clock_callback(self, data):
        try:
            clock_ns = cdr.read_clock(data)
        except cdr.CdrError:
            return
        if self._clock_ns is not None and clock_ns < self._clock_ns:
            self.follow_new_clock(clock_ns)
        self._clock_ns = clock_ns
        if self._grid_origin_ns is None:
            self._grid_origin_ns = self._clock_ns
        self._publish_lookahead()

    def follow_new_clock(self, clock_ns):
        """/clock went back: a new session of the dynamics (restarted, its simulated time from 0
        again). Play the profile from its start on the new clock's grid, once the new dynamics
        node's subscription has matched (the start gate again)."""
        self._sessions += 1
        self.get_logger().warn(
            f'/clock went back from {self._clock_ns / NS_PER_S!r} s to {clock_ns / NS_PER_S!r} s: a '
            'new session of the dynamics (restarted?); playing the profile from its start on the '
            'new clock')
        self._grid_origin_ns, self._next_stamp_ns, self._resync_to_clock = None, None, False
        self._subscribers_ready = False
        self._start_gate.reset()
        if self._playhead.state is not PlayerState.STOPPED:
            self._playhead.restart()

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
        # the subscribers are looked at from the start, before the first /clock: the gate is
        # open by the time the dynamics node starts time (else it would repeat /clock 0)
        if (not self.subscribers_ready() or self._clock_ns is None
                or self._playhead.state is PlayerState.STOPPED):
            return
        stamp_ns = self._next_grid_stamp_ns()
        while (stamp_ns <= self._clock_ns + self._lookahead_ns
               and self._playhead.state is not PlayerState.STOPPED):
            self._next_stamp_ns, self._resync_to_clock = stamp_ns + self._period_ns, False
            self._publish_at(stamp_ns)
            stamp_ns += self._period_ns

    def _control_stamp_ns(self):
        """The stamp at which a service request takes effect: the next grid stamp (None
        before the grid exists)."""
        if self._grid_origin_ns is None:
            return None
        if self._time_mode == 'realtime':
            return self._next_stamp_ns
        return self._next_grid_stamp_ns()

    def publish_final(self, reason):
        """The last message: release (0 N, pedal 1) or hold (the last value), per on_shutdown."""
        stamp_ns = self._control_stamp_ns()
        if stamp_ns is None:
            return     # no grid yet: nothing was published, and no stamp would be right
        if self._last_stamp_ns is not None:
            stamp_ns = max(stamp_ns, self._last_stamp_ns + self._period_ns)
        if self._on_shutdown == 'release' or self._last_command is None:
            command = (0.0, 1.0)            # the clutch open; engine and brake not commanded
        else:
            command = self._last_command
        load_N, pedal = command[:2]
        self._publish(stamp_ns, *command)
        self._next_stamp_ns = stamp_ns + self._period_ns
        acked = self._clamp_load_publisher.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info(f'{reason}: published final clamp_load {load_N:g} N, pedal {pedal:g} '
                               f'(on_shutdown={self._on_shutdown}){"" if acked else ", not acknowledged"}')

    def finish(self, reason):
        if self._playhead.state is not PlayerState.STOPPED:
            self.publish_final(reason)
        self.publish_diagnostics('shut down')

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
        stamp = self._control_stamp_ns()
        if stamp is None:
            return self._answer(response, (False, 'not playing yet'))
        return self._answer(response, self._playhead.pause(stamp))

    def resume_callback(self, request, response):
        stamp = self._control_stamp_ns()
        if stamp is None:
            return self._answer(response, (False, 'not playing yet'))
        return self._answer(response, self._playhead.resume(stamp))

    # --- parameters ---------------------------------------------------------------------
    def validate_parameters_callback(self, parameters):
        changed = {parameter.name: parameter.value for parameter in parameters}
        source_id = changed.get('profile_source_id', self.get_parameter('profile_source_id').value)
        for parameter in parameters:
            if parameter.name == 'profile':
                try:
                    self._validated_profiles[parameter.value] = load_profile(
                        find_profile(parameter.value), source_id)
                except ProfileError as error:
                    return SetParametersResult(successful=False, reason=str(error))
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
            elif parameter.name == 'on_end':
                self._on_end = parameter.value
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
        if self._time_mode == 'realtime' and self._grid_origin_ns is None and playing:
            status.message = f"{state}, waiting for {', '.join(self._wait_for)} to subscribe"
        elif (self._time_mode == 'realtime' and playing and stats['count'] > 0
                and stats['rate_hz'] < RATE_WARN_FRACTION * NS_PER_S / self._period_ns):
            status.level, status.message = DiagnosticStatus.WARN, f'{state}, publish rate below target'
        values = {'state': state, 'profile': self._profile_name, 'profile_duration_s': f'{self._profile.duration:g}',
                  'time_mode': self._time_mode, 'target_rate_hz': f'{NS_PER_S / self._period_ns:g}',
                  'published_count': str(self._stats.total), 'rate_achieved_hz': f'{stats["rate_hz"]:.1f}'}
        if self._time_mode == 'realtime':
            values.update({key: f'{value:.3f}' for key, value in stats.items() if key.startswith(('interval', 'jitter'))})
        else:
            values['dynamics sessions'] = str(self._sessions)
        if self._last_command is not None:
            values['last_clamp_load_N'] = f'{self._last_command[0]:g}'
            values['last_stamp_s'] = f'{self._last_stamp_ns / NS_PER_S:.9f}'
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        stamp = self._last_stamp_ns if self._last_stamp_ns is not None else time.time_ns()
        array.header.stamp.sec, array.header.stamp.nanosec = split_ns(stamp)
        self._diagnostics_publisher.publish(array)


def main(args=None):
    argv = sys.argv if args is None else args
    if '--list-profiles' in argv:
        print('\n'.join(shipped_names()))
        return 0
    return run_nodes([ProfilePlayer], argv, prog='profile_player',
                     description='Publish a clutch clamp-load profile on clamp_load '
                                 '(clutch_msgs/ClampLoad).\n\n' + __doc__,
                     epilog='services (std_srvs/Trigger): ~/start ~/stop ~/pause ~/resume; state on '
                            '/diagnostics (1 Hz)\n'
                            f'shipped profiles: {", ".join(shipped_names())} (--list-profiles)\n'
                            'example: profile_player --ros-args -p profile:=hurried_takeoff -p on_shutdown:=hold')


if __name__ == '__main__':
    sys.exit(main())
