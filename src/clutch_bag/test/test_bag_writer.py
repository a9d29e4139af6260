"""BagWriter splitting a bag (max_bag_duration_s, max_bag_size_bytes) and BagReader reading a
split bag as one, without ROS: the same messages as the unsplit bag, to the log time; every
file finalized, named and listed as rosbag2 does; metadata.yaml rewritten as each file
closes; the reading order of files and of channels numbered differently in each file."""
import math

import pytest
import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from rosbags.typesys import Stores, get_typestore

from clutch_bag import schemas
from clutch_bag.bag_reader import BagReader
from clutch_bag.bag_writer import BagWriter
from clutch_bag.mcap_file import LIBRARY, McapFile, TopicRecord

STRING = 'std_msgs/msg/String'
START_NS = 1_700_000_000_000_000_000
STEP_NS = 1_000_000                         # one message per topic every 1 ms
COUNT = 3000
STORE = get_typestore(Stores.ROS2_JAZZY)
COMPRESSION_TYPES = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD,
                     'lz4': CompressionType.LZ4}


def cdr(text):
    return STORE.serialize_cdr(STORE.types[STRING](data=text), STRING)


def write_bag(path, late_at=COUNT // 2, **limits):
    """/chatter from the start, /late from message late_at on (a topic that appears in a
    later file); log time k ms, publish time 1 ns later. Returns the closed BagWriter."""
    writer = BagWriter(path, chunk_size_bytes=4096, **limits)
    chatter = writer.add_topic('/chatter', STRING, schemas.full_definition(STRING))
    late = None
    for k in range(COUNT):
        t = START_NS + k * STEP_NS
        writer.write(chatter, cdr(f'chatter {k}'), t, t + 1)
        if k == late_at:
            late = writer.add_topic('/late', STRING, schemas.full_definition(STRING))
        if late is not None:
            writer.write(late, cdr(f'late {k}'), t, t + 1)
    writer.close()
    return writer


def messages(bag):
    return [(m.channel.topic, m.data, m.log_time_ns, m.publish_time_ns)
            for m in BagReader(bag, progress=False).messages()]


def metadata(bag):
    return yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


def file_contents(path):
    """(message count, first and last log time, topics of the summary) of one MCAP file."""
    with open(path, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        times = [m.log_time for _, _, m in reader.iter_messages()]
    return len(times), min(times), max(times), sorted(c.topic for c in summary.channels.values())


@pytest.fixture(scope='module')
def unsplit(tmp_path_factory):
    bag = tmp_path_factory.mktemp('unsplit') / 'bag'
    write_bag(bag)
    return bag


@pytest.mark.parametrize('limits', [{'max_bag_size_bytes': 16384},
                                    {'max_bag_duration_s': 0.25}], ids=['size', 'duration'])
def test_a_split_bag_holds_the_unsplit_bags_messages_in_finalized_listed_files(
        unsplit, tmp_path, limits):
    bag = tmp_path / 'split'
    writer = write_bag(bag, **limits)
    assert messages(bag) == messages(unsplit)            # topic, bytes, log and publish time
    info = metadata(bag)
    names = [f'split_{k}.mcap' for k in range(writer.file_count)]
    assert writer.file_count > 4 and sorted(p.name for p in bag.glob('*.mcap')) == sorted(names)
    assert info['relative_file_paths'] == names == [f['path'] for f in info['files']]
    assert info['message_count'] == writer.message_count == 2 * COUNT - COUNT // 2
    assert {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']} \
        == {'/chatter': COUNT, '/late': COUNT - COUNT // 2}
    previous_end = 0
    for entry in info['files']:
        count, first, last, topics = file_contents(bag / entry['path'])      # opens alone
        assert entry['message_count'] == count
        assert entry['starting_time']['nanoseconds_since_epoch'] == first >= previous_end
        assert entry['duration']['nanoseconds'] == last - first
        assert topics[0] == '/chatter' and set(topics) <= {'/chatter', '/late'}
        if 'max_bag_duration_s' in limits:
            assert last - first <= 0.25e9
        previous_end = last
    later = [file_contents(bag / name)[3] for name in names[writer.file_count // 2 + 1:]]
    assert all(topics == ['/chatter', '/late'] for topics in later)   # every file: every topic
    assert info['starting_time']['nanoseconds_since_epoch'] == START_NS
    assert info['duration']['nanoseconds'] == (COUNT - 1) * STEP_NS
    assert not list(bag.glob('*.tmp'))


def test_a_file_closes_at_the_first_message_past_a_limit(tmp_path):
    """Size: at the first message after the file has max_bag_size_bytes on disk, so what
    follows is the chunk in memory and the summary; duration: before the first message more
    than max_bag_duration_s after the file's first one."""
    bag = tmp_path / 'size'
    write_bag(bag, max_bag_size_bytes=16384)
    for entry in metadata(bag)['files'][:-1]:
        with open(bag / entry['path'], 'rb') as f:
            chunks = make_reader(f).get_summary().chunk_indexes
        ends = [c.chunk_start_offset + c.chunk_length + c.message_index_length for c in chunks]
        reached = [end >= 16384 for end in ends]
        assert True in reached and reached.index(True) >= len(ends) - 2, (entry, ends)
    bag = tmp_path / 'duration'
    write_bag(bag, max_bag_duration_s=0.25)
    spans = [f['duration']['nanoseconds'] for f in metadata(bag)['files']]
    assert spans[:-1] == [250 * STEP_NS] * (len(spans) - 1)     # 251 periods: 0 .. 250 ms


@pytest.mark.parametrize('limits', [{}, {'max_bag_size_bytes': 16384}, {'max_bag_duration_s': 0.25}],
                         ids=['unsplit', 'size', 'duration'])
def test_write_many_writes_the_bag_write_writes_message_by_message(tmp_path, limits):
    """The recorder's block write: blocks of 1 to 13 messages give the very files and
    metadata.yaml of write() one by one (publish time = log time), splits included."""
    bags = []
    for way in ('one_by_one', 'blocks'):
        writer = BagWriter(tmp_path / way / 'bag', chunk_size_bytes=4096, **limits)
        chatter = writer.add_topic('/chatter', STRING, schemas.full_definition(STRING))
        late = writer.add_topic('/late', STRING, schemas.full_definition(STRING))
        stream = [(late if k % 3 == 0 else chatter, cdr(f'message {k}'), START_NS + k * STEP_NS // 2)
                  for k in range(COUNT)]
        if way == 'one_by_one':
            for channel, data, log_ns in stream:
                writer.write(channel, data, log_ns)
        else:
            start, size = 0, 1
            while start < len(stream):
                writer.write_many(stream[start:start + size])
                start, size = start + size, size % 13 + 1
        writer.close()
        bags.append(tmp_path / way / 'bag')
    files = [sorted(p.name for p in bag.iterdir()) for bag in bags]
    assert files[0] == files[1] and (len(files[0]) > 3 or not limits)
    for name in files[0]:
        assert (bags[0] / name).read_bytes() == (bags[1] / name).read_bytes(), name


def test_metadata_yaml_lists_the_closed_files_as_each_closes(tmp_path):
    bag = tmp_path / 'growing'
    writer = BagWriter(bag, chunk_size_bytes=4096, max_bag_duration_s=0.01)
    chatter = writer.add_topic('/chatter', STRING, schemas.full_definition(STRING))
    seen = []
    for k in range(40):
        writer.write(chatter, cdr(str(k)), START_NS + k * STEP_NS)
        if (bag / 'metadata.yaml').exists():
            info = metadata(bag)
            seen.append((info['relative_file_paths'], info['message_count']))
    assert not (bag / 'metadata.yaml.tmp').exists()
    assert seen[0] == (['growing_0.mcap'], 11)
    assert seen[-1][0] == ['growing_0.mcap', 'growing_1.mcap', 'growing_2.mcap']
    assert all(count == 11 * len(paths) for paths, count in seen)      # the closed files only
    writer.close()
    assert metadata(bag)['message_count'] == 40 and len(metadata(bag)['files']) == 4


@pytest.mark.parametrize('compression', ['none', 'zstd', 'lz4'])
def test_a_file_is_byte_for_byte_what_mcaps_own_writer_writes(tmp_path, compression):
    """McapFile packs messages itself: the file is the one mcap's Writer writes for the same
    schemas, channels (one registered after the first chunks), messages and metadata."""
    topics = [TopicRecord('/chatter', STRING, schemas.full_definition(STRING), 'qos: a', [], 'RIHS01_x'),
              TopicRecord('/late', STRING, schemas.full_definition(STRING), 'qos: b', [], 'RIHS01_y')]
    ours = McapFile(tmp_path / 'ours.mcap', chunk_size_bytes=4096, compression=compression)
    with open(tmp_path / 'mcap.mcap', 'wb') as stream:
        theirs = Writer(stream, chunk_size=4096, compression=COMPRESSION_TYPES[compression])
        theirs.start(profile='ros2', library=LIBRARY)
        schema = theirs.register_schema(STRING, 'ros2msg', topics[0].definition.encode())

        def register(topic):
            ours.add_channel(topic)
            return theirs.register_channel(topic.name, 'cdr', schema, {
                'offered_qos_profiles': topic.offered_qos_yaml, 'topic_type_hash': topic.type_hash})
        chatter = register(topics[0])
        for k in range(2000):
            if k == 700:
                late = register(topics[1])
            channel = late if k >= 700 and k % 3 == 0 else chatter
            data, log_ns, publish_ns = cdr(f'message {k}'), START_NS + 7 * k, START_NS + 7 * k - 5
            ours.write(channel, data, log_ns, publish_ns, k)
            theirs.add_message(channel, log_ns, data, publish_ns, k)
            if k == 1500:
                ours.flush()
                theirs.flush()
        ours.close('serialized: metadata', 'jazzy')
        theirs.flush()
        theirs.add_metadata('rosbag2', {'serialized_metadata': 'serialized: metadata',
                                        'ROS_DISTRO': 'jazzy'})
        theirs.finish()
    assert (tmp_path / 'ours.mcap').read_bytes() == (tmp_path / 'mcap.mcap').read_bytes()
    with open(tmp_path / 'ours.mcap', 'rb') as f:
        summary = make_reader(f).get_summary()
    assert len(summary.chunk_indexes) > 10 and summary.statistics.message_count == 2000


def test_files_are_read_in_split_order_without_metadata(tmp_path):
    """A split bag whose metadata.yaml is gone (or a file the recorder had open when it was
    killed, which metadata.yaml does not list yet): bag_10.mcap after bag_9.mcap."""
    bag = tmp_path / 'bag'
    writer = write_bag(bag, max_bag_size_bytes=4096)
    assert writer.file_count > 11
    expected = messages(bag)
    info = metadata(bag)
    (bag / 'metadata.yaml').unlink()
    assert messages(bag) == expected
    info['relative_file_paths'] = info['relative_file_paths'][:3]
    (bag / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}))
    assert messages(bag) == expected


def test_files_that_number_their_channels_differently_read_as_one_bag(tmp_path):
    """rosbag2 registers a new file's topics in the order of a hash map: the same topic may
    have another channel id in each file. The reader's channels are the bag's topics."""
    bag = tmp_path / 'bag'
    bag.mkdir()
    for k, order in enumerate((['/a', '/b'], ['/b', '/a'])):
        with open(bag / f'bag_{k}.mcap', 'wb') as f:
            writer = Writer(f)
            writer.start(profile='ros2')
            schema = writer.register_schema(STRING, 'ros2msg', schemas.full_definition(STRING).encode())
            ids = {topic: writer.register_channel(topic, 'cdr', schema) for topic in order}
            for topic in ('/a', '/b'):
                writer.add_message(ids[topic], START_NS + k, cdr(f'{topic} {k}'), START_NS + k)
            writer.finish()
    reader = BagReader(bag, progress=False)
    got = [(m.channel.topic, m.channel.id, m.data) for m in reader.messages()]
    assert got == [('/a', 1, cdr('/a 0')), ('/b', 2, cdr('/b 0')),
                   ('/a', 1, cdr('/a 1')), ('/b', 2, cdr('/b 1'))]
    assert sorted(c.topic for c in reader.channels.values()) == ['/a', '/b']
    assert reader.report.summary() == ''


@pytest.mark.parametrize('limits, problem', [
    ({'max_bag_duration_s': -1.0}, 'max_bag_duration_s must be a duration >= 0'),
    ({'max_bag_duration_s': math.inf}, 'max_bag_duration_s must be a duration >= 0'),
    ({'max_bag_size_bytes': -1}, 'max_bag_size_bytes must be >= 0'),
    ({'max_bag_size_bytes': 4095}, 'max_bag_size_bytes (4095) is below chunk_size_bytes (4096)'),
])
def test_bad_split_limits_are_one_line_errors_and_create_nothing(tmp_path, limits, problem):
    with pytest.raises(ValueError) as caught:
        BagWriter(tmp_path / 'bag', chunk_size_bytes=4096, **limits)
    assert problem in str(caught.value) and '\n' not in str(caught.value)
    assert not (tmp_path / 'bag').exists()
