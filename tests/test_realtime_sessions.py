"""Realtime as a user runs it: every node its own executable started one by one with its
shipped defaults (what `ros2 run` does), in any order, and long sessions.

Start orders (thermal first, recorder last, thermal late, player first): the heat of all
friction work reaches the thermal books (or the thermal node books it late and says so on
/diagnostics), time starts at the player's first command whoever came first, and the bag
holds one clutch_temperatures per clutch_contact and one clamp_load per period. Sessions:
the dynamics node alone with the clutch open for 32 s holds the engine at idle; eight cycles
of the consecutive-engagement profile (take-off, brake to rest, engine back to idle) stay
physical and agree with the offline simulation of the same profile.
"""
import math
import re
import subprocess
import time

import numpy as np
import pytest
from clutch_msgs.msg import ClutchContact, ClutchTemperatures

from clutch_bag.bag_reader import BagReader, MessageDecoder
from clutch_bag.engagement import collect
from clutch_dynamics.engagement_metrics import report
from clutch_bringup import coupled, coupled_metrics
from clutch_common.qos import SUITE_QOS
from clutch_driver_input.profiles import find_profile, load_profile

from harness import executable
from ros_bench import TestNode, stamp_ns

pytestmark = pytest.mark.ros

PERIOD_NS = 1_000_000
DURATION_S = 1.5
PROFILE = 'gkinis2019_fig2'
COUPLING_PERIODS = 10            # the dynamics node's default thermal_coupling_period_s, 10 ms
IDLE_RAD_S = 100.0               # engine_idle_speed_rad_s of the shipped parameters
CUTOFF_RAD_S = 470.0             # engine_cutoff_speed_rad_s
INITIAL_C = 20.0                 # thermal_node initial_temperature_C
WARN = 1                         # DiagnosticStatus.WARN as read from a bag


def ros_run(processes, package, name, *parameters, ros_args=()):
    """The executable as `ros2 run package name --ros-args -p ...` starts it."""
    args = ['--ros-args', *ros_args]
    for parameter in parameters:
        args += ['-p', parameter]
    return processes.start(package, name, *args)


def dynamics(processes, *parameters, duration_s=DURATION_S):
    return ros_run(processes, 'clutch_dynamics', 'dynamics_node', f'duration_s:={duration_s}', *parameters)


def thermal(processes, *parameters):
    # as run_suite sets it: contacts are taken (and t = 0 comes) once the recorder hears the
    # answers, so the bag holds one from the first contact on
    return ros_run(processes, 'clutch_thermal', 'thermal_node', 'wait_for_subscribers:=recorder',
                   *parameters)


def player(processes):
    # the session outlasts the profile (1 s): its last value holds; its first command waits
    # for the recorder too (a recorder that found clamp_load late missed the first 43 in CI);
    # both as run_suite has it
    return ros_run(processes, 'clutch_driver_input', 'profile_player', f'profile:={PROFILE}',
                   'on_end:=hold', 'wait_for_subscriber:=dynamics_node,recorder')


def recorder(processes, bag):
    return ros_run(processes, 'clutch_bag', 'recorder', f'output:={bag}')


class ContactWatch(TestNode):
    """Sees the dynamics node's clutch_contact (to start a node at a known simulated time)
    and counts the thermal node's answers."""

    def __init__(self):
        super().__init__('start_order_watch')
        self.last_ns = None
        self.first_ns = None
        self.answers = 0
        self.node.create_subscription(ClutchContact, 'clutch_contact', self.callback, SUITE_QOS)
        self.node.create_subscription(ClutchTemperatures, 'clutch_temperatures', self.answer_callback,
                                      SUITE_QOS)

    def callback(self, msg):
        self.last_ns = stamp_ns(msg.header)
        self.first_ns = self.first_ns or self.last_ns

    def answer_callback(self, msg):
        self.answers += 1

    def simulated_s(self):
        return 0.0 if self.first_ns is None else (self.last_ns - self.first_ns) / 1e9


