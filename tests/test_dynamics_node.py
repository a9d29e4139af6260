"""The installed dynamics_node: lockstep equals the pure DrivelineSimulator loop bit for bit,
realtime engagement driven by an independent publisher, every clamp_load guard reaction,
temperature fallback, divergence guard and bad parameters. Inputs come from an rclpy node
in the test (its own context and executor)."""
import math
import subprocess
import time

import numpy as np
import pytest
from clutch_msgs.msg import ClampLoad, ClutchContact, ClutchTemperatures, DrivelineState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock

from clutch_common.qos import SUITE_QOS
from clutch_common.stamps import join_ns
from clutch_dynamics.simulator import DrivelineSimulator

from harness import executable
from ros_bench import READER_QOS, TestNode, set_stamp, stamp_ns

pytestmark = pytest.mark.ros

PERIOD_NS = 1_000_000
TABLE_A1_N = (400.0, 900.0, 2250.0, 3750.0, 5000.0, 7000.0, 10000.0)
CONTACT_FIELDS = ('friction_torque', 'flywheel_speed', 'disc_speed', 'slip_speed', 'sliding_speed',
                  'friction_coefficient', 'clamp_load', 'lining_temperature', 'friction_power',
                  'friction_work')
STATE_FIELDS = ('engine_torque', 'resistive_torque', 'vehicle_speed')


def table_a1_ramp(t_s):
    """Table A1's clamp loads spread evenly over 0.5 s, linear in between, held after [N]."""
    return float(np.interp(t_s, np.linspace(0.0, 0.5, len(TABLE_A1_N)), TABLE_A1_N))


class DynamicsBench(TestNode):
    """A test-side node: publishes clamp_load / clutch_temperatures, collects the outputs."""

    def __init__(self):
        super().__init__('dynamics_node_test')
        self.states, self.contacts, self.clocks, self.diagnostics = [], [], [], []
        self.contact_callbacks = []
        self.subscriptions = [
            self.node.create_subscription(DrivelineState, 'driveline_state', self.states.append, READER_QOS),
            self.node.create_subscription(ClutchContact, 'clutch_contact', self.contact_callback, READER_QOS),
            self.node.create_subscription(Clock, '/clock', self.clocks.append, READER_QOS)]
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics_callback, 10)
        self.clamp_publisher = None
        self.temperature_publisher = None

    def contact_callback(self, msg):
        self.contacts.append(msg)
        for callback in self.contact_callbacks:
            callback(msg)

    def diagnostics_callback(self, msg):
        self.diagnostics.extend(s for s in msg.status if s.hardware_id == 'clutch_dynamics')

    def last_diagnostic(self):
        status = self.diagnostics[-1]
        return status, {kv.key: kv.value for kv in status.values}

    def connect(self, proc, processes, temperatures=False):
        """Outputs matched first, then the inputs (so lockstep starts with everything matched)."""
        outputs = self.subscriptions[:2]           # driveline_state, clutch_contact (/clock: lockstep)
        assert self.spin_until(lambda: all(s.get_publisher_count() >= 1 for s in outputs)
                               or proc.poll() is not None, 30.0), processes.output(proc)
        assert proc.poll() is None, processes.output(proc)
        self.clamp_publisher = self.node.create_publisher(ClampLoad, 'clamp_load', SUITE_QOS)
        publishers = [self.clamp_publisher]
        if temperatures:
            self.temperature_publisher = self.node.create_publisher(
                ClutchTemperatures, 'clutch_temperatures', SUITE_QOS)
            publishers.append(self.temperature_publisher)
        assert self.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in publishers), 20.0)

    def publish_clamp_load(self, stamp, load_N, source='profile_player'):
        msg = ClampLoad(clamp_load=load_N, pedal_position=math.nan, source_id=source)
        set_stamp(msg.header.stamp, stamp)
        self.clamp_publisher.publish(msg)

    def publish_temperature(self, stamp, disc_temperature_C):
        msg = ClutchTemperatures(disc_temperature=disc_temperature_C, lining='new')
        set_stamp(msg.header.stamp, stamp)
        self.temperature_publisher.publish(msg)


@pytest.fixture
def bench():
    bench = DynamicsBench()
    yield bench
    bench.close()


def start_node(processes, *parameters):
    args = ['--ros-args']
    for parameter in parameters:
        args += ['-p', parameter]
    return processes.start('clutch_dynamics', 'dynamics_node', *args)


