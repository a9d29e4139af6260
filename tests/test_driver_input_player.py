"""The installed profile_player node, observed from an rclpy node in the test."""
import math
import time

import pytest
from rclpy.parameter import Parameter

from clutch_common.stamps import join_ns
from clutch_driver_input.profiles import load_profile, shipped
from ros_bench import READER_QOS, TestNode, set_stamp

pytestmark = pytest.mark.ros

PERIOD_NS = 1_000_000
CLOCK0_NS = 10_000_000_000      # the /clock of the lockstep tests starts at 10 s


def ns(stamp):
    return join_ns(stamp.sec, stamp.nanosec)


class Observer(TestNode):
    """A test node: subscribes clamp_load and /diagnostics, publishes /clock, calls services."""

    def __init__(self):
        from clutch_msgs.msg import ClampLoad
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock
        from clutch_common.qos import SUITE_QOS
        super().__init__('player_observer')
        self.messages, self.diagnostics = [], []
        self.clamp_load = self.node.create_subscription(ClampLoad, 'clamp_load', self.messages.append, READER_QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        self.clock = self.node.create_publisher(Clock, '/clock', SUITE_QOS)
        self._clock_type = Clock

    def wait(self, predicate, timeout=10.0):
        assert self.spin_until(predicate, timeout, period_s=0.01), 'timed out waiting'

    def wait_for_player(self, lockstep=False):
        self.wait(lambda: self.clamp_load.get_publisher_count() > 0
                        and (not lockstep or self.clock.get_subscription_count() > 0))
        self.settle_matches()

    def publish_clock(self, clock_ns):
        message = self._clock_type()
        set_stamp(message.clock, clock_ns)
        self.clock.publish(message)

    def call(self, service_type, name, request, timeout=10.0):
        client = self.node.create_client(service_type, name)
        assert client.wait_for_service(timeout_sec=timeout), name
        future = client.call_async(request)
        self.wait(future.done, timeout)
        self.node.destroy_client(client)
        return future.result()

    def trigger(self, service):
        from std_srvs.srv import Trigger
        return self.call(Trigger, f'/profile_player/{service}', Trigger.Request())

    def set_profile(self, value):
        from rcl_interfaces.srv import SetParameters
        request = SetParameters.Request(parameters=[Parameter('profile', value=value).to_parameter_msg()])
        return self.call(SetParameters, '/profile_player/set_parameters', request).results[0]

    def stamps_ns(self):
        return [ns(m.header.stamp) for m in self.messages]

@pytest.fixture
def observer():
    obs = Observer()
    yield obs
    obs.close()


def start_player(processes, *parameters):
    """The player with parameters; on_end:=hold unless they say otherwise (the tests that
    look at a profile's middle may run past its end)."""
    args = ['--ros-args']
    if not any(parameter.startswith('on_end:=') for parameter in parameters):
        parameters += ('on_end:=hold',)
    for parameter in parameters:
        args += ['-p', parameter]
    return processes.start('clutch_driver_input', 'profile_player', *args)


def assert_follows(messages, profile, origin_ns, offset_s=0.0):
    """Each message carries the profile's value at (stamp - origin) + offset."""
    for message in messages:
        t_s = (ns(message.header.stamp) - origin_ns) / 1e9 + offset_s
        assert message.clamp_load == profile.clamp_load(t_s), t_s
        expected_pedal = profile.pedal_position(t_s)
        assert (math.isnan(message.pedal_position) and math.isnan(expected_pedal)) \
            or message.pedal_position == expected_pedal
        assert message.source_id == 'profile_player'


def test_realtime_publishes_the_profile_value_at_each_stamp_and_reports_diagnostics(processes, observer):
    player = start_player(processes, 'autostart:=false', 'wait_for_subscriber:=player_observer')
    observer.wait_for_player()
    assert observer.trigger('start').success
    observer.wait(lambda: len(observer.messages) >= 600)
    assert observer.trigger('start').success is False          # already playing
    profile = load_profile(shipped('gkinis2019_fig2'))
    stamps = observer.stamps_ns()
    assert stamps == [stamps[0] + k * PERIOD_NS for k in range(len(stamps))], 'every grid stamp'
    assert abs(stamps[0] - time.time_ns()) < 60 * 10**9, 'realtime stamps: the system clock'
    assert_follows(observer.messages, profile, origin_ns=stamps[0])
    assert observer.messages[0].clamp_load == 400.0 and observer.messages[-1].clamp_load == 10000.0
    state_of = lambda array: {v.key: v.value for v in array.status[0].values}.get('state')   # noqa: E731
    observer.wait(lambda: any(state_of(array) == 'playing' for array in observer.diagnostics))
    status = next(array for array in observer.diagnostics if state_of(array) == 'playing').status[0]
    values = {v.key: v.value for v in status.values}
    assert status.name == '/profile_player' and values['profile'] == 'gkinis2019_fig2'
    assert int(values['published_count']) > 0 and float(values['rate_achieved_hz']) > 0
    assert {'interval_p50_ms', 'interval_p99_ms', 'jitter_p99_us', 'jitter_max_us'} <= set(values)
    assert processes.interrupt(player) == 0


def test_realtime_waits_for_its_subscriber_and_a_delayed_player_catches_up_without_a_gap(
        processes, observer):
    """16.10: the realtime player publishes every period's command, stamped on its grid, also
    after a moment in which it could not run (here: SIGSTOP for 0.3 s)."""
    import os
    import signal
    player = start_player(processes, 'wait_for_subscriber:=dynamics_node')
    observer.wait_for_player()
    observer.spin_for(1.0)
    assert observer.messages == [], 'no command before the dynamics node subscribes'
    processes.interrupt(player)
    player = start_player(processes, 'wait_for_subscriber:=player_observer')
    observer.wait(lambda: len(observer.messages) >= 100)
    os.kill(player.pid, signal.SIGSTOP)
    time.sleep(0.3)
    os.kill(player.pid, signal.SIGCONT)
    observer.wait(lambda: len(observer.messages) >= 800)
    stamps = observer.stamps_ns()
    assert stamps == [stamps[0] + k * PERIOD_NS for k in range(len(stamps))]
    assert processes.interrupt(player) == 0


def test_lockstep_publishes_exactly_the_grid_up_to_the_lookahead(processes, observer):
    start_player(processes, 'time_mode:=lockstep', 'lookahead_periods:=5', 'wait_for_subscriber:=player_observer')
    observer.wait_for_player(lockstep=True)
    observer.spin_for(0.3)
    assert observer.messages == []                      # no /clock yet: nothing to publish
    observer.publish_clock(CLOCK0_NS)
    observer.wait(lambda: len(observer.messages) >= 6)
    observer.spin_for(0.3)
    grid = [CLOCK0_NS + k * PERIOD_NS for k in range(6)]
    assert observer.stamps_ns() == grid                 # t0 .. t0 + 5 periods, and no further
    for clock_ns, horizon in ((CLOCK0_NS + 2 * PERIOD_NS, 7), (CLOCK0_NS + 2 * PERIOD_NS + 500_000, 7),
                              (CLOCK0_NS + 10 * PERIOD_NS, 15)):
        observer.publish_clock(clock_ns)
        observer.wait(lambda: len(observer.messages) >= horizon + 1)
        observer.spin_for(0.2)
        assert observer.stamps_ns() == [CLOCK0_NS + k * PERIOD_NS for k in range(horizon + 1)]
    assert_follows(observer.messages, load_profile(shipped('gkinis2019_fig2')), origin_ns=CLOCK0_NS)


def test_lockstep_a_clock_that_goes_back_is_a_restarted_dynamics_and_the_profile_plays_again(
        processes, observer):
    """A restarted lockstep dynamics node starts its /clock from 0 again: the player plays the
    profile from its start on the new clock's grid (one WARN, 'dynamics sessions' 2)."""
    node = start_player(processes, 'time_mode:=lockstep', 'lookahead_periods:=5',
                        'wait_for_subscriber:=player_observer')
    observer.wait_for_player(lockstep=True)
    observer.publish_clock(CLOCK0_NS)
    observer.publish_clock(CLOCK0_NS + 10 * PERIOD_NS)
    observer.wait(lambda: len(observer.messages) >= 16)
    observer.spin_for(0.2)
    before = len(observer.messages)
    observer.publish_clock(0)                             # the new session's t = 0
    observer.wait(lambda: len(observer.messages) >= before + 6)
    observer.spin_for(0.3)
    again = observer.messages[before:]
    assert [ns(m.header.stamp) for m in again] == [k * PERIOD_NS for k in range(6)]
    profile = load_profile(shipped('gkinis2019_fig2'))
    assert_follows(again, profile, origin_ns=0)
    observer.wait(lambda: any(kv.key == 'dynamics sessions' and kv.value == '2'
                              for array in observer.diagnostics for status in array.status
                              for kv in status.values), 5.0)
    processes.interrupt(node)
    assert 'a new session of the dynamics (restarted?)' in processes.output(node)


def test_pause_resume_stop_start_in_lockstep(processes, observer):
    start_player(processes, 'time_mode:=lockstep', 'lookahead_periods:=2', 'wait_for_subscriber:=player_observer')
    observer.wait_for_player(lockstep=True)
    profile = load_profile(shipped('gkinis2019_fig2'))
    t = lambda k: CLOCK0_NS + k * PERIOD_NS   # noqa: E731 — grid stamp k

    def advance(clock_k, expect_count):
        observer.publish_clock(t(clock_k))
        observer.wait(lambda: len(observer.messages) >= expect_count)
        observer.spin_for(0.1)
        assert len(observer.messages) == expect_count

    advance(0, 3)                                             # stamps 0, 1, 2
    assert observer.trigger('pause').success                  # takes effect at stamp 3
    assert observer.trigger('pause').success is False
    advance(5, 8)                                             # stamps 3 .. 7 hold profile(3 ms)
    assert {m.clamp_load for m in observer.messages[3:8]} == {profile.clamp_load(0.003)}
    assert observer.trigger('resume').success                 # continues at stamp 8 from 3 ms
    advance(10, 13)
    assert_follows(observer.messages[8:13], profile, origin_ns=t(8), offset_s=0.003)
    assert observer.trigger('stop').success                   # final release message at stamp 13
    observer.wait(lambda: len(observer.messages) >= 14)
    final = observer.messages[13]
    assert ns(final.header.stamp) == t(13) and final.clamp_load == 0.0 and final.pedal_position == 1.0
    advance(20, 14)                                           # stopped: nothing more
    assert observer.trigger('start').success                  # plays from 0 at the next grid stamp
    observer.wait(lambda: len(observer.messages) >= 17)
    assert observer.stamps_ns()[14:] == [t(20), t(21), t(22)]
    assert_follows(observer.messages[14:], profile, origin_ns=t(20))


def test_loading_another_profile_by_parameter_and_rejecting_a_bad_one(processes, observer, tmp_path):
    start_player(processes, 'time_mode:=lockstep', 'lookahead_periods:=2', 'wait_for_subscriber:=player_observer')
    observer.wait_for_player(lockstep=True)
    observer.publish_clock(CLOCK0_NS)
    observer.wait(lambda: len(observer.messages) >= 3)
    bad = tmp_path / 'bad.csv'
    bad.write_text('time [s],clamp_load [N]\n0,100\n0.5,nan\n')
    result = observer.set_profile(str(bad))
    assert result.successful is False and result.reason.startswith(f'{bad}:3: ') and 'finite' in result.reason
    assert observer.set_profile('hurried_takeoff').successful
    observer.publish_clock(CLOCK0_NS + 4 * PERIOD_NS)           # new profile from its t = 0 at stamp 3
    observer.wait(lambda: len(observer.messages) >= 7)
    assert_follows(observer.messages[:3], load_profile(shipped('gkinis2019_fig2')), origin_ns=CLOCK0_NS)
    assert_follows(observer.messages[3:], load_profile(shipped('hurried_takeoff')), origin_ns=CLOCK0_NS + 3 * PERIOD_NS)
    assert observer.messages[3].pedal_position == 1.0           # a pedal profile: the pedal is known


@pytest.mark.parametrize('on_shutdown, signal_name', [('release', 'SIGINT'), ('hold', 'SIGTERM')])
def test_shutdown_publishes_a_final_message_and_exits_zero(processes, observer, on_shutdown, signal_name):
    import os
    import signal
    player = start_player(processes, f'on_shutdown:={on_shutdown}', 'profile:=slow_takeoff',
                          'wait_for_subscriber:=player_observer')
    observer.wait_for_player()
    observer.wait(lambda: len(observer.messages) >= 200)
    os.killpg(player.pid, getattr(signal, signal_name))
    assert player.wait(10) == 0
    observer.spin_for(0.5)
    last, before = observer.messages[-1], observer.messages[-2]
    assert ns(last.header.stamp) > ns(before.header.stamp)
    if on_shutdown == 'release':
        assert (last.clamp_load, last.pedal_position) == (0.0, 1.0)
    else:
        assert (last.clamp_load, last.pedal_position) == (before.clamp_load, before.pedal_position)
    output = processes.output(player)
    assert 'published final clamp_load' in output
    assert 'Traceback' not in output and 'Error occurred' not in output   # a signal is no error


def test_bad_profile_at_startup_is_one_error_line_and_a_nonzero_exit(processes, tmp_path):
    bad = tmp_path / 'bad.csv'
    bad.write_text('time [s],pedal_position [1]\n0,0.5\n1,1.5\n')
    player = start_player(processes, f'profile:={bad}')
    assert player.wait(20) == 2
    assert processes.output(player).strip().splitlines() == \
        [f'profile_player: error: {bad}:3: pedal position 1.5 is outside [0, 1] (0 = released, 1 = fully depressed)']


def test_a_player_started_by_hand_exits_0_once_its_profile_and_the_release_are_out(processes, observer):
    """on_end exit (the default): the command at the profile's end, the on_shutdown release
    one period later, then exit 0 (before: it went on publishing the last value for good)."""
    player = start_player(processes, 'on_end:=exit', 'wait_for_subscriber:=player_observer')
    observer.wait_for_player()
    observer.wait(lambda: player.poll() is not None, timeout=20.0)
    assert player.returncode == 0, processes.output(player)
    observer.spin_for(0.3)
    profile = load_profile(shipped('gkinis2019_fig2'))
    stamps = observer.stamps_ns()
    assert stamps == [stamps[0] + k * PERIOD_NS for k in range(len(stamps))], 'every grid stamp'
    periods = round(profile.duration * 1e9 / PERIOD_NS)
    assert len(stamps) == periods + 2, 'profile time 0 .. duration, then the release'
    assert_follows(observer.messages[:-1], profile, origin_ns=stamps[0])
    release = observer.messages[-1]
    assert (release.clamp_load, release.pedal_position) == (0.0, 1.0)
    assert 'profile ended: published final clamp_load 0 N' in processes.output(player)


def test_on_end_hold_keeps_publishing_the_last_value(processes, observer):
    player = start_player(processes, 'on_end:=hold', 'profile:=hurried_takeoff',
                          'wait_for_subscriber:=player_observer')
    observer.wait_for_player()
    profile = load_profile(shipped('hurried_takeoff'))
    observer.wait(lambda: len(observer.messages) > round(profile.duration * 1e3) + 300)
    assert player.poll() is None
    assert observer.messages[-1].clamp_load == profile.clamp_load(profile.duration)
    assert processes.interrupt(player) == 0
