"""The installed thermal_node against the pure network: every contact answered, bad input,
lining mismatch, silences and start orders with exact energy books. Contacts are published
from an rclpy node in the test."""
import math

import pytest
from clutch_msgs.msg import ClutchContact, ClutchTemperatures
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from clutch_common.stamps import join_ns
from clutch_thermal.network import ThermalNetwork

from harness import executable
from ros_bench import TestNode, set_stamp

pytestmark = pytest.mark.ros

QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                 reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
PERIOD_NS = 1_000_000
FIELDS = ('disc_temperature', 'flywheel_temperature', 'pressure_plate_temperature', 'heat_generated',
          'heat_stored', 'heat_convected', 'heat_conducted_out')


class ContactBench(TestNode):
    """A test-side node in its own context: publishes contacts, collects answers and diagnostics."""

    def __init__(self):
        super().__init__('thermal_node_test')
        self.publisher = self.node.create_publisher(ClutchContact, 'clutch_contact', QOS)
        self.temperatures, self.diagnostics = [], []
        self.subscription = self.node.create_subscription(
            ClutchTemperatures, 'clutch_temperatures', self.temperatures.append, QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics_callback, 10)

    def diagnostics_callback(self, msg):
        self.diagnostics.extend(s for s in msg.status if s.hardware_id == 'clutch_thermal')

    def connect(self):
        assert self.spin_until(lambda: self.publisher.get_subscription_count() >= 1
                               and self.subscription.get_publisher_count() >= 1, 20.0), \
            'thermal_node did not come up'
        self.settle_matches()

    def publish(self, stamp_ns, work_J, power_W, flywheel=100.0, disc=40.0, lining='new'):
        msg = ClutchContact()
        set_stamp(msg.header.stamp, stamp_ns)
        msg.friction_work, msg.friction_power = work_J, power_W
        msg.flywheel_speed, msg.disc_speed, msg.lining = flywheel, disc, lining
        self.publisher.publish(msg)


@pytest.fixture
def bench():
    bench = ContactBench()
    yield bench
    bench.close()


def stamp_ns(msg):
    return join_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)


def take_off(k):
    """Friction power [W] of period k: 16 kW decaying linearly to 0 over 0.5 s."""
    return max(16000.0 * (1.0 - k / 500.0), 0.0)


def test_every_contact_is_answered_with_the_pure_model_numbers(processes, bench):
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args', '-p', 'lining:=worn')
    bench.connect()
    network = ThermalNetwork.from_config(lining='worn')
    t0_ns, work, expected = 2 * 1_000_000_000, 0.0, []
    expected.append(network.sample())
    bench.publish(t0_ns, 0.0, take_off(0), disc=0.0, lining='worn')
    for k in range(1, 301):
        work += take_off(k) * 1e-3
        flywheel, disc = 100.0 - 0.05 * k, 0.3 * k
        bench.publish(t0_ns + k * PERIOD_NS, work, take_off(k), flywheel, disc, lining='worn')
        # the node's time starts at its first contact
        expected.append(network.advance(k * PERIOD_NS / 1e9, work, flywheel, disc))
    assert bench.spin_until(lambda: len(bench.temperatures) >= 301, 20.0), \
        f'{len(bench.temperatures)} of 301 answered\n' + processes.output(node)
    assert [stamp_ns(m) for m in bench.temperatures] == [t0_ns + k * PERIOD_NS for k in range(301)]
    for got, want in zip(bench.temperatures, expected):
        assert [getattr(got, f) for f in FIELDS] == [getattr(want, f) for f in FIELDS]
        assert got.lining == 'worn'
    assert processes.interrupt(node) == 0


