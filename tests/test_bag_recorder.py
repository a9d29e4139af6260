"""The recorder node: what it writes is a rosbag2 Jazzy MCAP bag that independent readers
(rosbags, mcap-ros2-support) decode to exactly what was published."""
import math
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from clutch_msgs.msg import ClampLoad, ClutchContact, ClutchTemperatures, DrivelineState
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from clutch_bag.recorder import MESSAGE_LOST_DEADLOCKS
from harness import executable
from ros_bench import TestNode

pytestmark = pytest.mark.ros

NAMES = ['engine', 'flywheel', 'clutch_disc', 'gearbox', 'differential', 'left_half_shaft',
         'left_wheel', 'right_half_shaft', 'right_wheel']
COUNT = 20
QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def stamp(msg, i):
    msg.header.stamp.sec = 100 + i
    msg.header.stamp.nanosec = 1000 * i
    msg.header.frame_id = f'frame{i}'
    return msg


def make_messages(i):
    """Known field values per topic for message i (what the bag must give back)."""
    return {
        '/driveline_state': stamp(DrivelineState(
            inertia_names=NAMES, angle=[0.5 * i + k for k in range(9)],
            angular_velocity=[100.0 - i - k for k in range(9)],
            angular_acceleration=[-3.25 * k * i for k in range(9)],
            engine_torque=150.0 + i, resistive_torque=12.5, vehicle_speed=0.1 * i), i),
        '/clutch_contact': stamp(ClutchContact(
            state=i % 4, friction_torque=80.0 + i, flywheel_speed=200.0, disc_speed=190.0 - i,
            slip_speed=10.0 + i, sliding_speed=1.25, friction_coefficient=0.35,
            clamp_load=3000.0, lining_temperature=20.0 + 0.01 * i, friction_power=800.0,
            friction_work=5.5 * i, lining='new'), i),
        '/clamp_load': stamp(ClampLoad(
            clamp_load=1234.5 + i, pedal_position=math.nan if i % 2 else 0.25,
            engine_torque_commanded=bool(i % 3), engine_torque_demand=-40.0 + i,
            brake_torque=100.0 * i, source_id='test_publisher'), i),
        '/clutch_temperatures': stamp(ClutchTemperatures(
            disc_temperature=20.0 + i, flywheel_temperature=21.0 + i,
            pressure_plate_temperature=22.0 + i, heat_generated=10.0 * i,
            heat_stored=9.0 * i, heat_convected=0.75 * i, heat_conducted_out=0.25 * i,
            lining='worn'), i),
        '/chatter': String(data=f'hello {i} ünïcode'),
    }


TYPES = {'/driveline_state': DrivelineState, '/clutch_contact': ClutchContact,
         '/clamp_load': ClampLoad, '/clutch_temperatures': ClutchTemperatures,
         '/chatter': String}


def assert_same(expected, actual, path=''):
    """Field by field: every field of the published message equals the decoded one."""
    for name in expected.get_fields_and_field_types():
        want = getattr(expected, name)
        got = getattr(actual, name)
        where = f'{path}.{name}'
        if hasattr(want, 'get_fields_and_field_types'):
            assert_same(want, got, where)
        elif isinstance(want, float):
            assert (math.isnan(want) and math.isnan(got)) or want == got, where
        elif isinstance(want, str):
            assert want == got, where
        else:
            assert list(want) == list(got) if hasattr(want, '__len__') else want == got, where


@pytest.fixture(scope='module')
def node():
    rclpy.init()
    node = rclpy.create_node('bag_test_publisher')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def wait_for(predicate, timeout_s=15.0, what='condition'):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f'timed out waiting for {what}')


def start_recorder(processes, bag, *params):
    args = ['--ros-args', '-p', f'output:={bag}', '-p', 'discovery_period_s:=0.1']
    for param in params:
        args += ['-p', param]
    return processes.start('clutch_bag', 'recorder', *args)


