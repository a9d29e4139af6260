"""thermal_node: the lumped clutch thermal network (clutch_thermal.network) as a ROS 2 node.

Subscribes ``clutch_contact`` (clutch_msgs/ClutchContact), publishes ``clutch_temperatures``
(clutch_msgs/ClutchTemperatures) stamped with the stamp of the contact consumed, and
``/diagnostics`` at 1 Hz (wall clock), stamped with the network's simulation time: the node
needs no /clock subscription, which in lockstep saves one delivery of every 1 kHz period.

time_mode lockstep: every contact with a new stamp is answered by temperatures of the same
stamp (RELIABLE, KEEP_LAST 1000); deterministic, equal to the pure network fed the same
contacts. time_mode realtime: the same, plus a wall-clock watchdog that keeps the network
advancing on the period grid while contacts are missing (last heat rate held up to
input_timeout_s, then zero heat), and counts missed, late and out-of-order contacts.
Bad contacts (NaN, negative power, decreasing work, non-finite speeds) are rejected with a
diagnostic and treated as a missing input; stamps not after the last one are dropped.
In lockstep a silence of clutch_contact longer than input_timeout_s (wall clock) is a WARN
on /diagnostics (simulated time has stopped: the dynamics node is gone or waiting).
"""
import argparse
import math
import sys

import rclpy
from clutch_msgs.msg import ClutchContact, ClutchTemperatures
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from clutch_thermal.heat_input import HeatInputTracker
from clutch_thermal.network import ThermalNetwork
from clutch_thermal.parameters import DEFAULT_PARAMETERS, ThermalParameterError

LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
TIME_MODES = ('lockstep', 'realtime')
NS_PER_S = 1_000_000_000


class ThermalNodeConfigError(Exception):
    """Parameters the node cannot start with (message is for the user)."""


def _float_parameter(description, low, high, read_only=True):
    return ParameterDescriptor(description=description, read_only=read_only, floating_point_range=[
        FloatingPointRange(from_value=low, to_value=high, step=0.0)])