def end_session(processes, nodes, dynamics_proc, timeout_s=60.0, stop_dynamics=False):
    """Wait for the dynamics node's end (duration_s; stop_dynamics: Ctrl-C it now), then
    Ctrl-C the rest, recorder last."""
    if stop_dynamics:
        assert processes.interrupt(dynamics_proc, 30.0) == 0, processes.output(dynamics_proc)
    try:
        assert dynamics_proc.wait(timeout_s) == 0, processes.output(dynamics_proc)
    except subprocess.TimeoutExpired:
        pytest.fail(f'dynamics_node did not finish:\n{processes.output(dynamics_proc)}')
    time.sleep(0.5)                              # the thermal node answers the final state
    for proc in sorted(nodes, key=lambda p: p.args[0].endswith('recorder')):
        assert processes.interrupt(proc, 30.0) == 0, processes.output(proc)


def read_bag(bag):
    """{topic: [decoded messages]} of the suite's topics, and the thermal node's statuses."""
    decoder = MessageDecoder()
    out = {}
    for raw in BagReader(bag, progress=False).messages():
        out.setdefault(raw.channel.topic, []).append(decoder.decode(raw))
    statuses = [s for array in out.get('/diagnostics', []) for s in array.status
                if s.hardware_id == 'clutch_thermal']
    return out, statuses


def values(status):
    return {kv.key: kv.value for kv in status.values}


def assert_every_joule_and_one_message_each(messages, late_expected):
    contacts, temperatures = messages['/clutch_contact'], messages['/clutch_temperatures']
    work = contacts[-1].friction_work
    assert work > 1000.0, 'the clutch engaged'
    # the thermal node's books: every joule of friction work is heat generated, once
    assert temperatures[-1].heat_generated == pytest.approx(work, rel=1e-9)
    assert stamp_ns(temperatures[-1].header) == stamp_ns(contacts[-1].header)
    assert max(t.disc_temperature for t in temperatures) > INITIAL_C + 0.3
    if not late_expected:
        # one answer per contact, each at its contact's stamp, from t = 0 on
        periods = round(DURATION_S * 1e9 / PERIOD_NS)
        assert [stamp_ns(c.header) for c in contacts] == [stamp_ns(t.header) for t in temperatures]
        assert len(contacts) == periods + 1
        # one command per period: stamped on the player's grid, none missing from the first on
        loads = [stamp_ns(c.header) for c in messages['/clamp_load']]
        steps = set(np.diff(loads))
        assert steps == {PERIOD_NS}, f'clamp_load stamp steps {sorted(steps)[:5]} [ns]'
        assert loads[0] <= stamp_ns(contacts[0].header) and loads[-1] >= stamp_ns(contacts[-1].header)


#: start orders: (node, pause [s] after starting it); the dynamics node waits for the
#: recorder and the thermal node to subscribe, the thermal node for the recorder
#: (wait_for_subscribers), as run_suite sets it
ORDERS = {
    'thermal first, 3 s before the others': (('thermal', 3.0), ('recorder', 0.0), ('dynamics', 0.0),
                                              ('player', 0.0)),
    'recorder last': (('dynamics', 0.0), ('player', 0.0), ('thermal', 0.0), ('recorder', 2.0)),
    'player first, 2 s before the others': (('player', 2.0), ('recorder', 0.0), ('thermal', 0.0),
                                            ('dynamics', 0.0)),
}


