"""The installed thermal_node against the pure network: lockstep answers, bad input, lining
mismatch, realtime hold and timeout. Contacts are published from an rclpy node in the test."""
import math

import pytest
from clutch_msgs.msg import ClutchContact, ClutchTemperatures
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from clutch_thermal.network import ThermalNetwork

from conftest import executable
from ros_bench import TestNode, set_stamp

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
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def take_off(k):
    """Friction power [W] of period k: 16 kW decaying linearly to 0 over 0.5 s."""
    return max(16000.0 * (1.0 - k / 500.0), 0.0)


def test_lockstep_answers_every_contact_with_the_pure_model_numbers(processes, bench):
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args', '-p', 'lining:=worn')
    bench.connect()
    network = ThermalNetwork.from_config(lining='worn')
    t0_ns, work, expected = 2 * 1_000_000_000, 0.0, []
    network.restart(t0_ns / 1e9, 0.0)
    expected.append(network.sample())
    bench.publish(t0_ns, 0.0, take_off(0), disc=0.0, lining='worn')
    for k in range(1, 301):
        work += take_off(k) * 1e-3
        flywheel, disc = 100.0 - 0.05 * k, 0.3 * k
        bench.publish(t0_ns + k * PERIOD_NS, work, take_off(k), flywheel, disc, lining='worn')
        expected.append(network.advance((t0_ns + k * PERIOD_NS) / 1e9, work, flywheel, disc))
    assert bench.spin_until(lambda: len(bench.temperatures) >= 301, 20.0), processes.output(node)
    assert [stamp_ns(m) for m in bench.temperatures] == [t0_ns + k * PERIOD_NS for k in range(301)]
    for got, want in zip(bench.temperatures, expected):
        assert [getattr(got, f) for f in FIELDS] == [getattr(want, f) for f in FIELDS]
        assert got.lining == 'worn'
    assert processes.interrupt(node) == 0


def test_bad_contacts_are_rejected_with_a_diagnostic_and_never_produce_nan(processes, bench):
    node = processes.start('clutch_thermal', 'thermal_node')
    bench.connect()
    nan = float('nan')
    sequence = [(0, 0.0, 100.0), (1, 0.1, 100.0), (2, nan, 100.0), (3, 0.3, -5.0),
                (4, 0.05, 100.0), (4, 0.4, 100.0), (3, 0.4, 100.0), (5, 0.5, nan), (6, 0.6, 100.0)]
    for k, work, power in sequence:
        bench.publish(k * PERIOD_NS, work, power)
    bench.publish(7 * PERIOD_NS, 0.7, 100.0, flywheel=math.inf)
    # stamps 0..7 are answered once each (the two repeated stamps are dropped)
    assert bench.spin_until(lambda: len(bench.temperatures) >= 8, 20.0), processes.output(node)

    def counts():
        return [{kv.key: kv.value for kv in s.values} for s in bench.diagnostics]
    assert bench.spin_until(lambda: any(c['rejected contacts'] == '7' for c in counts()), 5.0)
    assert [stamp_ns(m) for m in bench.temperatures] == [k * PERIOD_NS for k in range(8)]
    for msg in bench.temperatures:
        assert all(math.isfinite(getattr(msg, f)) for f in FIELDS)
    # rejected values count as missing: the last good heat rate (100 W) is held over them
    heat = [m.heat_generated for m in bench.temperatures]
    assert heat == pytest.approx([0.1 * k for k in range(8)])
    assert any(s.level == DiagnosticStatus.WARN and 'rejected' in s.message for s in bench.diagnostics)
    assert [c['out_of_order contacts'] for c in counts()][-1] == '2'
    assert 'rejected' in counts()[-1]['last problem']
    assert processes.interrupt(node) == 0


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


def test_realtime_holds_the_last_heat_rate_then_stops_heating_after_the_timeout(processes, bench):
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args', '-p', 'time_mode:=realtime',
                           '-p', 'input_timeout_s:=0.05')
    bench.connect()
    for k in range(5):
        bench.publish(k * PERIOD_NS, 2.0 * k, 2000.0)
    assert bench.spin_until(lambda: len(bench.temperatures) >= 100, 20.0), processes.output(node)
    assert bench.spin_until(lambda: any('zero heat' in s.message for s in bench.diagnostics), 5.0)
    stamps = [stamp_ns(m) for m in bench.temperatures]
    assert stamps == sorted(set(stamps)) and stamps[-1] > 60 * PERIOD_NS
    heat = [m.heat_generated for m in bench.temperatures]
    # 8 J from the contacts, then 2 kW held for the 50 ms timeout, then nothing
    assert heat[-1] == pytest.approx(8.0 + 2000.0 * 0.05)
    for (t_a, q_a), (t_b, q_b) in zip(zip(stamps, heat), zip(stamps[1:], heat[1:])):
        assert 0.0 <= q_b - q_a <= 2000.0 * (t_b - t_a) / 1e9 + 1e-9     # no jump
    assert processes.interrupt(node) == 0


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
