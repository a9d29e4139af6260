"""thermal_node: the lumped clutch thermal network (clutch_thermal.network) as a ROS 2 node.

Subscribes ``clutch_contact`` (clutch_msgs/ClutchContact) and answers every contact with a
new stamp with one ``clutch_temperatures`` (clutch_msgs/ClutchTemperatures) of the same
stamp: the network advanced to it with the contact's cumulative friction work (exactly
the pure network's numbers, in either time mode of the dynamics: lockstep and realtime
need no different rule here). Publishes ``/diagnostics`` at 1 Hz, stamped with the stamp
of the newest contact.

Energy books (clutch_thermal.contact_books): every joule of friction work reaches the
network once. A contact that is missed, late or rejected (NaN, inf or negative work, power
or speed) is answered with no new heat; the next good contact books what it missed. The
first contact fixes the node's time origin; if the dynamics started before this node, the
friction work it already did is booked as heat in the first period after, with a WARN, and
shows on /diagnostics ('heat booked late [J]'). A restarted dynamics node is followed: a
contact that does not continue the session (stamped before the last one, or with less
friction work) is answered with the temperatures held, and when the next contact continues
it, its session is followed (WARN, 'dynamics sessions' on /diagnostics): the clutch keeps
its heat and the new session's work is booked on top; a contact that the next one does not
continue is rejected. A contact with the stamp of the last one is dropped and counted. A
silence of clutch_contact longer than input_timeout_s is a WARN on /diagnostics
(temperatures are held: a dynamics that stopped, or lockstep waiting for its input).
Contacts missing from the period grid are counted ('missed contacts') and a WARN line
(throttled) names them: they get no temperatures.

Start: with wait_for_subscribers (e.g. recorder) the node subscribes clutch_contact only
once those nodes subscribe to clutch_temperatures and every subscriber the graph knows of
has matched (clutch_common.start_gate; at most start_wait_s). A dynamics node that waits
for this node (its own wait_for_subscribers) so holds t = 0 until then: a recorder that
discovers clutch_temperatures late misses none of the answers.
"""
import sys
import time

from clutch_msgs.msg import ClutchContact, ClutchTemperatures
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from clutch_common import cdr
from clutch_common.node_main import SuiteNode, run_nodes
from clutch_common.parameters import StartupError, period_parameter
from clutch_common.qos import DIAGNOSTICS_QOS, STREAM_READER_QOS, SUITE_WRITER_QOS
from clutch_common.stamps import NS_PER_S, split_ns
from clutch_common.start_gate import StartGate, node_names
from clutch_thermal.contact_books import DROPPED, HELD, ContactBooks
from clutch_thermal.network import ThermalNetwork
from clutch_thermal.node_parameters import NETWORK_OVERRIDES, PARAMETERS
from clutch_thermal.parameters import ThermalParameterError

WORK = cdr.CONTACT_FIELDS.index('friction_work')
POWER = cdr.CONTACT_FIELDS.index('friction_power')
FLYWHEEL = cdr.CONTACT_FIELDS.index('flywheel_speed')
DISC = cdr.CONTACT_FIELDS.index('disc_speed')


