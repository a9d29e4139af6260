"""A third independent reader of the recorder's bags: Foxglove's own JavaScript libraries.

tests/interop_js/read_bag.mjs reads the MCAP file with @mcap/core (indexed reader), parses
each ros2msg schema with @foxglove/rosmsg and decodes the CDR messages with
@foxglove/rosmsg2-serialization -- the code path of Foxglove Studio -- and prints one JSON
line per message. Every published message must come back field by field (next to rosbags
and mcap-ros2-support in test_bag_recorder.py), for each chunk compression the recorder
writes. scripts/setup.sh installs the npm packages (npm ci in tests/interop_js).
"""
import json
import math
import subprocess
import time
from collections import defaultdict
from types import SimpleNamespace

import pytest
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from harness import ProcessGroup, js_command
from test_bag_recorder import (COUNT, QOS, TYPES, node, publish_all,  # noqa: F401 (node)
                               recorded_topics, start_recorder, stop, wait_for)

pytestmark = pytest.mark.ros

DIAGNOSTICS_FRAME = 'interop_js'          # tells our /diagnostics from the recorder's own
#: declared during the recording: /parameter_events with every ParameterValue array type,
#: int64 beyond 2**53 (a BigInt in JS), NaN / -inf doubles, bytes 0x00 and 0xff
PARAMETERS = {'ints': [1, -2, 2**60, -2**63], 'doubles': [0.5, math.nan, -math.inf],
              'bytes': [b'\x00', b'\xff'], 'bools': [True, False], 'strings': ['é', ''],
              'big': 2**63 - 1}


def clock_message(i):
    return Clock(clock=Time(sec=1000 + i, nanosec=999_999_999 - i))


def diagnostics_message(i):
    """0, 1 or 2 statuses with 0..2 key/values, non-ASCII text, every level."""
    array = DiagnosticArray()
    array.header.stamp.sec, array.header.stamp.nanosec = 200 + i, 7 * i
    array.header.frame_id = DIAGNOSTICS_FRAME
    array.status = [DiagnosticStatus(level=bytes([(i + k) % 4]), name=f'clutch/{k}',
                                     message=f'état {i}', hardware_id='bench',
                                     values=[KeyValue(key=f'k{j}', value=str(i * j))
                                             for j in range(k + 1)])
                    for k in range(i % 3)]
    return array


@pytest.fixture(scope='module')
def foxglove():
    """The `node` command that runs read_bag.mjs; fails (never skips) without the setup."""
    return js_command('read_bag.mjs')