class ThermalNode(Node):
    """Thin adapter: clutch_contact -> ThermalNetwork.advance -> clutch_temperatures."""

    def __init__(self, **node_kwargs):
        super().__init__('thermal_node', **node_kwargs)
        read_only = dict(read_only=True)
        self.declare_parameter('lining', 'new', ParameterDescriptor(
            description="Lining of the thermal network, a key of the parameter file's linings "
                        "('new' / 'worn'); must equal ClutchContact.lining of the dynamics", **read_only))
        self.declare_parameter('time_mode', 'lockstep', ParameterDescriptor(
            description='lockstep: answer every clutch_contact (deterministic); realtime: also '
                        'keep integrating on the wall clock when contacts are missing', **read_only))
        self.declare_parameter('parameters_file', '', ParameterDescriptor(
            description=f'Thermal parameter YAML; empty = shipped {DEFAULT_PARAMETERS.name}', **read_only))
        self.declare_parameter('ambient_temperature_C', 20.0, _float_parameter(
            'Air temperature around the clutch housing [degC]', -60.0, 200.0))
        self.declare_parameter('engine_compartment_temperature_C', 20.0, _float_parameter(
            'Engine-side air and crankshaft temperature [degC]', -60.0, 200.0))
        self.declare_parameter('initial_temperature_C', 20.0, _float_parameter(
            'Initial temperature of disc, flywheel and pressure plate [degC]', -60.0, 400.0))
        self.declare_parameter('period_s', 0.001, _float_parameter(
            'Contact period [s]: larger stamp gaps count as missed contacts; realtime watchdog step',
            1e-5, 1.0))
        self.declare_parameter('input_timeout_s', 0.5, _float_parameter(
            'Realtime: hold the last heat rate this long [s] without contacts, then zero heat',
            1e-3, 3600.0, read_only=False))
        self.lining = self.get_parameter('lining').value
        self.time_mode = self.get_parameter('time_mode').value
        if self.time_mode not in TIME_MODES:
            raise ThermalNodeConfigError(
                f"time_mode must be one of {TIME_MODES}, got {self.time_mode!r}")
        try:
            self.network = ThermalNetwork.from_config(
                self.get_parameter('parameters_file').value or None, self.lining,
                ambient_temperature_C=self.get_parameter('ambient_temperature_C').value,
                engine_compartment_temperature_C=self.get_parameter('engine_compartment_temperature_C').value,
                initial_temperature_C=self.get_parameter('initial_temperature_C').value)
        except ThermalParameterError as error:
            raise ThermalNodeConfigError(str(error)) from None
        self.lining = self.network.lining      # canonical name, as ClutchContact.lining carries it
        self.period_ns = round(self.get_parameter('period_s').value * NS_PER_S)
        self.heat_input = HeatInputTracker(self.get_parameter('input_timeout_s').value)
        self.add_on_set_parameters_callback(self.parameters_callback)

        self.last_stamp_ns = None      # newest stamp seen (accepted or with rejected values)
        self.speeds_rad_s = (0.0, 0.0)
        self.last_receive_ns = None    # steady clock
        self.contact_lining = None
        self.counts = dict.fromkeys(('received', 'published', 'rejected', 'out_of_order', 'missed',
                                     'late', 'extrapolated', 'lining_mismatch'), 0)
        self.reported_counts = dict(self.counts)
        self.last_problem = ''

        self.temperatures_publisher = self.create_publisher(
            ClutchTemperatures, 'clutch_temperatures', LOCKSTEP_QOS)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.contact_subscription = self.create_subscription(
            ClutchContact, 'clutch_contact', self.clutch_contact_callback, LOCKSTEP_QOS)
        self.steady_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.diagnostics_timer = self.create_timer(
            1.0, self.diagnostics_timer_callback, clock=self.steady_clock)
        if self.time_mode == 'realtime':
            self.watchdog_timer = self.create_timer(
                self.period_ns / NS_PER_S, self.watchdog_timer_callback, clock=self.steady_clock)
        self.get_logger().info(
            f'thermal network ready: lining {self.lining!r}, {self.time_mode}, lining heat share '
            f'{self.network.lining_share:.4f}, heat capacities disc/flywheel/pressure plate '
            f'{self.network.capacity_disc_J_K:.0f}/{self.network.capacity_flywheel_J_K:.0f}/'
            f'{self.network.capacity_pressure_plate_J_K:.0f} J/K')

    def parameters_callback(self, parameters):
        for parameter in parameters:
            if parameter.name == 'input_timeout_s':
                if parameter.value * NS_PER_S < self.period_ns:
                    return SetParametersResult(
                        successful=False, reason='input_timeout_s must be at least period_s')
        for parameter in parameters:
            if parameter.name == 'input_timeout_s':
                self.heat_input.timeout_s = parameter.value
        return SetParametersResult(successful=True)

    def clutch_contact_callback(self, msg):
        self.counts['received'] += 1
        self.last_receive_ns = self.steady_clock.now().nanoseconds
        stamp_ns = msg.header.stamp.sec * NS_PER_S + msg.header.stamp.nanosec
        t = stamp_ns / NS_PER_S
        self.contact_lining = msg.lining
        if msg.lining != self.lining:
            self.counts['lining_mismatch'] += 1
        problem = self.heat_input.rejection(msg.friction_work, msg.friction_power,
                                            msg.flywheel_speed, msg.disc_speed)
        if problem:
            self.report_rejection(stamp_ns, problem)

        if self.last_stamp_ns is None:                      # first contact: the time origin
            self.last_stamp_ns = stamp_ns
            work, power = (0.0, 0.0) if problem else (msg.friction_work, msg.friction_power)
            self.network.restart(t, work)
            self.heat_input.restart(t, work, power)
            if not problem:
                self.speeds_rad_s = (msg.flywheel_speed, msg.disc_speed)
            self.publish_temperatures(self.network.sample(), stamp_ns)
            return
        if stamp_ns <= self.last_stamp_ns:
            self.counts['out_of_order'] += 1
            self.report_rejection(stamp_ns, f'stamp {t!r} s is not after the last contact '
                                            f'{self.last_stamp_ns / NS_PER_S!r} s; dropped')
            return
        gap_periods = round((stamp_ns - self.last_stamp_ns) / self.period_ns)
        self.counts['missed'] += max(gap_periods - 1, 0)
        self.last_stamp_ns = stamp_ns
        if not problem:
            self.heat_input.accept(t, msg.friction_work, msg.friction_power)
            self.speeds_rad_s = (msg.flywheel_speed, msg.disc_speed)
        if t <= self.network.t:                             # realtime: already extrapolated past it
            self.counts['late'] += 1
            return
        self.advance_and_publish(t, stamp_ns)

    def watchdog_timer_callback(self):
        """Realtime: keep integrating on the period grid while contacts are missing."""
        if self.last_receive_ns is None:
            return
        periods = (self.steady_clock.now().nanoseconds - self.last_receive_ns) // self.period_ns
        if periods < 2:                                     # one period of jitter allowed
            return
        stamp_ns = self.last_stamp_ns + periods * self.period_ns
        if stamp_ns / NS_PER_S <= self.network.t:
            return
        self.counts['extrapolated'] += 1
        self.advance_and_publish(stamp_ns / NS_PER_S, stamp_ns)

    def advance_and_publish(self, t, stamp_ns):
        sample = self.network.advance(t, self.heat_input.work_at(t), *self.speeds_rad_s)
        self.publish_temperatures(sample, stamp_ns)

    def publish_temperatures(self, sample, stamp_ns):
        msg = ClutchTemperatures()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS_PER_S)
        msg.disc_temperature = sample.disc_temperature
        msg.flywheel_temperature = sample.flywheel_temperature
        msg.pressure_plate_temperature = sample.pressure_plate_temperature
        msg.heat_generated = sample.heat_generated
        msg.heat_stored = sample.heat_stored
        msg.heat_convected = sample.heat_convected
        msg.heat_conducted_out = sample.heat_conducted_out
        msg.lining = sample.lining
        self.temperatures_publisher.publish(msg)
        self.counts['published'] += 1

    def report_rejection(self, stamp_ns, problem):
        self.counts['rejected'] += 1
        self.last_problem = f'contact stamped {stamp_ns / NS_PER_S!r} s rejected: {problem}'
        # the first rejection of a diagnostics second is logged at once, the rest are counted
        # and summed up by the diagnostics timer (rclpy's throttle_duration_sec inspects the
        # caller on every call: too slow for a stream of bad contacts)
        if self.counts['rejected'] == self.reported_counts['rejected'] + 1:
            self.get_logger().warn(self.last_problem)

    def diagnostics_timer_callback(self):
        status = DiagnosticStatus(name='thermal_node: clutch thermal network', hardware_id='clutch_thermal')
        new = {key: self.counts[key] - self.reported_counts[key] for key in self.counts}
        self.reported_counts = dict(self.counts)
        if new['rejected'] > 1:
            self.get_logger().warn(f"{new['rejected']} contacts rejected in the last second; "
                                   f'last: {self.last_problem}')
        sample = self.network.sample()
        timed_out = (self.time_mode == 'realtime' and self.heat_input.timed_out(self.network.t))
        silence_s = (0.0 if self.last_receive_ns is None
                     else (self.steady_clock.now().nanoseconds - self.last_receive_ns) / NS_PER_S)
        status.level, status.message = DiagnosticStatus.OK, 'ok'
        if self.last_stamp_ns is None:
            status.message = 'waiting for clutch_contact'
        elif timed_out:
            status.level = DiagnosticStatus.WARN
            status.message = (f'no clutch_contact for more than input_timeout_s = '
                              f'{self.heat_input.timeout_s} s: integrating with zero heat input')
        elif new['rejected'] or new['missed'] or new['late']:
            status.level = DiagnosticStatus.WARN
            status.message = (f"last second: {new['rejected']} rejected, {new['missed']} missed, "
                              f"{new['late']} late contacts")
        elif self.time_mode == 'lockstep' and silence_s > self.heat_input.timeout_s:
            status.level = DiagnosticStatus.WARN
            status.message = (f'no clutch_contact for {silence_s:.1f} s (lockstep: simulated time '
                              f'stopped at t = {sample.t!r} s; temperatures held)')
        if self.contact_lining is not None and self.contact_lining != self.lining:
            status.level = DiagnosticStatus.ERROR
            status.message = (f'lining mismatch: clutch_contact uses {self.contact_lining!r}, '
                              f'the thermal network uses {self.lining!r}')
        residual = sample.heat_generated - (sample.heat_stored + sample.heat_convected
                                            + sample.heat_conducted_out)
        values = {'time_mode': self.time_mode, 'lining': self.lining,
                  'contact lining': self.contact_lining or '', 't [s]': repr(sample.t),
                  'disc temperature [degC]': f'{sample.disc_temperature:.3f}',
                  'flywheel temperature [degC]': f'{sample.flywheel_temperature:.3f}',
                  'pressure plate temperature [degC]': f'{sample.pressure_plate_temperature:.3f}',
                  'heat generated [J]': f'{sample.heat_generated:.3f}',
                  'energy balance residual [J]': f'{residual:.3e}',
                  'heat ahead of input [J]': f'{self.heat_input.heat_ahead_J:.3f}',
                  'input timed out': str(timed_out), 'contact silence [s]': f'{silence_s:.3f}',
                  'last problem': self.last_problem}
        values.update({f'{key} contacts' if key not in ('published',) else 'published temperatures': str(v)
                       for key, v in self.counts.items()})
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp.sec, array.header.stamp.nanosec = divmod(round(self.network.t * NS_PER_S), NS_PER_S)
        self.diagnostics_publisher.publish(array)