class ThermalNode(SuiteNode):
    """Thin adapter: clutch_contact -> ThermalNetwork.advance -> clutch_temperatures."""

    NODE_NAME = 'thermal_node'
    PARAMETERS = PARAMETERS

    def __init__(self):
        super().__init__(self.NODE_NAME)
        p = PARAMETERS.declare(self)
        self.lining = p['lining']
        try:
            self.network = ThermalNetwork.from_config(
                p['parameters_file'] or None, self.lining,
                **{name: p[name] for name in NETWORK_OVERRIDES})
        except ThermalParameterError as error:
            raise StartupError(str(error)) from None
        self.network.load_compiled()      # not at the first contact, which would wait for it
        self.period_ns = period_parameter(p, 'period_s').ns
        self.books = ContactBooks(self.period_ns)
        self.writer = cdr.ClutchTemperaturesWriter(self.network.lining)
        self.last_receive_ns = None       # steady clock
        self.contact_lining = None
        self.counts = dict.fromkeys(('received', 'published', 'rejected', 'malformed',
                                     'out_of_order', 'missed', 'lining_mismatch'), 0)
        self.reported_counts = dict(self.counts)
        self.reported_sessions = 0
        self.last_problem = ''

        self.temperatures_publisher = self.create_suite_publisher(
            ClutchTemperatures, 'clutch_temperatures', SUITE_WRITER_QOS)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics',
                                                           DIAGNOSTICS_QOS)
        self.contact_subscription = None
        self.start_gate = StartGate(self, [self.temperatures_publisher],
                                    node_names(p['wait_for_subscribers']))
        self.start_deadline_ns = time.monotonic_ns() + round(p['start_wait_s'] * NS_PER_S)
        if self.start_gate.wait_for:
            self.get_logger().info('subscribing clutch_contact once clutch_temperatures has these '
                                   f"subscribers: {', '.join(self.start_gate.wait_for)}")
            self.create_housekeeping(0.02, self.start_gate_callback)
        else:
            self.subscribe_contacts()
        self.create_housekeeping(1.0, self.diagnostics_timer_callback)
        self.get_logger().info(
            f'thermal network ready: lining {self.lining!r}, lining heat share '
            f'{self.network.lining_share:.4f}, heat capacities disc/flywheel/pressure plate '
            f'{self.network.capacity_disc_J_K:.0f}/{self.network.capacity_flywheel_J_K:.0f}/'
            f'{self.network.capacity_pressure_plate_J_K:.0f} J/K')

    def start_gate_callback(self):
        """Subscribe clutch_contact once the start gate opens (module doc), or at start_wait_s."""
        if self.contact_subscription is not None:
            return
        unmatched = self.start_gate.unmatched()
        if unmatched and time.monotonic_ns() < self.start_deadline_ns:
            return
        if unmatched:
            self.get_logger().warn(f"{', '.join(unmatched)} after start_wait_s; subscribing "
                                   'clutch_contact anyway')
        self.subscribe_contacts()

    def subscribe_contacts(self):
        self.contact_subscription = self.create_suite_subscription(
            ClutchContact, 'clutch_contact', self.clutch_contact_callback, STREAM_READER_QOS)

    def clutch_contact_callback(self, data):
        self.counts['received'] += 1
        self.last_receive_ns = time.monotonic_ns()
        try:
            contact = cdr.read_clutch_contact(data)
        except cdr.CdrError as error:
            self.counts['malformed'] += 1
            self.report_rejection(None, f'malformed bytes: {error}')
            return
        stamp, values = contact.stamp_ns, contact.values
        self.contact_lining = contact.lining
        if contact.lining != self.network.lining:
            self.counts['lining_mismatch'] += 1
        booking = self.books.offer(stamp, values[WORK], values[POWER], values[FLYWHEEL], values[DISC])
        for rejected_stamp, problem in booking.rejected:
            self.report_rejection(rejected_stamp, problem)
        if booking.answer == DROPPED:
            self.counts['out_of_order'] += 1
            return
        if booking.answer == HELD:
            if booking.first and self.books.booked_late_J > 0.0:
                self.get_logger().warn(
                    f'the first clutch_contact (stamp {stamp / NS_PER_S!r} s) carries '
                    f'{self.books.booked_late_J!r} J of friction work done before this node heard '
                    'of the dynamics: booked as heat in the next period')
            self.publish_temperatures(self.network.sample(), stamp)
            return
        if booking.new_session:
            self.get_logger().warn(f'a new session of the dynamics (restarted?): {booking.new_session}')
        if booking.missed:
            self.counts['missed'] += booking.missed
            self.warn_throttled(f'{booking.missed} clutch_contact missing before the one stamped '
                                f'{stamp / NS_PER_S!r} s ({self.counts["missed"]} in all; no '
                                'clutch_temperatures for them, their friction work is booked by it)')
        sample = self.network.advance(booking.time_s, booking.work_J, *self.books.speeds_rad_s)
        self.publish_temperatures(sample, stamp)

    def publish_temperatures(self, sample, stamp_ns):
        self.temperatures_publisher.publish(self.writer.write(stamp_ns, (
            sample.disc_temperature, sample.flywheel_temperature, sample.pressure_plate_temperature,
            sample.heat_generated, sample.heat_stored, sample.heat_convected,
            sample.heat_conducted_out)))
        self.counts['published'] += 1

    def report_rejection(self, stamp_ns, problem):
        self.counts['rejected'] += 1
        where = f'contact stamped {stamp_ns / NS_PER_S!r} s' if stamp_ns is not None else 'contact'
        self.last_problem = f'{where} rejected: {problem}'
        self.warn_throttled(self.last_problem)

    def silence_s(self):
        if self.last_receive_ns is None:
            return 0.0
        return (time.monotonic_ns() - self.last_receive_ns) / NS_PER_S

    def diagnostics_timer_callback(self):
        status = DiagnosticStatus(name=f'{self.get_fully_qualified_name()}: clutch thermal network',
                                  hardware_id='clutch_thermal')
        new = {key: self.counts[key] - self.reported_counts[key] for key in self.counts}
        self.reported_counts = dict(self.counts)
        sample = self.network.sample()
        silence_s = self.silence_s()
        timeout_s = self.get_parameter('input_timeout_s').value
        status.level, status.message = DiagnosticStatus.OK, 'ok'
        if self.contact_subscription is None:
            status.message = ('waiting for these subscribers of clutch_temperatures: '
                              f"{', '.join(self.start_gate.wait_for)}")
        elif not self.books.started:
            status.message = 'waiting for clutch_contact'
        elif self.books.sessions > max(self.reported_sessions, 1):
            status.level = DiagnosticStatus.WARN
            status.message = f'a new session of the dynamics followed: {self.books.last_new_session}'
        elif new['rejected'] or new['missed']:
            status.level = DiagnosticStatus.WARN
            status.message = (f"last second: {new['rejected']} rejected, {new['missed']} missed "
                              'contacts (their friction work is booked by the next good one)')
        elif silence_s > timeout_s:
            status.level = DiagnosticStatus.WARN
            status.message = (f'no clutch_contact for {silence_s:.1f} s (the dynamics stopped or '
                              f'waits for its input); temperatures held at t = {sample.t!r} s')
        self.reported_sessions = self.books.sessions
        if self.books.booked_late_J > 0.0:      # said in every report, whatever else is said
            status.level = max(status.level, DiagnosticStatus.WARN, key=ord)
            note = (f'started after the dynamics: {self.books.booked_late_J:.3f} J of earlier '
                    'friction work booked late')
            status.message = note if status.message == 'ok' else f'{status.message}; {note}'
        if self.contact_lining is not None and self.contact_lining != self.network.lining:
            status.level = DiagnosticStatus.ERROR
            status.message = (f'lining mismatch: clutch_contact uses {self.contact_lining!r}, '
                              f'the thermal network uses {self.network.lining!r}')
        residual = sample.heat_generated - (sample.heat_stored + sample.heat_convected
                                            + sample.heat_conducted_out)
        values = {'lining': self.lining, 'contact lining': self.contact_lining or '',
                  't [s]': repr(sample.t),
                  'time origin [ns]': str(self.books.origin_ns or 0),
                  'disc temperature [degC]': f'{sample.disc_temperature:.3f}',
                  'flywheel temperature [degC]': f'{sample.flywheel_temperature:.3f}',
                  'pressure plate temperature [degC]': f'{sample.pressure_plate_temperature:.3f}',
                  'heat generated [J]': f'{sample.heat_generated:.3f}',
                  'friction work received [J]': f'{self.books.work_J:.3f}',
                  'friction work of earlier sessions [J]': f'{self.books.offset_J:.3f}',
                  'heat booked late [J]': f'{self.books.booked_late_J:.3f}',
                  'dynamics sessions': str(self.books.sessions),
                  'last new session': self.books.last_new_session,
                  'energy balance residual [J]': f'{residual:.3e}',
                  'contact silence [s]': f'{silence_s:.3f}',
                  'last problem': self.last_problem}
        values.update({f'{key} contacts' if key != 'published' else 'published temperatures': str(v)
                       for key, v in self.counts.items()})
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp.sec, array.header.stamp.nanosec = split_ns(self.books.last_stamp_ns or 0)
        self.diagnostics_publisher.publish(array)

    def finish(self, reason):
        self.diagnostics_timer_callback()


def main(args=None):
    return run_nodes([ThermalNode], args, prog='thermal_node', description=__doc__,
                     epilog='example: thermal_node --ros-args -p lining:=worn')


if __name__ == '__main__':
    sys.exit(main())