def wait_exit(proc, processes, timeout_s=30.0):
    try:
        return proc.wait(timeout_s)
    except subprocess.TimeoutExpired:
        pytest.fail(f'dynamics_node did not exit:\n{processes.output(proc)}')


def clock_ns(clock):
    return join_ns(clock.clock.sec, clock.clock.nanosec)


def assert_finite(bench):
    for msg in bench.states:
        assert np.isfinite(msg.angle).all() and np.isfinite(msg.angular_velocity).all()
        assert np.isfinite(msg.angular_acceleration).all()
        assert all(math.isfinite(getattr(msg, f)) for f in STATE_FIELDS)
    for msg in bench.contacts:
        assert all(math.isfinite(getattr(msg, f)) for f in CONTACT_FIELDS)


def assert_equal_to_sample(state, contact, sample):
    """Exact (bit-for-bit) equality of the published messages with a DynamicsSample."""
    assert list(state.inertia_names) == list(sample.names)
    assert list(state.angle) == sample.angle.tolist()
    assert list(state.angular_velocity) == sample.omega.tolist()
    assert list(state.angular_acceleration) == sample.alpha.tolist()
    assert [getattr(state, f) for f in STATE_FIELDS] == [getattr(sample, f) for f in STATE_FIELDS]
    assert [getattr(contact, f) for f in CONTACT_FIELDS] == [getattr(sample, f) for f in CONTACT_FIELDS]
    assert contact.state == int(sample.mode) and contact.lining == sample.lining


def run_lockstep_table_a1(processes, bench, periods):
    node = start_node(processes, 'time_mode:=lockstep', 'thermal_coupling:=false',
                      f'duration_s:={periods * PERIOD_NS / 1e9}')
    bench.connect(node, processes)
    for k in range(periods + 1):
        bench.publish_clamp_load(k * PERIOD_NS, table_a1_ramp(k * PERIOD_NS / 1e9))
    end_ns = periods * PERIOD_NS
    assert bench.spin_until(lambda: len(bench.contacts) >= periods + 1
                            and len(bench.states) >= periods + 1 and bench.clocks
                            and clock_ns(bench.clocks[-1]) == end_ns, 30.0), processes.output(node)
    assert wait_exit(node, processes) == 0, processes.output(node)
    return list(bench.states), list(bench.contacts), list(bench.clocks)


