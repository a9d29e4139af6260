"""kill -9 of each node in turn during a run of the whole suite (dynamics, thermal, profile
player, recorder), in lockstep and in realtime: the others keep running and say on
/diagnostics what they lost, a restarted node rejoins without a restart of the others, and
the recorder's bag is recoverable after its own kill -9.

Nodes are the installed executables started with the `processes` fixture; an observer node
in the test watches clutch_contact, clutch_temperatures and /diagnostics.
"""
import os
import signal
import subprocess
import time

import pytest
from clutch_msgs.msg import ClutchContact, ClutchTemperatures
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from clutch_bag.bag_reader import BagReader, MessageDecoder
from clutch_common.qos import SUITE_QOS

from harness import executable
from ros_bench import TestNode, stamp_ns

pytestmark = pytest.mark.ros

DEFAULT_LINING_C = 25.0        # dynamics default, distinct from the thermal start of 20 degC


class SuiteObserver(TestNode):
    """Collects the suite's outputs and the latest /diagnostics status of every node."""

    def __init__(self):
        super().__init__('reliability_observer')
        self.contacts, self.temperatures = [], []
        self.status = {}                       # hardware_id -> latest DiagnosticStatus
        self.node.create_subscription(ClutchContact, 'clutch_contact', self.contacts.append, SUITE_QOS)
        self.node.create_subscription(ClutchTemperatures, 'clutch_temperatures',
                                      self.temperatures.append, SUITE_QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics_callback, 100)

    def diagnostics_callback(self, msg):
        for status in msg.status:
            self.status[status.hardware_id] = status

    def values(self, hardware_id):
        return {kv.key: kv.value for kv in self.status[hardware_id].values}

    def diagnostic_says(self, hardware_id, text, level=None):
        status = self.status.get(hardware_id)
        return (status is not None and text in status.message
                and (level is None or status.level == level))

    def wait_contacts(self, more, timeout_s=30.0):
        """Wait until `more` further contacts arrived; True if they did."""
        target = len(self.contacts) + more
        return self.spin_until(lambda: len(self.contacts) >= target, timeout_s)


def start_suite(processes, bag, time_mode):
    nodes = {
        'dynamics': start_dynamics(processes, time_mode),
        'thermal': start_thermal(processes, time_mode),
        'player': start_player(processes, time_mode),
        'recorder': processes.start('clutch_bag', 'recorder', '--ros-args', '-p', f'output:={bag}',
                                    '-p', 'discovery_period_s:=0.1', '-p', 'flush_period_s:=0.2'),
    }
    return nodes


def start_dynamics(processes, time_mode):
    # t = 0 once the recorder has subscribed: the bag holds the run from its start
    return processes.start(
        'clutch_dynamics', 'dynamics_node', '--ros-args', '-p', f'time_mode:={time_mode}',
        '-p', 'wait_for_subscribers:=recorder',
        '-p', f'default_lining_temperature_C:={DEFAULT_LINING_C}', '-p', 'temperature_timeout_s:=0.2',
        '-p', 'thermal_wait_timeout_s:=0.5')


def start_thermal(processes, time_mode):
    return processes.start('clutch_thermal', 'thermal_node', '--ros-args', '-p', 'input_timeout_s:=0.2')


def start_player(processes, time_mode):
    args = ['--ros-args', '-p', f'time_mode:={time_mode}', '-p', 'profile:=gkinis2019_fig8_consecutive']
    return processes.start('clutch_driver_input', 'profile_player', *args)


def lining_in_use(observer):
    """The dynamics node's lining temperature [degC] per its latest diagnostics (the observer's
    contact stream may lag or drop samples under load; the diagnostics are current)."""
    return float(observer.values('clutch_dynamics')['lining temperature [degC]'])


def kill_9(proc):
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def assert_running(processes, nodes, *names):
    for name in names:
        assert nodes[name].poll() is None, f'{name} died:\n{processes.output(nodes[name])}'