def publish_all(node, topics, count=COUNT):
    """Create publishers, wait until the recorder subscribed, publish ``count`` of each."""
    publishers = {t: node.create_publisher(TYPES[t], t, QOS) for t in topics}
    for topic, publisher in publishers.items():
        wait_for(lambda: publisher.get_subscription_count() > 0, what=f'recorder on {topic}')
    published = {t: [] for t in topics}
    for i in range(count):
        messages = make_messages(i)
        for topic, publisher in publishers.items():
            publisher.publish(messages[topic])
            published[topic].append(messages[topic])
        time.sleep(0.002)
    return publishers, published


def stop(processes, recorder):
    time.sleep(1.0)    # let the last messages arrive
    code = processes.interrupt(recorder)
    output = processes.output(recorder)
    assert code == 0, output
    return output


@pytest.fixture(scope='module')
def recorded(node, tmp_path_factory):
    """One recording of the four clutch topics and a std_msgs topic, plus a late topic."""
    from harness import ProcessGroup
    tmp = tmp_path_factory.mktemp('recorded')
    group = ProcessGroup(tmp)
    bag = tmp / 'bag'
    recorder = start_recorder(group, bag)
    try:
        publishers, published = publish_all(node, list(TYPES))
        time.sleep(0.5)                                    # recorder running for a while
        late = node.create_publisher(String, 'late_topic', QOS)
        wait_for(lambda: late.get_subscription_count() > 0, what='recorder on late topic')
        late.publish(String(data='late'))
        output = stop(group, recorder)
    finally:
        group.close()
    for publisher in [*publishers.values(), late]:
        node.destroy_publisher(publisher)
    return bag, published, output


def test_recorder_reports_no_loss_at_exit(recorded):
    _, _, output = recorded
    assert 'lost 0' in output, output


