"""The player node: publishes a bag's recorded bytes, in order, with /clock (a split bag as
one); clear errors."""
import time

import pytest
import rclpy
from clutch_msgs.msg import ClampLoad
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock

from clutch_bag import schemas
from clutch_bag.bag_writer import BagWriter
from clutch_common.stamps import join_ns

pytestmark = pytest.mark.ros

TYPE = 'clutch_msgs/msg/ClampLoad'
COUNT = 30
START_NS = 1_700_000_000_000_000_000
STEP_NS = 10_000_000


def write_bag(path, **writer_options):
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(schemas.full_definition(TYPE), TYPE))
    writer = BagWriter(path, **writer_options)
    reliable = [{'reliability': 'reliable', 'durability': 'volatile'}]
    channel = writer.add_topic('/clamp_load', TYPE, schemas.full_definition(TYPE),
                               'reliability: reliable', reliable)
    other = writer.add_topic('/other/clamp_load', TYPE, schemas.full_definition(TYPE))
    for k in range(COUNT):
        msg = store.types[TYPE](
            header=store.types['std_msgs/msg/Header'](
                stamp=store.types['builtin_interfaces/msg/Time'](sec=k, nanosec=0),
                frame_id=''),
            clamp_load=100.0 * k, pedal_position=0.5, engine_torque_commanded=False,
            engine_torque_demand=0.0, brake_torque=0.0, source_id='recorded')
        data = store.serialize_cdr(msg, TYPE)
        writer.write(channel, data, START_NS + k * STEP_NS)
        writer.write(other, data, START_NS + k * STEP_NS)
    writer.close()
    return path


@pytest.fixture(scope='module')
def node():
    rclpy.init()
    node = rclpy.create_node('player_test_listener')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def test_player_publishes_recorded_messages_and_clock(node, processes, tmp_path):
    bag = write_bag(tmp_path / 'bag')
    got, clocks, other = [], [], []
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(ClampLoad, '/clamp_load', got.append, qos)
    node.create_subscription(ClampLoad, '/other/clamp_load', other.append, qos)
    node.create_subscription(Clock, '/clock', clocks.append, qos)
    # the start offset skips the first 5 messages (50 ms of recorded time)
    player = processes.start('clutch_bag', 'player', '--ros-args', '-p', f'bag:={bag}',
                             '-p', 'rate:=0.5', '-p', 'clock:=true', '-p',
                             'start_offset_s:=0.05', '-p', 'topics_regex:=/clamp_load')
    deadline = time.monotonic() + 20.0
    while player.poll() is None and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    for _ in range(20):
        rclpy.spin_once(node, timeout_sec=0.05)
    assert player.returncode == 0, processes.output(player)
    assert other == []
    loads = [m.clamp_load for m in got]
    assert loads, processes.output(player)
    # discovery may cost the first few; what arrives is in order, unchanged, after the offset
    assert loads == [100.0 * k for k in range(COUNT - len(loads), COUNT)]
    assert all(m.source_id == 'recorded' for m in got)
    assert min(loads) >= 500.0
    stamps = [join_ns(c.clock.sec, c.clock.nanosec) for c in clocks]
    assert stamps and stamps == sorted(stamps) and stamps[-1] == START_NS + (COUNT - 1) * STEP_NS


def test_player_missing_bag_is_a_one_line_error(processes, tmp_path):
    player = processes.start('clutch_bag', 'player', '--ros-args', '-p',
                             f'bag:={tmp_path / "nope"}')
    assert player.wait(30) == 2
    output = processes.output(player)
    assert 'no such file or directory' in output and 'Traceback' not in output


@pytest.mark.parametrize('split', [False, True], ids=['one_file', 'split'])
def test_player_waits_for_subscribers_and_delivers_every_message(node, processes, tmp_path, split):
    """Publishers exist before the first message; with wait_for_subscribers_s none is lost;
    a bag split into files plays as one."""
    options = {'chunk_size_bytes': 1024, 'max_bag_size_bytes': 1024} if split else {}
    bag = write_bag(tmp_path / 'bag', **options)
    assert len(list(bag.glob('*.mcap'))) >= (5 if split else 1)
    got = []
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    subscription = node.create_subscription(ClampLoad, '/clamp_load', got.append, qos)
    player = processes.start('clutch_bag', 'player', '--ros-args', '-p', f'bag:={bag}',
                             '-p', 'topics_regex:=/clamp_load', '-p', 'wait_for_subscribers_s:=20.0')
    deadline = time.monotonic() + 30.0
    while player.poll() is None and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    for _ in range(20):
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_subscription(subscription)
    assert player.returncode == 0, processes.output(player)
    assert [m.clamp_load for m in got] == [100.0 * k for k in range(COUNT)], processes.output(player)


def test_player_help_prints_parameters_and_exits_0(processes):
    player = processes.start('clutch_bag', 'player', '--help')
    assert player.wait(30) == 0
    output = processes.output(player)
    assert 'wait_for_subscribers_s (default 0.0' in output and 'example: player' in output