def test_bad_contacts_are_rejected_with_a_diagnostic_and_their_work_booked_by_the_next(processes, bench):
    node = processes.start('clutch_thermal', 'thermal_node')
    bench.connect()
    nan = float('nan')
    # (4, 0.05) breaks the session (less work): answered with the temperatures held, and
    # rejected when the next contact of its own does not continue it; (4, 0.4) repeats a
    # stamp (dropped); (3, 0.4) goes back (answered held, rejected when (6, 0.6) continues
    # the session)
    sequence = [(0, 0.0, 100.0), (1, 0.1, 100.0), (2, nan, 100.0), (3, 0.3, -5.0),
                (4, 0.05, 100.0), (4, 0.4, 100.0), (3, 0.4, 100.0), (5, 0.5, nan), (6, 0.6, 100.0)]
    for k, work, power in sequence:
        bench.publish(k * PERIOD_NS, work, power)
    bench.publish(7 * PERIOD_NS, 0.7, 100.0, flywheel=math.inf)
    assert bench.spin_until(lambda: len(bench.temperatures) >= 9, 20.0), processes.output(node)

    def counts():
        return [{kv.key: kv.value for kv in s.values} for s in bench.diagnostics]
    assert bench.spin_until(lambda: any(c['rejected contacts'] == '7' for c in counts()), 5.0)
    assert [stamp_ns(m) // PERIOD_NS for m in bench.temperatures] == [0, 1, 2, 3, 4, 3, 5, 6, 7]
    for msg in bench.temperatures:
        assert all(math.isfinite(getattr(msg, f)) for f in FIELDS)
    # a rejected contact books no heat; the next good one books all the work it missed
    heat = [m.heat_generated for m in bench.temperatures]
    assert heat == pytest.approx([0.0, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.6, 0.6])
    assert any(s.level == DiagnosticStatus.WARN and 'rejected' in s.message for s in bench.diagnostics)
    assert [c['out_of_order contacts'] for c in counts()][-1] == '1'
    assert [c['dynamics sessions'] for c in counts()][-1] == '1'
    assert 'rejected' in counts()[-1]['last problem']
    assert processes.interrupt(node) == 0


@pytest.mark.parametrize('time_mode', ['realtime', 'lockstep'])
def test_a_restarted_dynamics_session_is_followed_the_clutch_keeps_its_heat(processes, bench, time_mode):
    """The dynamics restarts: its friction work starts again from 0 (lockstep: its stamps too;
    realtime: they go on, the system clock). The thermal node follows the new session from
    its second contact: the clutch keeps its heat, the new work is booked on top, once, and
    it says so (WARN, /diagnostics); every contact is answered, none is rejected."""
    node = processes.start('clutch_thermal', 'thermal_node')
    bench.connect()
    t0 = 5 * 1_000_000_000
    first = [(t0 + k * PERIOD_NS, 8.0 * k) for k in range(200)]          # 1592 J
    restart = t0 + (200 if time_mode == 'lockstep' else 3200) * PERIOD_NS
    second_t0 = t0 if time_mode == 'lockstep' else restart
    second = [(second_t0 + k * PERIOD_NS, 3.0 * k) for k in range(100)]
    for stamp, work in first + second:
        bench.publish(stamp, work, 8000.0)
    assert bench.spin_until(lambda: len(bench.temperatures) >= 300, 20.0), processes.output(node)
    # the pure network: the second session's work on top of the first's, network time going
    # on (lockstep: from where it was; realtime: after the 3 s the dynamics was away)
    network = ThermalNetwork.from_config()
    expected = [network.sample()]
    for stamp, work in first[1:]:
        expected.append(network.advance((stamp - t0) / 1e9, work, 100.0, 40.0))
    held = network.sample() if time_mode == 'lockstep' else network.advance(
        (restart - t0) / 1e9, first[-1][1], 100.0, 40.0)
    expected.append(held)                                # the contact that breaks the session
    went_on = 0.199 if time_mode == 'lockstep' else (restart - t0) / 1e9
    for k, (stamp, work) in enumerate(second[1:], start=1):
        expected.append(network.advance(went_on + k * 1e-3, first[-1][1] + work, 100.0, 40.0))
    assert [stamp_ns(m) for m in bench.temperatures] == [stamp for stamp, _ in first + second]
    for got, want in zip(bench.temperatures, expected):
        assert [getattr(got, f) for f in FIELDS] == pytest.approx([getattr(want, f) for f in FIELDS],
                                                                   rel=1e-12, abs=1e-12)
    assert bench.temperatures[-1].heat_generated == pytest.approx(1592.0 + 297.0)

    def values():
        return {kv.key: kv.value for kv in bench.diagnostics[-1].values} if bench.diagnostics else {}
    assert bench.spin_until(lambda: values().get('dynamics sessions') == '2', 5.0)
    assert values()['rejected contacts'] == '0' and values()['out_of_order contacts'] == '0'
    assert any(s.level == DiagnosticStatus.WARN and 'a new session of the dynamics followed' in s.message
               for s in bench.diagnostics)
    assert processes.interrupt(node) == 0
    assert 'a new session of the dynamics (restarted?)' in processes.output(node)


def test_lining_mismatch_is_reported_as_an_error(processes, bench):
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args', '-p', 'lining:=new')
    bench.connect()
    bench.publish(0, 0.0, 0.0, lining='worn')
    bench.publish(PERIOD_NS, 1.0, 1000.0, lining='worn')
    assert bench.spin_until(lambda: any(s.level == DiagnosticStatus.ERROR for s in bench.diagnostics), 5.0)
    error = [s for s in bench.diagnostics if s.level == DiagnosticStatus.ERROR][0]
    assert "'worn'" in error.message and "'new'" in error.message
    assert len(bench.temperatures) == 2          # still answered: the lockstep pipeline goes on
    assert processes.interrupt(node) == 0


def test_a_silence_holds_the_temperatures_and_the_next_contact_books_every_joule(processes, bench):
    """No heat is made up while contacts are missing (no extrapolation): one answer per
    contact, a WARN on the silence, and the work of the gap arrives with the next contact."""
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args', '-p', 'input_timeout_s:=0.05')
    bench.connect()
    for k in range(5):
        bench.publish(k * PERIOD_NS, 2.0 * k, 2000.0)
    assert bench.spin_until(lambda: len(bench.temperatures) >= 5, 20.0), processes.output(node)
    assert bench.spin_until(lambda: any('no clutch_contact for' in s.message
                                        for s in bench.diagnostics), 5.0)
    assert len(bench.temperatures) == 5, 'nothing is published without a contact'
    bench.publish(500 * PERIOD_NS, 1000.0, 0.0)          # 0.5 s later, 992 J more work
    assert bench.spin_until(lambda: len(bench.temperatures) >= 6, 10.0)
    last = bench.temperatures[-1]
    assert last.heat_generated == pytest.approx(1000.0)
    assert last.heat_generated == pytest.approx(last.heat_stored + last.heat_convected
                                                + last.heat_conducted_out, rel=1e-9)
    assert processes.interrupt(node) == 0


def test_a_thermal_node_started_after_the_dynamics_books_the_earlier_work_and_says_so(processes, bench):
    """Start order (16.1): the first contact already carries 4 kJ of friction work. It is
    booked as heat in the next period (never dropped), with a WARN and on /diagnostics."""
    node = processes.start('clutch_thermal', 'thermal_node')
    bench.connect()
    t0 = 1_367_000_000
    bench.publish(t0, 4269.0, 8000.0)
    bench.publish(t0 + PERIOD_NS, 4277.0, 8000.0)
    assert bench.spin_until(lambda: len(bench.temperatures) >= 2, 20.0), processes.output(node)
    assert bench.temperatures[0].heat_generated == 0.0
    assert bench.temperatures[1].heat_generated == pytest.approx(4277.0)
    assert bench.temperatures[1].disc_temperature > 20.5
    assert bench.spin_until(lambda: any('booked late' in s.message for s in bench.diagnostics), 5.0)
    values = {kv.key: kv.value for kv in bench.diagnostics[-1].values}
    assert values['heat booked late [J]'] == '4269.000'
    assert processes.interrupt(node) == 0
    assert 'done before this node heard of the dynamics' in processes.output(node)


def test_node_comes_up_with_the_installed_params_file(processes, bench):
    params_file = executable('clutch_thermal', 'thermal_node').parents[2] / \
        'share' / 'clutch_thermal' / 'config' / 'thermal_node.yaml'
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args', '--params-file', params_file)
    bench.connect()
    assert bench.spin_until(lambda: bench.diagnostics, 10.0), processes.output(node)
    assert bench.diagnostics[-1].message == 'waiting for clutch_contact'
    bench.publish(0, 0.0, 0.0)
    assert bench.spin_until(lambda: bench.temperatures, 10.0), processes.output(node)
    assert bench.temperatures[0].disc_temperature == 20.0          # initial_temperature_C
    assert processes.interrupt(node) == 0


def test_with_wait_for_subscribers_contacts_are_taken_once_the_named_node_subscribed(processes, bench):
    """A recorder that finds clutch_temperatures late must still get the first answer: the
    thermal node subscribes clutch_contact (and the dynamics node, waiting for it, starts)
    only once the named node subscribes to clutch_temperatures."""
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args',
                           '-p', 'wait_for_subscribers:=late_recorder')
    assert bench.spin_until(lambda: any('waiting for these subscribers of clutch_temperatures: '
                                        'late_recorder' in s.message for s in bench.diagnostics), 20.0), \
        processes.output(node)
    assert bench.publisher.get_subscription_count() == 0, 'clutch_contact subscribed before the gate'
    recorder = TestNode('late_recorder')
    try:
        answers = []
        recorder.node.create_subscription(ClutchTemperatures, 'clutch_temperatures', answers.append, QOS)
        bench.connect()
        recorder.settle_matches()
        bench.publish(0, 0.0, 0.0)
        assert bench.spin_until(lambda: bench.temperatures, 10.0), processes.output(node)
        assert recorder.spin_until(lambda: answers, 10.0), 'the named subscriber missed the first answer'
        assert stamp_ns(answers[0]) == 0
    finally:
        recorder.close()
    assert processes.interrupt(node) == 0