@pytest.mark.parametrize('order', list(ORDERS))
def test_any_start_order_books_every_joule_and_starts_time_at_the_first_command(processes, tmp_path,
                                                                                  order):
    bag = tmp_path / 'bag'
    starters = {'thermal': lambda: thermal(processes), 'recorder': lambda: recorder(processes, bag),
                'player': lambda: player(processes),
                'dynamics': lambda: dynamics(processes, 'wait_for_subscribers:=recorder,thermal_node')}
    nodes = {}
    for name, pause_s in ORDERS[order]:
        nodes[name] = starters[name]()
        time.sleep(pause_s)
    end_session(processes, [p for n, p in nodes.items() if n != 'dynamics'], nodes['dynamics'])
    messages, statuses = read_bag(bag)
    assert_every_joule_and_one_message_each(messages, late_expected=False)
    assert float(values(statuses[-1])['heat booked late [J]']) == 0.0
    # t = 0 is on the player's grid at its first command (or the first grid point after
    # the dynamics node was ready): the engagement is the offline one from there
    offset = (stamp_ns(messages['/clutch_contact'][0].header) - stamp_ns(messages['/clamp_load'][0].header))
    assert offset % PERIOD_NS == 0 and 0 <= offset <= 50 * PERIOD_NS, offset
    periods = round(DURATION_S * 1e9 / PERIOD_NS)
    profile = coupled.profile_loads(load_profile(find_profile(PROFILE)), offset // PERIOD_NS + periods)
    held = np.array([c.clamp_load for c in messages['/clutch_contact'][1:]])   # period k's, at t_k+1
    # the node holds the profile's commands (a rising ramp) in their order and none before
    # its stamp: a command a busy player sent late is held periods later, never early
    on_grid = profile[offset // PERIOD_NS:]
    assert np.isin(held, profile).all() and np.all(held <= on_grid) and np.all(np.diff(held) >= 0)
    recorded = report(collect(bag, progress=False))
    expected = coupled_metrics.report(coupled.simulate(held, coupling_periods=COUPLING_PERIODS))
    assert recorded['lockup_times_s'] and expected['final_lockup_s'] is not None
    assert recorded['lockup_times_s'][-1] == pytest.approx(expected['final_lockup_s'], abs=0.005)
    assert recorded['friction_work_J'] == pytest.approx(expected['friction_work_J'], rel=0.02)


def test_a_thermal_node_started_during_the_run_books_the_earlier_work_and_says_so(processes, tmp_path):
    bag = tmp_path / 'bag'
    rec = recorder(processes, bag)
    # the run goes on until the late thermal node has answered a second of contacts (0 =
    # until stopped): on a loaded machine a thermal node started 0.3 s into the run took
    # over 3.7 s, and once over 8 s, to come up
    dyn = dynamics(processes, 'wait_for_subscribers:=recorder', duration_s=0.0)
    play = player(processes)
    watch = ContactWatch()
    try:
        assert watch.spin_until(lambda: watch.simulated_s() > 0.3, 30.0), processes.output(dyn)
        late = thermal(processes)
        assert watch.spin_until(lambda: watch.answers >= 1000, 60.0), processes.output(late)
    finally:
        watch.close()
    end_session(processes, [play, late, rec], dyn, stop_dynamics=True)
    messages, statuses = read_bag(bag)
    assert_every_joule_and_one_message_each(messages, late_expected=True)
    # booked late: the friction work carried by the first contact it heard (its WARN line
    # names the stamp; the recorder may have missed the first answers of a new publisher)
    late_J = float(values(statuses[-1])['heat booked late [J]'])
    said = re.search(r'first clutch_contact \(stamp ([0-9.]+) s\) carries ([0-9.e+-]+) J',
                     processes.output(late))
    assert said, processes.output(late)
    heard_ns = round(float(said.group(1)) * 1e9)
    carried = next(c.friction_work for c in messages['/clutch_contact']
                   if abs(stamp_ns(c.header) - heard_ns) < 1000)
    assert carried > 0.0 and float(said.group(2)) == carried
    assert late_J == pytest.approx(carried, abs=1e-3)
    assert any('booked late' in s.message and s.level == WARN for s in statuses), \
        [s.message for s in statuses]


# ---------------------------------------------------------------- long sessions

#: wall = simulated seconds of both sessions: eight 4 s cycles of the Fig. 8 series (take-off,
#: hold, release with the brake on, braked idle), long enough for the idle governor to settle
SESSION_S = 32.0
CONSECUTIVE_PROFILE = 'gkinis2019_fig8_consecutive'


@pytest.fixture(scope='module')
def sessions(tmp_path_factory):
    """Two realtime sessions at once, each in a namespace of its own: the dynamics node
    alone with the clutch open (no controller: it starts with the clutch open after
    controller_wait_s) and the consecutive-engagement profile through the composed suite."""
    from harness import ProcessGroup
    tmp = tmp_path_factory.mktemp('sessions')
    group = ProcessGroup(tmp)
    try:
        open_bag = tmp / 'open'
        ns = ('-r', '__ns:=/open')
        ros_run(group, 'clutch_bag', 'recorder', f'output:={open_bag}', ros_args=ns)
        alone = ros_run(group, 'clutch_dynamics', 'dynamics_node', f'duration_s:={SESSION_S}',
                        'controller_wait_s:=1.0', 'wait_for_subscribers:=recorder', ros_args=ns)
        suite = group.spawn('run_suite', [executable('clutch_bringup', 'run_suite'), 'engagement_realtime',
                                          '--profile', CONSECUTIVE_PROFILE, '--namespace', '/consecutive',
                                          '--composed', '--duration', f'{SESSION_S:g}', '--output-dir', tmp,
                                          '--name', 'consecutive'])
        assert suite.wait(300) == 0, group.output(suite)
        assert alone.wait(120) == 0, group.output(alone)
        group.interrupt(group.procs[0], 30.0)
        yield {'open': open_bag, 'consecutive': tmp / 'consecutive', 'alone': group.output(alone)}
    finally:
        group.close()


def driveline(bag):
    decoder = MessageDecoder()
    speeds, vehicle = [], []
    engine = None
    for raw in BagReader(bag, progress=False).messages():
        if raw.channel.topic.endswith('/driveline_state'):
            msg = decoder.decode(raw)
            engine = list(msg.inertia_names).index('engine') if engine is None else engine
            speeds.append(msg.angular_velocity[engine])
            vehicle.append(msg.vehicle_speed)
    return np.array(speeds), np.array(vehicle)


def test_the_dynamics_node_alone_holds_the_engine_at_idle_through_a_long_session(sessions):
    engine, vehicle = driveline(sessions['open'])
    assert len(engine) == round(SESSION_S * 1e9 / PERIOD_NS) + 1
    assert np.isfinite(engine).all()
    assert engine.max() < CUTOFF_RAD_S and engine.min() > 0.5 * IDLE_RAD_S
    assert abs(np.mean(engine[-10000:]) - IDLE_RAD_S) < 5.0, 'the idle governor holds idle'
    assert np.max(np.abs(vehicle)) < 1e-6, 'the clutch is open: the vehicle stands'
    assert 'clutch open' in sessions['alone'], 'the start without a controller is said'


def test_consecutive_engagements_stay_physical_and_agree_with_the_offline_series(sessions):
    engine, vehicle = driveline(sessions['consecutive'])
    assert np.isfinite(engine).all() and np.isfinite(vehicle).all()
    assert engine.max() < CUTOFF_RAD_S and vehicle.max() < 15.0 and vehicle.min() > -0.1
    recorded = report(collect(sessions['consecutive'], progress=False))
    profile = load_profile(find_profile(CONSECUTIVE_PROFILE))
    periods = round(SESSION_S * 1e9 / PERIOD_NS)
    expected = coupled_metrics.report(coupled.simulate(
        coupled.profile_loads(profile, periods), **coupled.profile_driver_inputs(profile, periods)))
    # every one of the 8 engagements locks up when the offline one does (within the start
    # offset and jitter of a realtime run); a release may add a brief re-lock, a marginal
    # event that a period's jitter decides (the offline series has none)
    for offline_lockup in expected['lockup_times_s']:
        assert min(abs(t - offline_lockup) for t in recorded['lockup_times_s']) < 0.05, \
            (offline_lockup, recorded['lockup_times_s'])
    assert recorded['friction_work_J'] == pytest.approx(expected['friction_work_J'], rel=0.02)
    assert recorded['peak_disc_temperature_C'] == pytest.approx(expected['peak_disc_temperature_C'], abs=1.0)
    assert math.isfinite(recorded['energy_balance_residual_J'])


# ------------------------------------------------- a recorder and a thermal node starved

#: an rclpy subscriber in a process of its own, as `ros2 topic hz` is: reliable keep-last 10
#: here (hz subscribes best effort, echo reliable), the default executor, Python per message
CLI_LIKE_SUBSCRIBER = '''
import sys, rclpy
from rclpy.qos import QoSProfile
from clutch_msgs.msg import DrivelineState
rclpy.init()
node = rclpy.create_node(sys.argv[1])
node.create_subscription(DrivelineState, 'driveline_state', lambda data: None, QoSProfile(depth=10), raw=True)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
'''
STARVED_PERIOD_NS = 2_000_000       # 500 Hz: half the CPU of the suite's 1 kHz
STARVED_RUN_S = 12.0
#: 1250 periods: more than a history of 1000, less than 10 000; and less than the suite's
#: shared-memory watchdog (clutch_common.fast_dds_profile), which a longer stop outlasts
STOPPED_S = 2.5


class CatchUpWatch(TestNode):
    """The thermal node's and the recorder's counts, from their /diagnostics (the recorder's
    for the report of a failure)."""

    def __init__(self):
        from diagnostic_msgs.msg import DiagnosticArray
        super().__init__('catch_up_watch')
        self.thermal, self.recorder = {}, []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.callback, 100)

    def callback(self, array):
        for status in array.status:
            if status.hardware_id == 'clutch_thermal':
                self.thermal = values(status)
            elif status.name.endswith('bag recording'):
                received = values(status)['received']
                if not self.recorder or self.recorder[-1][1] != received:
                    self.recorder.append((time.monotonic(), received))

    def caught_up(self, contacts):
        """The thermal node answered every contact (the recorder takes its own backlog at
        Ctrl-C; the player goes on publishing until then)."""
        return self.thermal.get('published temperatures') == str(contacts)


def grid_gaps(messages, topic, period_ns):
    """Stamps missing from a topic's period grid between its first and last message."""
    stamps = np.array([stamp_ns(m.header) for m in messages[topic]])
    steps = np.diff(stamps)
    assert np.all(steps % period_ns == 0) and np.all(steps > 0), topic
    return int(np.sum(steps // period_ns - 1))


def test_a_recorder_and_a_thermal_node_starved_for_seconds_lose_no_period(processes, tmp_path):
    """Issue 24: nodes started one by one (ros2 run), a CLI-like rclpy subscriber on
    driveline_state, and the recorder and then the thermal node stopped (SIGSTOP) for 2.5 s
    each, longer than the publishers' history of 1000 periods: the recorder lost the
    periods of each output it was behind by (and counted none of clutch_contact), the
    thermal node lost contacts and answered them with no temperatures. The publishers now
    keep 10 000, the thermal node reads as deep, the recorder takes its backlog before it
    closes: the bag holds every period of every output from t = 0 to the end, the
    recorder reports no loss, the thermal node no missed contact. 500 Hz, so that a
    machine shared with other work keeps up with the catch-up. With 5 s stops and
    rmw_fastrtps's 1 s shared-memory watchdog the recorder got nothing from the thermal node
    after the stops in 8 of 19 runs; the suite's watchdog is 3 s
    (clutch_common.fast_dds_profile), and the stops stay below it."""
    import os
    import signal
    import sys
    bag = tmp_path / 'bag'
    period = f'{STARVED_PERIOD_NS / 1e9!r}'
    rec = recorder(processes, bag)
    therm = thermal(processes, f'period_s:={period}')
    processes.spawn('cli_subscriber', [sys.executable, '-c', CLI_LIKE_SUBSCRIBER, 'cli_subscriber'])
    dyn = dynamics(processes, 'wait_for_subscribers:=recorder,thermal_node',
                   f'publish_rate_hz:={1e9 / STARVED_PERIOD_NS!r}', 'thermal_coupling_period_s:=0.0',
                   duration_s=STARVED_RUN_S)
    play = ros_run(processes, 'clutch_driver_input', 'profile_player', f'profile:={PROFILE}',
                   'on_end:=hold', f'period_s:={period}')
    processes.wait_for_output(dyn, 'realtime: t = 0', timeout_s=60.0)
    for proc in (rec, therm):
        time.sleep(1.0)
        os.killpg(proc.pid, signal.SIGSTOP)
        time.sleep(STOPPED_S)
        os.killpg(proc.pid, signal.SIGCONT)
    periods = round(STARVED_RUN_S * 1e9 / STARVED_PERIOD_NS)
    watch = CatchUpWatch()
    try:
        assert dyn.wait(120) == 0, processes.output(dyn)
        assert watch.spin_until(lambda: watch.caught_up(periods + 1), 60.0), (watch.thermal, watch.recorder)
    finally:
        watch.close()
    end_session(processes, [play, therm, rec], dyn)
    output = processes.output(rec)
    summary = next(line for line in output.splitlines() if ' lost ' in line)
    messages, statuses = read_bag(bag)
    gaps = {topic: grid_gaps(messages, topic, STARVED_PERIOD_NS) for topic in
            ('/driveline_state', '/clutch_contact', '/clutch_temperatures', '/clamp_load')}
    assert gaps == dict.fromkeys(gaps, 0), (gaps, summary)
    assert ' lost 0 ' in summary, summary
    assert len(messages['/clutch_contact']) == len(messages['/clutch_temperatures']) == periods + 1
    assert values(statuses[-1])['missed contacts'] == '0', values(statuses[-1])
    assert 'clutch_contact missing' not in processes.output(therm)