def test_lockstep_equals_the_pure_simulator_loop_bit_for_bit_run_after_run(processes):
    periods = 400
    simulator = DrivelineSimulator.from_config()
    expected = [simulator.sample()]
    for k in range(periods):
        expected.append(simulator.advance((k + 1) * PERIOD_NS / 1e9,
                                          table_a1_ramp(k * PERIOD_NS / 1e9), 20.0))
    runs = []
    for _ in range(2):
        bench = DynamicsBench()
        try:
            runs.append(run_lockstep_table_a1(processes, bench, periods))
        finally:
            bench.close()
    for states, contacts, clocks in runs:
        assert [stamp_ns(m.header) for m in states] == [k * PERIOD_NS for k in range(periods + 1)]
        assert [stamp_ns(m.header) for m in contacts] == [k * PERIOD_NS for k in range(periods + 1)]
        # /clock: the time reached at the start of each thermal coupling block (10 ms by
        # default) and at the end, the same every run
        assert [clock_ns(c) for c in clocks] == [k * 10 * PERIOD_NS for k in range(periods // 10 + 1)]
        for state, contact, sample in zip(states, contacts, expected):
            assert_equal_to_sample(state, contact, sample)
    assert any(c.state == ClutchContact.STATE_LOCKED for c in runs[0][1])   # engagement happens


def test_lockstep_thermal_coupling_uses_the_temperature_of_each_period(processes, bench):
    periods = 60
    node = start_node(processes, 'time_mode:=lockstep', 'lining:=worn', f'duration_s:={periods / 1000}',
                      'thermal_coupling_period_s:=0.0')

    def answer(contact):          # the thermal node's part: same stamp, a made-up temperature
        stamp = stamp_ns(contact.header)
        bench.publish_temperature(stamp, 20.0 + stamp / PERIOD_NS * 0.5)
    bench.contact_callbacks.append(answer)
    bench.connect(node, processes, temperatures=True)
    for k in range(periods + 1):
        bench.publish_clamp_load(k * PERIOD_NS, 6000.0)
    assert bench.spin_until(lambda: len(bench.contacts) >= periods + 1, 30.0), processes.output(node)
    assert wait_exit(node, processes) == 0
    simulator = DrivelineSimulator.from_config(lining='worn')
    expected = [simulator.sample()] + [simulator.advance((k + 1) * PERIOD_NS / 1e9, 6000.0, 20.0 + 0.5 * k)
                                       for k in range(periods)]
    for state, contact, sample in zip(bench.states, bench.contacts, expected):
        assert_equal_to_sample(state, contact, sample)
    assert bench.contacts[-1].lining_temperature == 20.0 + 0.5 * (periods - 1)   # one-period lag


def test_every_bad_clamp_load_gets_its_reaction_and_no_nan_is_published(processes, bench):
    node = start_node(processes, 'time_mode:=lockstep', 'thermal_coupling:=false', 'duration_s:=0.01',
                      'stale_timeout_s:=0.0005')
    bench.connect(node, processes)
    assert bench.spin_until(lambda: bench.clocks, 10.0)     # started: commands are judged at t_k
    ms = PERIOD_NS
    for stamp, load, source in [
            (0, 1000.0, 'profile_player'),
            (1 * ms, math.nan, 'profile_player'), (1 * ms, math.inf, 'profile_player'),
            (1 * ms, -math.inf, 'profile_player'), (1 * ms, -5.0, 'profile_player'),
            (1 * ms, 50000.0, 'profile_player'),                 # clamped to 12 kN, used at t = 1 ms
            (2 * ms, 2000.0, 'intruder'),                        # wrong source
            (0, 3000.0, 'profile_player'),                       # older than the last accepted
            (5 * 10 ** 9, 3000.0, 'profile_player'),             # 5 s ahead: future
            (2 * ms, 2500.0, 'profile_player')]:
        bench.publish_clamp_load(stamp, load, source)
    assert bench.spin_until(lambda: len(bench.contacts) >= 4, 10.0)   # t_k = 3 ms is waited for
    bench.publish_clamp_load(2 * ms, 2600.0)       # 1 ms old > stale_timeout_s: stale
    bench.publish_clamp_load(3 * ms, 4000.0)
    bench.publish_clamp_load(10 * ms, 4000.0)
    assert bench.spin_until(lambda: len(bench.contacts) >= 11, 30.0), processes.output(node)
    assert wait_exit(node, processes) == 0
    # clamp load in use over period k is published with the sample stamped t_k+1
    assert [c.clamp_load for c in bench.contacts[1:]] == [1000.0, 12000.0, 2500.0] + [4000.0] * 7
    assert_finite(bench)
    assert bench.spin_until(lambda: bench.diagnostics and 'finished' in bench.diagnostics[-1].message, 5.0)
    status, values = bench.last_diagnostic()
    assert status.level == DiagnosticStatus.WARN
    assert {key: values[f'clamp_load {key}'] for key in (
        'accepted', 'clamped', 'non_finite', 'negative', 'wrong_source', 'stale', 'future')} == {
        'accepted': '4', 'clamped': '1', 'non_finite': '3', 'negative': '1', 'wrong_source': '1',
        'stale': '2', 'future': '1'}
    assert 'stale_timeout_s' in values['last input problem']


def test_realtime_engagement_from_an_external_controller_after_handover(processes, bench):
    """An intruder is ignored until accepted_source_id hands control to it at run time (the
    run lasts until the clutch has locked under the new controller, however slow the
    machine, and ends with Ctrl-C)."""
    node = start_node(processes, 'controller_wait_s:=0.0')
    bench.connect(node, processes)
    handover_at = []               # the ramp starts at the handover (a loaded machine is slow)

    def control():                 # a controller: the Table A1 ramp, system-clock stamps
        now = time.time_ns()
        ramp_s = (now - handover_at[0]) / 1e9 if handover_at else 0.0
        bench.publish_clamp_load(now, table_a1_ramp(max(ramp_s, 0.0)), 'test_controller')
    bench.node.create_timer(0.002, control)
    parameters = AsyncParameterClient(bench.node, 'dynamics_node')
    assert parameters.wait_for_services(10.0)
    assert bench.spin_until(lambda: len(bench.states) > 200, 10.0)   # the intruder has been heard
    rejected = parameters.set_parameters([Parameter('safe_clamp_load_N', value=20000.0)])
    assert bench.spin_until(rejected.done, 5.0)
    result = rejected.result().results[0]
    assert not result.successful and 'safe_clamp_load_N' in result.reason
    handover = parameters.set_parameters([Parameter('accepted_source_id', value='test_controller')])
    assert bench.spin_until(handover.done, 5.0) and handover.result().results[0].successful
    handover_at.append(time.time_ns())
    assert bench.spin_until(lambda: any(c.state == ClutchContact.STATE_LOCKED for c in bench.contacts),
                            60.0), processes.output(node)
    assert bench.spin_until(lambda: bench.diagnostics and
                            bench.last_diagnostic()[1]['current source'] == 'test_controller', 5.0)
    assert processes.interrupt(node) == 0
    bench.spin_for(0.5)
    origin = stamp_ns(bench.states[0].header)
    assert bench.contacts[0].clamp_load == 0.0      # before the handover the intruder is ignored
    assert_finite(bench)
    stamps = [stamp_ns(c.header) - origin for c in bench.contacts]
    assert stamps == [k * PERIOD_NS for k in range(len(stamps))], 'every period, on the grid from t = 0'
    status, values = bench.last_diagnostic()
    assert int(values['clamp_load wrong_source']) > 0 and int(values['clamp_load accepted']) > 0
    # the timing figures are in every report whose 1 s window had periods (the final one may not)
    assert any({'overruns', 'late periods', 'lateness p99 [ms]', 'tick jitter p99 [ms]'}
               <= {kv.key for kv in status.values} for status in bench.diagnostics)


def test_realtime_time_starts_at_the_first_command_of_the_controller(processes, bench):
    """t = 0 of a realtime run is on the grid of the accepted source's first clamp_load: a
    controller started late finds the engine at the start, not revved up."""
    node = start_node(processes, 'duration_s:=0.2', "accepted_source_id:=ecu")
    bench.connect(node, processes)
    bench.spin_for(1.0)
    assert not bench.states, 'no period before the controller is there'
    bench.publish_clamp_load(time.time_ns(), 123.0, 'intruder')
    bench.spin_for(0.2)
    assert not bench.states, 'another source does not start the time'
    first = time.time_ns()
    bench.publish_clamp_load(first, 2000.0, 'ecu')
    assert bench.spin_until(lambda: node.poll() is not None, 20.0), processes.output(node)
    origin = stamp_ns(bench.states[0].header)
    assert (origin - first) % PERIOD_NS == 0 and 0 <= origin - first <= 100 * PERIOD_NS, \
        't = 0 on the grid of the first command, at most the start-up time after it'
    assert [stamp_ns(m.header) - origin for m in bench.contacts] == [k * PERIOD_NS for k in range(201)]
    assert bench.contacts[1].clamp_load == 2000.0


def test_realtime_silence_ramps_the_clamp_load_to_the_safe_value(processes, bench):
    node = start_node(processes, 'duration_s:=0.6', "accepted_source_id:=''", 'input_timeout_s:=0.05',
                      'safe_ramp_rate_N_s:=25000.0')
    bench.connect(node, processes)
    bench.publish_clamp_load(time.time_ns(), 5000.0, 'anyone')
    assert bench.spin_until(lambda: node.poll() is not None, 30.0), processes.output(node)
    loads = [c.clamp_load for c in bench.contacts]
    first = loads.index(5000.0)
    ramp = loads[first:]
    assert max(a - b for a, b in zip(ramp, ramp[1:])) <= 25.0 + 1e-9      # never a step
    assert ramp[-1] == 0.0 and 4900.0 < max(ramp[1:]) and min(ramp[:50]) == 5000.0
    assert_finite(bench)
    status, values = bench.last_diagnostic()
    assert values['silence ramp active'] == 'True'


def test_realtime_lining_temperature_follows_clutch_temperatures_then_falls_back(processes, bench):
    node = start_node(processes, 'temperature_timeout_s:=0.1', 'controller_wait_s:=0.0')
    bench.connect(node, processes, temperatures=True)
    assert bench.spin_until(lambda: len(bench.contacts) > 50, 10.0)
    assert {c.lining_temperature for c in bench.contacts} == {20.0}       # default before any
    for _ in range(30):
        bench.publish_temperature(0, 80.0)
        bench.spin_until(lambda: False, 0.01)
    temperatures = [c.lining_temperature for c in bench.contacts]

    def heated_then_default():
        temperatures[:] = [c.lining_temperature for c in bench.contacts]
        return 80.0 in temperatures and temperatures[-1] == 20.0 \
            and temperatures.index(80.0) < len(temperatures) - 1
    # used while they come, then (silence > 0.1 s) the default again
    assert bench.spin_until(heated_then_default, 20.0), sorted(set(temperatures))
    # the next 1 Hz diagnostics after the silence (an earlier one may still say 'clutch_temperatures')
    assert bench.spin_until(lambda: bench.diagnostics and 'silent' in
                            bench.last_diagnostic()[1]['temperature source'], 3.0)
    assert processes.interrupt(node) == 0                                  # Ctrl-C: exit 0


def test_divergence_stops_with_an_error_and_never_publishes_nan(processes, bench):
    node = start_node(processes, 'step_s:=0.001', 'time_mode:=lockstep',   # dop853: 220 us
                      'thermal_coupling:=false')
    bench.connect(node, processes)
    for k in range(100):
        bench.publish_clamp_load(k * PERIOD_NS, 5000.0)
    assert bench.spin_until(lambda: node.poll() is not None, 20.0), processes.output(node)
    assert node.returncode == 1 and 'divergence' in processes.output(node)
    assert 'beyond the stability limit of dop853' in processes.output(node)     # said at start
    assert 2 <= len(bench.contacts) < 100
    assert_finite(bench)
    assert bench.spin_until(lambda: any(s.level == DiagnosticStatus.ERROR for s in bench.diagnostics), 3.0)


@pytest.mark.parametrize('parameter, message', [
    ('time_mode:=sometimes', 'time_mode'), ('publish_rate_hz:=-5.0', 'publish_rate_hz'),
    ('lining:=/nonexistent/lining.csv', 'lining.csv'), ('step_s:=0.01', 'step_s'),
    ('safe_clamp_load_N:=50000.0', 'safe_clamp_load_N'), ('damping_model:=magic', 'damping')])
def test_bad_parameters_exit_2_with_a_one_line_message(parameter, message):
    result = subprocess.run([str(executable('clutch_dynamics', 'dynamics_node')), '--ros-args', '-p',
                             parameter], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert 'Traceback' not in result.stderr
    errors = [line for line in result.stderr.splitlines() if 'error' in line]
    assert len(errors) == 1 and message in errors[0]


def test_lockstep_initial_state_waits_for_every_known_subscriber(processes):
    """Inputs and outputs appear at once (the race of a recorder started with the run): the
    t = 0 state and /clock still reach every subscriber, run after run."""
    for _ in range(2):
        bench = DynamicsBench()
        try:
            node = start_node(processes, 'time_mode:=lockstep', 'thermal_coupling:=false',
                              'duration_s:=0.003')
            bench.clamp_publisher = bench.node.create_publisher(ClampLoad, 'clamp_load', SUITE_QOS)
            assert bench.spin_until(lambda: bench.clamp_publisher.get_subscription_count() >= 1, 30.0), \
                processes.output(node)
            for k in range(4):
                bench.publish_clamp_load(k * PERIOD_NS, 1000.0)
            assert bench.spin_until(lambda: len(bench.contacts) >= 4 and len(bench.states) >= 4
                                    and bench.clocks and clock_ns(bench.clocks[-1]) == 3 * PERIOD_NS,
                                    30.0), processes.output(node)
            assert wait_exit(node, processes) == 0, processes.output(node)
            for messages in (bench.states, bench.contacts):
                assert [stamp_ns(m.header) for m in messages] == [k * PERIOD_NS for k in range(4)]
            assert [clock_ns(c) for c in bench.clocks][0] == 0
        finally:
            bench.close()


def test_lockstep_future_and_off_grid_temperatures_are_dropped_and_counted(processes, bench):
    """A hostile clutch_temperatures publisher cannot grow the pending-temperature map."""
    periods = 5
    node = start_node(processes, 'time_mode:=lockstep', f'duration_s:={periods / 1000}',
                      'future_tolerance_s:=0.01', 'thermal_coupling_period_s:=0.0')

    def answer(contact):
        bench.publish_temperature(stamp_ns(contact.header), 20.0)
    bench.connect(node, processes, temperatures=True)
    assert bench.spin_until(lambda: bench.contacts, 10.0), processes.output(node)   # t_k = 0
    for i in range(200):
        bench.publish_temperature(10 ** 9 + i * PERIOD_NS, 99.0)      # 1 s ahead > 10 ms
        bench.publish_temperature(i * 1000 + 7, 99.0)                 # between grid points
    for k in range(1, 8):
        bench.publish_temperature(k * PERIOD_NS, 99.0)                # 2 of them beyond the end
    bench.spin_for(0.5)
    bench.publish_temperature(0, 20.0)
    bench.contact_callbacks.append(answer)
    for k in range(periods + 1):
        bench.publish_clamp_load(k * PERIOD_NS, 6000.0)
    assert wait_exit(node, processes) == 0, processes.output(node)
    assert bench.spin_until(lambda: len(bench.contacts) >= periods + 1, 10.0), processes.output(node)
    assert bench.spin_until(lambda: bench.diagnostics and 'finished' in bench.diagnostics[-1].message, 5.0)
    status, values = bench.last_diagnostic()
    assert (values['clutch_temperatures future'], values['clutch_temperatures off_grid']) == ('200', '200')
    assert values['clutch_temperatures pending'] == '3'      # 5, 6, 7 ms: at and after the end
    # the grid stamps ahead (99 degC) were kept and used, period by period
    assert [c.lining_temperature for c in bench.contacts[2:]] == [99.0] * (periods - 1)


INSTALLED_PARAMS_FILE = executable('clutch_dynamics', 'dynamics_node').parents[2] / \
    'share' / 'clutch_dynamics' / 'config' / 'dynamics.yaml'


@pytest.mark.parametrize('mode', ['realtime', 'lockstep'])
def test_node_comes_up_with_the_installed_example_params_file(processes, bench, mode):
    # start_wait_s: the node must wait for this bench to match (discovery in a domain that
    # earlier tests of the module used can take longer than the 1 s default)
    node = processes.start('clutch_dynamics', 'dynamics_node', '--ros-args', '--params-file',
                           INSTALLED_PARAMS_FILE, '-p', f'time_mode:={mode}', '-p', 'duration_s:=0.05',
                           '-p', 'start_wait_s:=20.0', '-p', 'controller_wait_s:=0.0')
    if mode == 'realtime':
        assert bench.spin_until(lambda: len(bench.states) >= 51, 30.0), processes.output(node)
        assert wait_exit(node, processes) == 0, processes.output(node)
    else:
        assert bench.spin_until(lambda: any('waiting for peers' in s.message for s in bench.diagnostics),
                                20.0), processes.output(node)
        assert node.poll() is None


@pytest.mark.parametrize('mode, policy', [('realtime', 'SCHED_FIFO'), ('lockstep', 'SCHED_OTHER')])
def test_realtime_mode_asks_for_sched_fifo_by_default(processes, mode, policy):
    """Like ros2_control's controller manager: realtime runs under SCHED_FIFO (the default
    realtime_priority) with locked memory where the process may (the tests run as root);
    lockstep keeps the normal scheduler; realtime_priority:=0 switches it off."""
    import os
    for parameters, expected in (((f'time_mode:={mode}',), policy),
                                 ((f'time_mode:={mode}', 'realtime_priority:=0'), 'SCHED_OTHER')):
        node = start_node(processes, *parameters, 'controller_wait_s:=60.0', 'start_wait_s:=60.0')
        processes.wait_for_output(node, 'ready:')
        assert getattr(os, expected) == os.sched_getscheduler(node.pid), processes.output(node)
        said = 'real-time scheduling: SCHED_FIFO priority 50, memory locked' in processes.output(node)
        assert said == (expected == 'SCHED_FIFO'), processes.output(node)
        assert processes.interrupt(node) == 0


def test_a_refused_real_time_scheduling_is_one_warn_and_the_normal_scheduler(monkeypatch):
    import os
    from clutch_common import realtime

    class Logger:
        def __init__(self):
            self.lines = []

        def warn(self, text):
            self.lines.append(('WARN', text))

        def info(self, text):
            self.lines.append(('INFO', text))

    def refuse(*args):
        raise PermissionError(1, 'Operation not permitted')
    monkeypatch.setattr(os, 'sched_setscheduler', refuse)
    monkeypatch.setattr(realtime, 'lock_memory', lambda: 'mlockall refused (test); memory not locked')
    logger = Logger()
    assert realtime.apply(realtime.DEFAULT_PRIORITY, logger) is False
    assert len(logger.lines) == 1 and logger.lines[0][0] == 'WARN'
    assert 'running with the normal scheduler' in logger.lines[0][1] and 'mlockall' in logger.lines[0][1]