def read_with_foxglove(foxglove, mcap):
    proc = subprocess.run([*foxglove, str(mcap)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return [json.loads(line) for line in proc.stdout.splitlines()]


@pytest.fixture(scope='module', params=['none', 'zstd', 'lz4'])
def recorded(request, node, tmp_path_factory):  # noqa: F811 (node: the imported fixture)
    """A bag of the four clutch topics, /chatter, /clock, /diagnostics and /parameter_events
    (chunks uncompressed, zstd or lz4): .mcap, .bag (directory), .published ({topic: [messages
    published]}), .parameters ({name: value} declared), .compression."""
    compression = request.param
    tmp = tmp_path_factory.mktemp(f'foxglove_{compression}')
    group = ProcessGroup(tmp)
    bag = tmp / 'bag'
    recorder = start_recorder(group, bag, f'compression:={compression}')
    extra = {'/clock': (node.create_publisher(Clock, '/clock', QOS), clock_message),
             '/diagnostics': (node.create_publisher(DiagnosticArray, '/diagnostics', QOS),
                              diagnostics_message)}
    try:
        publishers, published = publish_all(node, list(TYPES))
        for topic, (publisher, make) in extra.items():
            wait_for(lambda: publisher.get_subscription_count() > 0, what=f'recorder on {topic}')
            published[topic] = [make(i) for i in range(COUNT)]
            for message in published[topic]:
                publisher.publish(message)
                time.sleep(0.002)
        wait_for(lambda: node.count_subscribers('/parameter_events') > 0,
                 what='recorder on /parameter_events')
        parameters = {f'interop_{compression}_{name}': value
                      for name, value in PARAMETERS.items()}
        for name, value in parameters.items():
            node.declare_parameter(name, value)
        output = stop(group, recorder)
    finally:
        group.close()
    for publisher in [*publishers.values(), *(p for p, _ in extra.values())]:
        node.destroy_publisher(publisher)
    assert 'lost 0' in output, output
    return SimpleNamespace(mcap=bag / 'bag_0.mcap', bag=bag, published=published,
                           parameters=parameters, compression=compression)


@pytest.fixture(scope='module')
def decoded(foxglove, recorded):
    """{topic: [(log_time, message JSON)]} as read_bag.mjs printed them, in file order."""
    by_topic = defaultdict(list)
    for line in read_with_foxglove(foxglove, recorded.mcap):
        assert sorted(line) == ['log_time', 'message', 'topic'], line
        by_topic[line['topic']].append((int(line['log_time']), line['message']))
    return by_topic


def assert_decoded(want, got, path):
    """want: an rclpy message (or field value); got: what read_bag.mjs printed for it.

    JSON conventions of read_bag.mjs: non-finite floats are "NaN" / "Infinity" / "-Infinity",
    integers beyond 2**53 decimal strings, `byte` fields numbers, Time {sec, nanosec}."""
    if hasattr(want, 'get_fields_and_field_types'):
        fields = want.get_fields_and_field_types()
        assert isinstance(got, dict) and sorted(got) == sorted(fields), f'{path}: {got!r}'
        for name in fields:
            assert_decoded(getattr(want, name), got[name], f'{path}.{name}')
    elif hasattr(want, 'item') and not hasattr(want, '__len__'):     # numpy scalar
        assert_decoded(want.item(), got, path)
    elif isinstance(want, bytes) and isinstance(got, int):           # byte
        assert len(want) == 1 and got == want[0], f'{path}: {want!r} != {got!r}'
    elif isinstance(want, (str, bool)):
        assert type(got) is type(want) and got == want, f'{path}: {want!r} != {got!r}'
    elif isinstance(want, float):
        if not math.isfinite(want):
            text = 'NaN' if math.isnan(want) else 'Infinity' if want > 0 else '-Infinity'
            assert got == text, f'{path}: {want!r} != {got!r}'
        else:
            assert type(got) in (int, float) and got == want, f'{path}: {want!r} != {got!r}'
    elif isinstance(want, int):
        assert type(got) in (int, str) and int(got) == want, f'{path}: {want!r} != {got!r}'
    else:                                                            # sequence / array
        want = list(want)
        assert isinstance(got, list) and len(got) == len(want), f'{path}: {want!r} != {got!r}'
        for k, (w, g) in enumerate(zip(want, got)):
            assert_decoded(w, g, f'{path}[{k}]')


def test_foxglove_reads_every_message_and_the_chunks_are_compressed(recorded, decoded):
    from mcap.reader import make_reader
    with open(recorded.mcap, 'rb') as f:
        chunks = {c.compression for c in make_reader(f).get_summary().chunk_indexes}
    assert chunks == {'' if recorded.compression == 'none' else recorded.compression}
    counts = recorded_topics(recorded.bag)
    assert {topic: len(messages) for topic, messages in decoded.items()} == \
        {topic: count for topic, count in counts.items() if count}
    for topic, messages in recorded.published.items():
        if topic != '/diagnostics':                 # the recorder publishes there too
            assert counts[topic] == len(messages), topic
    info = yaml.safe_load((recorded.bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    log_times = [t for messages in decoded.values() for t, _ in messages]
    start = info['starting_time']['nanoseconds_since_epoch']
    assert min(log_times) == start
    assert max(log_times) == start + info['duration']['nanoseconds']


def test_foxglove_decodes_what_was_published(recorded, decoded):
    for topic, messages in recorded.published.items():
        got = decoded[topic]
        if topic == '/diagnostics':
            got = [m for m in got if m[1]['header']['frame_id'] == DIAGNOSTICS_FRAME]
        assert len(got) == len(messages), topic
        for i, (want, (_, have)) in enumerate(zip(messages, got)):
            assert_decoded(want, have, f'{topic}[{i}]')


def test_foxglove_decodes_the_declared_parameters(recorded, decoded):
    got = {p['name']: p['value'] for _, event in decoded['/parameter_events']
           for p in event['new_parameters']}
    for name, value in recorded.parameters.items():
        assert name in got, sorted(got)
        assert_decoded(Parameter(name, value=value).to_parameter_msg().value, got[name], name)


def test_foxglove_agrees_with_rclpy_on_every_topic(recorded, decoded):
    """Topics nobody in the test published (the recorder's own /diagnostics, /rosout,
    /parameter_events): Foxglove's decoding equals rclpy's deserialization of the same bytes,
    with the same log times."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from clutch_bag.graph_topics import message_class
    reference = defaultdict(list)
    with open(recorded.mcap, 'rb') as f:
        for schema, channel, message in make_reader(f).iter_messages():
            reference[channel.topic].append(
                (message.log_time, deserialize_message(message.data, message_class(schema.name))))
    assert sorted(reference) == sorted(decoded)
    assert {'/rosout', '/parameter_events', '/clock', '/diagnostics'} <= set(reference)
    for topic, messages in reference.items():
        assert [t for t, _ in decoded[topic]] == [t for t, _ in messages], topic
        for i, ((_, want), (_, have)) in enumerate(zip(messages, decoded[topic])):
            assert_decoded(want, have, f'{topic}[{i}]')


def test_unreadable_files_exit_2_with_one_line(foxglove, recorded, tmp_path):
    mcap = recorded.mcap
    garbage = tmp_path / 'garbage.mcap'
    garbage.write_bytes(b'not an mcap file at all\n')
    truncated = tmp_path / 'truncated.mcap'
    truncated.write_bytes(mcap.read_bytes()[:mcap.stat().st_size // 2])
    for path in [garbage, truncated, tmp_path / 'missing.mcap']:
        proc = subprocess.run([*foxglove, str(path)], capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2, (path, proc.stdout, proc.stderr)
        assert proc.stdout == '' and proc.stderr.count('\n') == 1, proc.stderr
        assert proc.stderr.startswith(f'read_bag.mjs: cannot read {path}: '), proc.stderr