def test_metadata_yaml_is_rosbag2_jazzy_v9(recorded):
    bag, published, _ = recorded
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy'
    assert info['relative_file_paths'] == ['bag_0.mcap']
    assert (bag / 'bag_0.mcap').is_file()
    assert info['files'][0]['path'] == 'bag_0.mcap'
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    for topic, messages in published.items():
        meta = topics[topic]['topic_metadata']
        assert topics[topic]['message_count'] == len(messages)
        assert meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'].startswith('RIHS01_')
        assert meta['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert topics['/late_topic']['message_count'] == 1
    assert info['message_count'] == sum(t['message_count'] for t in topics.values())
    assert info['files'][0]['message_count'] == info['message_count']


def test_mcap_channels_schemas_and_rosbag2_record(recorded):
    from mcap.reader import make_reader
    bag, _, _ = recorded
    with open(bag / 'bag_0.mcap', 'rb') as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert header.profile == 'ros2'
    channels = {c.topic: c for c in summary.channels.values()}
    schema = summary.schemas[channels['/driveline_state'].schema_id]
    assert schema.encoding == 'ros2msg' and schema.name == 'clutch_msgs/msg/DrivelineState'
    text = schema.data.decode()
    assert text.startswith('# State of the torsional driveline model')
    separator = '\n' + '=' * 80 + '\n'
    assert f'{separator}MSG: std_msgs/Header\n' in text
    assert f'{separator}MSG: builtin_interfaces/Time\n' in text
    assert text.index('MSG: std_msgs/Header') < text.index('MSG: builtin_interfaces/Time')
    for channel in channels.values():
        assert channel.message_encoding == 'cdr'
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        assert yaml.safe_load(channel.metadata['offered_qos_profiles'])[0]['durability']
    info = yaml.safe_load(metadata['rosbag2']['serialized_metadata'])
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'


def test_rosbags_anyreader_decodes_what_was_published(recorded):
    from rosbags.highlevel import AnyReader
    bag, published, _ = recorded
    got = {t: [] for t in published}
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic in got:
                got[connection.topic].append(reader.deserialize(raw, connection.msgtype))
    for topic, messages in published.items():
        assert len(got[topic]) == len(messages), topic
        for want, have in zip(messages, got[topic]):
            assert_same(want, have, topic)


def test_mcap_ros2_support_decodes_what_was_published(recorded):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    bag, published, _ = recorded
    got = {t: [] for t in published}
    with open(bag / 'bag_0.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, ros_msg in reader.iter_decoded_messages():
            if channel.topic in got:
                got[channel.topic].append(ros_msg)
    for topic, messages in published.items():
        assert len(got[topic]) == len(messages), topic
        for want, have in zip(messages, got[topic]):
            assert_same(want, have, topic)


def recorded_topics(bag):
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {t['topic_metadata']['name']: t['message_count']
            for t in info['topics_with_message_count']}


def test_include_and_exclude_regex(node, processes, tmp_path):
    bag = tmp_path / 'filtered'
    recorder = start_recorder(processes, bag, 'include_regex:=/clutch_.*',
                              'exclude_regex:=temperatures')
    contact = node.create_publisher(ClutchContact, 'clutch_contact', QOS)
    others = [node.create_publisher(ClutchTemperatures, 'clutch_temperatures', QOS),
              node.create_publisher(ClampLoad, 'clamp_load', QOS)]
    wait_for(lambda: contact.get_subscription_count() > 0, what='recorder on clutch_contact')
    for i in range(5):
        contact.publish(make_messages(i)['/clutch_contact'])
    stop(processes, recorder)
    for publisher in [contact, *others]:
        node.destroy_publisher(publisher)
    assert recorded_topics(bag) == {'/clutch_contact': 5}


def test_kill_9_then_recover_keeps_flushed_messages(node, processes, tmp_path):
    from rosbags.highlevel import AnyReader
    from clutch_bag.recovery import recover
    bag = tmp_path / 'killed'
    recorder = start_recorder(processes, bag, 'flush_period_s:=0.2', 'include_regex:=/clamp_load')
    publishers, published = publish_all(node, ['/clamp_load'], count=200)
    time.sleep(1.0)                 # several flush periods: everything is on disk
    os.killpg(recorder.pid, signal.SIGKILL)
    recorder.wait()
    for publisher in publishers.values():
        node.destroy_publisher(publisher)
    assert not (bag / 'metadata.yaml').exists()
    result = recover(bag, progress=False)
    assert result.messages == 200
    assert 'not finalized' in result.skipped or 'stopped early' in result.skipped
    assert recorded_topics(Path(result.output)) == {'/clamp_load': 200}
    with AnyReader([Path(result.output)]) as reader:
        decoded = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    for want, have in zip(published['/clamp_load'], decoded):
        assert_same(want, have)


def test_help_prints_parameters_and_records_nothing(processes, tmp_path):
    proc = subprocess.Popen([str(executable('clutch_bag', 'recorder')), '--help'], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    output, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, output
    assert 'include_regex (default' in output and 'example: recorder' in output
    assert list(tmp_path.iterdir()) == []                   # no bag was started


@pytest.mark.parametrize('param, problem', [
    ('max_bag_duration_s:=-1.0', 'Parameter max_bag_duration_s out of range'),
    ('max_bag_size_bytes:=-1', 'Parameter max_bag_size_bytes out of range'),
    ('max_bag_size_bytes:=1000', 'max_bag_size_bytes (1000) is below chunk_size_bytes (16384)'),
])
def test_bad_split_limits_are_a_one_line_error(processes, tmp_path, param, problem):
    recorder = start_recorder(processes, tmp_path / 'bag', param)
    assert recorder.wait(30) == 2
    output = processes.output(recorder).strip()
    assert problem in output and len(output.splitlines()) == 1, output
    assert not (tmp_path / 'bag').exists()


def test_second_ctrl_c_while_closing_still_finalizes_the_bag(processes, tmp_path):
    bag = tmp_path / 'bag'
    recorder = start_recorder(processes, bag, 'chunk_size_bytes:=67108864')  # all in one chunk
    # a participant of its own: the module's one may still be matched to a killed recorder
    bench = TestNode('impatient_publisher')
    try:
        publisher = bench.node.create_publisher(String, 'impatient', QOS)
        wait_for(lambda: publisher.get_subscription_count() > 0, what='recorder on impatient')
        for i in range(300):
            publisher.publish(String(data=str(i)))
            time.sleep(0.001)
        time.sleep(1.0)
        os.killpg(recorder.pid, signal.SIGINT)
        for _ in range(10):                                       # impatient user
            time.sleep(0.01)
            if recorder.poll() is None:
                os.killpg(recorder.pid, signal.SIGINT)
        assert recorder.wait(20) == 0
        output = processes.output(recorder)
        assert 'Traceback' not in output and 'written' in output, output
    finally:
        bench.close()
    assert recorded_topics(bag)['/impatient'] == 300, output      # finalized: metadata.yaml


def test_a_flood_of_lost_samples_does_not_freeze_the_recorder(processes, tmp_path):
    """Best-effort floods that the middleware partly drops (its sample-lost path runs all
    the time): each recording ends on Ctrl-C. With rmw_fastrtps 8.4.3 and the MESSAGE_LOST
    event armed, the second of these froze the recorder in EventHandler.take_data (a
    lock-order inversion with the receive thread), Ctrl-C and all."""
    flood = String(data='x' * 2000)
    for run in range(3):
        recorder = start_recorder(processes, tmp_path / f'bag{run}')
        bench = TestNode(f'flooder{run}')
        try:
            publisher = bench.node.create_publisher(
                String, 'flood', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
            wait_for(lambda: publisher.get_subscription_count() > 0, what='recorder on flood')
            start = time.monotonic()
            while time.monotonic() - start < 4.0:
                publisher.publish(flood)
            code = processes.interrupt(recorder)
        finally:
            bench.close()
        output = processes.output(recorder)
        assert code == 0, output
        assert re.search(r'written [1-9]', output), output


def test_a_starved_recorder_counts_every_message_that_never_reached_it(node, processes, tmp_path):
    """The recorder's process stopped (SIGSTOP) for 0.8 s under a 2 kHz stream of
    grid-stamped messages (1 ms stamps) whose publisher keeps 1000 samples: what the publisher
    dropped meanwhile (about 600) never reaches the bag, and the recorder counts it: written +
    missing = published from the first message it received on, to the message. The stop
    stays under a second: with rmw_fastrtps's own set-up a Fast DDS writer judges a
    shared-memory listener that showed no activity for 1 s as dead and replaces its port,
    which can leave the stopped reader deaf (clutch_common.fast_dds_profile; not what this
    test is about)."""
    from clutch_bag.bag_reader import BagReader
    from clutch_common import cdr
    from clutch_common.qos import SUITE_QOS
    bag = tmp_path / 'starved'
    recorder = start_recorder(processes, bag, 'include_regex:=/clamp_load')
    publisher = node.create_publisher(ClampLoad, 'clamp_load', SUITE_QOS)
    wait_for(lambda: publisher.get_subscription_count() > 0, what='recorder on /clamp_load')
    # the subscriber's side of a DDS match lags the publisher's (2.3 and 3.0 s on a busy
    # machine in CI): what is sent before it is not the recorder's to count, so it is
    # stopped 4.5 s into the stream, and the books start at the first message in the bag
    published, stopped, resumed = 11500, 9000, 10600        # 2 kHz: stopped for 0.8 s
    start = time.monotonic()
    for k in range(published):
        if k == stopped:
            os.killpg(recorder.pid, signal.SIGSTOP)
        if k == resumed:
            os.killpg(recorder.pid, signal.SIGCONT)
        publisher.publish(cdr.write_clamp_load(k * 1_000_000, 100.0, 0.0, 'grid_publisher'))
        time.sleep(max(0.0, start + (k + 1) * 0.0005 - time.monotonic()))
    output = stop(processes, recorder)
    node.destroy_publisher(publisher)
    written = recorded_topics(bag)['/clamp_load']
    first = next(BagReader(bag, progress=False).messages({'/clamp_load'}))
    first_k = cdr.read_clamp_load(first.data).stamp_ns // 1_000_000
    assert first_k < stopped - 1000, f'the recorder matched only at message {first_k}\n{output}'
    missing = int(re.search(r'missing from the period grid (\d+)', output).group(1))
    assert missing > 0 and written + missing == published - first_k, output
    assert f'/clamp_load {missing}' in output
    # the middleware saw the same drop (a reliable writer's GAP); counted once in the total;
    # rmw_fastrtps's count is not taken (its MESSAGE_LOST event can deadlock: recorder)
    middleware = 'n/a' if rclpy.get_rmw_implementation_identifier() in MESSAGE_LOST_DEADLOCKS else missing
    assert f'middleware {middleware})' in output and f'lost {missing} ' in output


def test_a_namespaced_recorder_keeps_its_own_rigs_statuses_and_log_lines(node, processes, tmp_path):
    """Issue 24: rig /rigA's recorder recorded /rigB's statuses, log lines and parameter
    events too. By default it keeps the messages that name a /rigA node (and statuses that
    name no node: it cannot tell whose), counts the others; shared_topics:=all keeps all."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rcl_interfaces.msg import Log
    from clutch_bag.bag_reader import BagReader, MessageDecoder
    own, everything = tmp_path / 'own', tmp_path / 'all'
    recorders = [processes.start('clutch_bag', 'recorder', '--ros-args', '-r', f'__ns:=/rigA',
                                 '-r', f'__node:={name}', '-p', f'output:={bag}',
                                 '-p', 'discovery_period_s:=0.1', *extra)
                 for name, bag, extra in (('rec_own', own, ()),
                                          ('rec_all', everything, ('-p', 'shared_topics:=all')))]
    diagnostics = node.create_publisher(DiagnosticArray, '/diagnostics', QOS)
    from rclpy.qos import DurabilityPolicy
    rosout = node.create_publisher(Log, '/rosout', QoSProfile(      # as rcl's rosout publishers
        depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    wait_for(lambda: diagnostics.get_subscription_count() >= 2 and rosout.get_subscription_count() >= 2,
             timeout_s=60.0, what='both recorders on /diagnostics and /rosout')
    # the subscriber's side of a match lags the publisher's: the same messages in rounds, so
    # that a round sent before a recorder's side has matched costs nothing
    names = ('/rigA/dynamics_node: driveline', '/rigB/dynamics_node: driveline', 'my_ecu: link')
    for _ in range(6):
        for name in names:
            diagnostics.publish(DiagnosticArray(status=[DiagnosticStatus(name=name)]))
        for logger in ('rigA.thermal_node', 'rigB.thermal_node', 'rigA.sub.player'):
            rosout.publish(Log(name=logger, msg='hello'))
        time.sleep(0.5)
    outputs = [stop(processes, recorder) for recorder in recorders]
    decoder = MessageDecoder()

    def recorded(bag):
        seen = {'/diagnostics': [], '/rosout': []}
        for raw in BagReader(bag, progress=False).messages(set(seen)):
            msg = decoder.decode(raw)
            seen[raw.channel.topic].append(msg.status[0].name if raw.channel.topic == '/diagnostics'
                                           else msg.name)
        published = set(names) | {'rigA.thermal_node', 'rigB.thermal_node', 'rigA.sub.player'}
        return {topic: list(dict.fromkeys(n for n in found if n in published))
                for topic, found in seen.items()}

    assert recorded(own) == {'/diagnostics': ['/rigA/dynamics_node: driveline', 'my_ecu: link'],
                             '/rosout': ['rigA.thermal_node', 'rigA.sub.player']}, outputs[0]
    assert re.search(r'/diagnostics [1-6], /rosout [1-6]', outputs[0]), outputs[0]
    assert 'of other rigs not recorded' in outputs[0]
    assert ' lost 0 ' in outputs[0], outputs[0]
    assert recorded(everything) == {'/diagnostics': list(names),
                                    '/rosout': ['rigA.thermal_node', 'rigB.thermal_node', 'rigA.sub.player']}
    inspect = subprocess.run([str(executable('clutch_bag', 'inspect')), 'info', '--no-progress', str(own)],
                             capture_output=True, text=True, timeout=60)
    assert '  /rigA/dynamics_node (/diagnostics)' in inspect.stdout, inspect.stdout
    assert '  /rigA/thermal_node (/rosout)' in inspect.stdout and 'rigB' not in inspect.stdout


def test_the_bag_ends_with_the_recorders_own_final_status(node, processes, tmp_path):
    """A run shorter than the recorder's 1 Hz status (a 0.4 s lockstep rig in CI) left no
    status of the recorder in its own bag, or one from before its last messages. At the stop
    it records its final status, which accounts for every message before it."""
    from clutch_bag.bag_reader import BagReader, MessageDecoder
    bag = tmp_path / 'bag'
    recorder = start_recorder(processes, bag)
    publisher = node.create_publisher(String, 'short_run', QOS)
    try:
        wait_for(lambda: publisher.get_subscription_count() > 0, what='recorder on short_run')
        for i in range(5):
            publisher.publish(String(data=str(i)))
        code = processes.interrupt(recorder)              # at once: no 1 Hz tick after these
        output = processes.output(recorder)
        assert code == 0, output
    finally:
        node.destroy_publisher(publisher)
    decoder = MessageDecoder()
    messages = list(BagReader(bag, progress=False).messages())
    topic, last = messages[-1].channel.topic, decoder.decode(messages[-1])
    assert topic == '/diagnostics' and last.status[0].name == '/recorder: bag recording', topic
    values = {kv.key: kv.value for kv in last.status[0].values}
    before = len(messages) - 1
    assert (values['received'], values['written'], values['write_failed']) == (str(before), str(before), '0'), values
    assert sum(m.channel.topic == '/short_run' for m in messages) == 5
    assert last.status[0].message == 'recording, no loss'


def test_a_topic_that_stops_while_its_publisher_stays_is_reported_silent(node, processes, tmp_path):
    """A bag lacked the last 13 s of clutch_temperatures while its recorder said "no loss"
    (its shared-memory path from the thermal node had gone deaf; clutch_bag.silent_topics).
    Two grid-stamped topics at 100 Hz, then one stops while its publisher stays: the
    recorder's status turns WARN naming it (in the bag, on /diagnostics) and its exit line
    says so; nothing is counted as lost, and the topic that went on is never named."""
    from clutch_bag.bag_reader import BagReader, MessageDecoder
    from clutch_common import cdr
    from clutch_common.qos import SUITE_QOS
    bag = tmp_path / 'silent'
    recorder = start_recorder(processes, bag, 'include_regex:=/silence_.*|/diagnostics')
    going_on = node.create_publisher(ClampLoad, 'silence_going_on', SUITE_QOS)
    stopping = node.create_publisher(ClampLoad, 'silence_stopping', SUITE_QOS)
    try:
        for publisher in (going_on, stopping):
            wait_for(lambda: publisher.get_subscription_count() > 0, what='the recorder')
        start = time.monotonic()
        for k in range(500):                                   # 5 s at 100 Hz
            data = cdr.write_clamp_load(k * 10_000_000, 100.0, 0.0, 'grid_publisher')
            going_on.publish(data)
            if k < 150:                                        # 1.5 s, then silent
                stopping.publish(data)
            time.sleep(max(0.0, start + (k + 1) * 0.01 - time.monotonic()))
        output = stop(processes, recorder)
    finally:
        node.destroy_publisher(going_on)
        node.destroy_publisher(stopping)
    summary = next(line for line in output.splitlines() if ' lost ' in line)
    assert ' lost 0 ' in summary and 'silent while published: /silence_stopping for' in summary, summary
    decoder = MessageDecoder()
    statuses = [decoder.decode(m).status[0]
                for m in BagReader(bag, progress=False).messages({'/diagnostics'})]
    statuses = [s for s in statuses if s.name == '/recorder: bag recording']
    silent = [s for s in statuses if 'silent while published' in s.message]
    assert silent and all(s.level == 1 and '/silence_going_on' not in s.message for s in silent), \
        [s.message for s in statuses]
    assert statuses[0].message == 'recording, no loss'