def recover_bag(bag):
    """inspect recover BAG in a subprocess (time-bounded); returns the recovered bag's info."""
    recovered = bag.with_name(bag.name + '_recovered')
    inspect = str(executable('clutch_bag', 'inspect'))
    result = subprocess.run([inspect, 'recover', '--no-progress', str(bag), '-o', str(recovered)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    info = subprocess.run([inspect, 'info', str(recovered)], capture_output=True, text=True, timeout=60)
    assert info.returncode == 0, info.stderr
    return info.stdout


def restart_report(observer, processes, nodes):
    """What a failed restart looked like: who the graph shows on the coupling topics, both
    nodes' latest diagnostics, and their output (a restarted node that hears nothing while
    its endpoints are matched is a transport problem, not the node's)."""
    graph = observer.node
    lines = []
    for topic in ('/clutch_contact', '/clutch_temperatures'):
        pubs = [i.node_name for i in graph.get_publishers_info_by_topic(topic)]
        subs = [i.node_name for i in graph.get_subscriptions_info_by_topic(topic)]
        lines.append(f'{topic}: publishers {pubs}, subscribers {subs}')
    for hardware_id in ('clutch_dynamics', 'clutch_thermal'):
        status = observer.status.get(hardware_id)
        lines.append(f'{hardware_id}: ' + (f'{status.message} {observer.values(hardware_id)}'
                                           if status else 'no diagnostics'))
    for name in ('dynamics', 'thermal'):
        lines.append(f'--- {name} output:\n{processes.output(nodes[name])}')
    return '\n'.join(lines)


def restart_dynamics_and_follow(observer, processes, nodes, time_mode):
    """The dynamics node restarted after its kill -9: the thermal node that kept running follows
    its new session (one WARN, 'dynamics sessions' 2 on /diagnostics; no flood of rejections),
    the clutch keeps its heat and the new session's work is booked on top of it; in lockstep
    the profile player follows the new /clock too."""
    heat_before = observer.temperatures[-1].heat_generated
    rejected_before = int(observer.values('clutch_thermal')['rejected contacts'])
    nodes['dynamics'] = start_dynamics(processes, time_mode)
    assert observer.spin_until(lambda: observer.values('clutch_thermal').get('dynamics sessions') == '2',
                               30.0), restart_report(observer, processes, nodes)
    assert observer.wait_contacts(300), processes.output(nodes['dynamics'])
    assert observer.spin_until(lambda: observer.temperatures[-1].heat_generated > heat_before, 20.0), \
        'the new session books no heat'
    assert all(t.heat_generated >= heat_before for t in observer.temperatures[-100:])
    assert int(observer.values('clutch_thermal')['rejected contacts']) <= rejected_before + 1
    thermal_output = processes.output(nodes['thermal'])
    assert thermal_output.count('a new session of the dynamics (restarted?)') == 1, thermal_output
    if time_mode == 'lockstep':
        assert 'a new session of the dynamics (restarted?)' in processes.output(nodes['player'])
    assert_running(processes, nodes, 'dynamics', 'thermal', 'player', 'recorder')


def test_lockstep_kill_9_of_each_node_in_turn(processes, tmp_path):
    bag = tmp_path / 'lockstep'
    observer = SuiteObserver()
    try:
        nodes = start_suite(processes, bag, 'lockstep')
        assert observer.wait_contacts(300, 60.0), processes.output(nodes['dynamics'])

        # thermal node killed: lockstep does not deadlock; the temperature is held, then default
        killed_after_ns = stamp_ns(observer.contacts[-1].header)
        kill_9(nodes['thermal'])
        assert observer.spin_until(lambda: observer.diagnostic_says(
            'clutch_dynamics', 'thermal_node lost', DiagnosticStatus.WARN), 10.0), \
            processes.output(nodes['dynamics'])
        assert observer.wait_contacts(500), 'lockstep stalled without the thermal node'
        assert observer.spin_until(lambda: lining_in_use(observer) == DEFAULT_LINING_C, 10.0)
        assert 'default (thermal_node not answering' in observer.values('clutch_dynamics')['temperature source']
        assert_running(processes, nodes, 'dynamics', 'player', 'recorder')

        # thermal node restarted: the coupling is restored, nothing else restarted
        nodes['thermal'] = start_thermal(processes, 'lockstep')
        assert observer.spin_until(lambda: 'thermal coupling restored' in processes.output(nodes['dynamics']),
                                   30.0), restart_report(observer, processes, nodes)
        assert observer.wait_contacts(200)
        assert observer.spin_until(lambda: lining_in_use(observer) != DEFAULT_LINING_C, 10.0)
        assert observer.spin_until(lambda: observer.values('clutch_dynamics')['temperature source']
                                   .startswith('clutch_temperatures stamped t_b'), 5.0)

        # profile player killed: simulated time stops, the dynamics node says what it waits for
        kill_9(nodes['player'])
        assert observer.spin_until(lambda: observer.diagnostic_says(
            'clutch_dynamics', 'waiting for clamp_load'), 10.0)
        assert observer.spin_until(lambda: observer.diagnostic_says(
            'clutch_thermal', 'no clutch_contact for', DiagnosticStatus.WARN), 10.0)
        # what was published before the stall may still be on its way to a busy test process:
        # take it first (until 0.5 s pass without a contact), then time must stand still
        drained, give_up = len(observer.contacts) - 1, time.monotonic() + 10.0
        while len(observer.contacts) != drained and time.monotonic() < give_up:
            drained = len(observer.contacts)
            observer.spin_for(0.5)
        stopped_at = len(observer.contacts)
        observer.spin_for(1.0)
        assert len(observer.contacts) == stopped_at
        assert_running(processes, nodes, 'dynamics', 'thermal', 'recorder')
        # ... restarted: it picks the run up from the repeated /clock
        nodes['player'] = start_player(processes, 'lockstep')
        assert observer.wait_contacts(200), processes.output(nodes['player'])

        # dynamics node killed: thermal, player and recorder keep running; thermal reports it
        kill_9(nodes['dynamics'])
        assert observer.spin_until(lambda: observer.diagnostic_says(
            'clutch_thermal', 'no clutch_contact for', DiagnosticStatus.WARN), 10.0)
        assert_running(processes, nodes, 'thermal', 'player', 'recorder')
        # ... restarted: a new session, followed by the thermal node and the player
        restart_dynamics_and_follow(observer, processes, nodes, 'lockstep')

        # recorder killed: its bag is recoverable
        kill_9(nodes['recorder'])
        info = recover_bag(bag)
        assert '/clutch_contact' in info and '/clamp_load' in info and '/clutch_temperatures' in info
        assert_running(processes, nodes, 'thermal', 'player')
    finally:
        observer.close()
    # the log of the run (the observer may drop samples when it lags; the recorder did not):
    # after the thermal node died the last temperature was held for temperature_timeout_s
    # (0.2 s = 200 periods of simulated time), then the default was used
    contacts = read_topic(bag.with_name(bag.name + '_recovered'), '/clutch_contact', first_session=True)
    lining = [c.lining_temperature for c in contacts]
    # the first default after the kill that follows a thermal node's temperature (a thermal
    # node slow to answer the first block on a busy machine makes the run start on the default
    # for thermal_wait_timeout_s, and a busy observer's last contact before the kill can lie
    # in that start)
    first_default = next(i for i, c in enumerate(contacts)
                         if i > 0 and stamp_ns(c.header) > killed_after_ns and lining[i] == DEFAULT_LINING_C
                         and lining[i - 1] != DEFAULT_LINING_C)
    held = lining[first_default - 1]
    run = next((i for i in range(first_default - 1, -1, -1) if lining[i] != held), -1)
    assert first_default - 1 - run >= 200, lining[run - 3:first_default + 3]
    # the dynamics restart is one break in the bag: the contacts' stamps go back once, to the
    # new session's time from 0, and go on from there (the recorder's reader may match the new
    # dynamics node's writer after its t = 0: the start of the new session may be missing)
    decoder = MessageDecoder()
    stamps = [stamp_ns(decoder.decode(m).header) for m in BagReader(
        bag.with_name(bag.name + '_recovered'), progress=False).messages(topics=['/clutch_contact'])]
    breaks = [k for k in range(1, len(stamps)) if stamps[k] < stamps[k - 1]]
    assert len(breaks) == 1, [stamps[k - 1:k + 1] for k in breaks]


def read_topic(bag, topic, first_session=False):
    """The topic's messages by stamp (first_session: only those before the stamps first go
    back, in the order received: a lockstep dynamics restarted starts its time from 0)."""
    decoder = MessageDecoder()
    messages = [decoder.decode(m) for m in BagReader(bag, progress=False).messages(topics=[topic])]
    if first_session:
        back = next((k for k in range(1, len(messages))
                     if stamp_ns(messages[k].header) < stamp_ns(messages[k - 1].header)), len(messages))
        messages = messages[:back]
    return sorted(messages, key=lambda m: (m.header.stamp.sec, m.header.stamp.nanosec))


def test_realtime_kill_9_of_each_node_in_turn(processes, tmp_path):
    bag = tmp_path / 'realtime'
    observer = SuiteObserver()
    try:
        nodes = start_suite(processes, bag, 'realtime')
        assert observer.wait_contacts(500, 60.0), processes.output(nodes['dynamics'])
        assert observer.spin_until(lambda: observer.temperatures, 10.0)
        assert observer.spin_until(lambda: observer.values('clutch_dynamics')['temperature source']
                                   .startswith('clutch_temperatures') if 'clutch_dynamics' in observer.status
                                   else False, 10.0)

        # thermal node killed: the last temperature is held, then the default after 0.2 s
        kill_9(nodes['thermal'])
        assert observer.spin_until(lambda: 'silent' in observer.values('clutch_dynamics')['temperature source'],
                                   10.0)
        assert observer.spin_until(lambda: lining_in_use(observer) == DEFAULT_LINING_C, 10.0)
        assert_running(processes, nodes, 'dynamics', 'player', 'recorder')
        # ... restarted: temperatures again, nothing else restarted
        nodes['thermal'] = start_thermal(processes, 'realtime')
        assert observer.spin_until(lambda: observer.values('clutch_dynamics')['temperature source']
                                   .startswith('clutch_temperatures'), 30.0), \
            restart_report(observer, processes, nodes)
        assert observer.spin_until(lambda: lining_in_use(observer) != DEFAULT_LINING_C, 10.0)

        # profile player killed: silence ramp to the safe load, reported
        kill_9(nodes['player'])
        assert observer.spin_until(lambda: observer.values('clutch_dynamics')['silence ramp active'] == 'True'
                                   and observer.status['clutch_dynamics'].level == DiagnosticStatus.WARN, 10.0)
        accepted = int(observer.values('clutch_dynamics')['clamp_load accepted'])
        assert_running(processes, nodes, 'dynamics', 'thermal', 'recorder')
        # ... restarted: its commands are accepted again and the ramp ends
        nodes['player'] = start_player(processes, 'realtime')
        assert observer.spin_until(lambda: observer.values('clutch_dynamics')['silence ramp active'] == 'False'
                                   and int(observer.values('clutch_dynamics')['clamp_load accepted']) > accepted,
                                   30.0), processes.output(nodes['player'])

        # dynamics node killed: the thermal node holds its temperatures and says so
        kill_9(nodes['dynamics'])
        assert observer.spin_until(lambda: observer.diagnostic_says(
            'clutch_thermal', 'no clutch_contact for', DiagnosticStatus.WARN), 10.0)
        assert_running(processes, nodes, 'thermal', 'player', 'recorder')
        # ... restarted: a new session (its stamps go on, its friction work from 0), followed
        restart_dynamics_and_follow(observer, processes, nodes, 'realtime')

        kill_9(nodes['recorder'])
        info = recover_bag(bag)
        assert '/clutch_contact' in info and '/clutch_temperatures' in info
    finally:
        observer.close()