def parse_arguments(argv):
    """--help for a tool that is otherwise configured with ROS parameters."""
    parser = argparse.ArgumentParser(
        prog='thermal_node', formatter_class=argparse.RawDescriptionHelpFormatter,
        description=__doc__,
        epilog='Parameters (set with --ros-args -p name:=value or --params-file FILE):\n'
               '  lining (new|worn, default new), time_mode (lockstep|realtime, default lockstep),\n'
               '  parameters_file (default: shipped gkinis2019_thermal.yaml),\n'
               '  ambient_temperature_C, engine_compartment_temperature_C, initial_temperature_C\n'
               '  (default 20), period_s (default 0.001), input_timeout_s (default 0.5)\n'
               '  [s]. /diagnostics is stamped with the simulation time of the network.\n'
               'Example: thermal_node --ros-args -p lining:=worn -p time_mode:=realtime')
    return parser.parse_args(argv)


def main(args=None):
    argv = sys.argv if args is None else args
    parse_arguments(rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    try:
        node = ThermalNode()
        executor = EventsExecutor()
        executor.add_node(node)
        # EventsExecutor.spin() hangs in rclpy 7.1.6 without dispatching; spin_once in a loop
        # works (and is about 2x cheaper than the default executor on the lockstep pipeline)
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ThermalNodeConfigError, ParameterException) as error:
        print(f'thermal_node: error: {error}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
