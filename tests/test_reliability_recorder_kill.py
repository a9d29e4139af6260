"""A recorder killed hard in the middle of a recording at suite rates (driveline_state,
clutch_contact and clamp_load at 1 kHz): `inspect recover` rebuilds the bag and what was
lost is bounded by the chunk in the recorder's memory — at most flush_period_s or the
time to fill chunk_size_bytes, whichever is less (recovery.py), plus delivery latency.

The bound is computed from the message sizes and checked against the measured loss, so
the test fails if the recorder loses more than one chunk's worth. A split bag (a file every
0.5 s) killed the same way: its closed files are complete and metadata.yaml describes them
(rosbags reads the directory as it is), and the open file is recovered chunk by chunk, with
the same bound.
"""
import os
import signal
import subprocess
import time

import pytest
import yaml
from clutch_msgs.msg import ClampLoad, ClutchContact, DrivelineState
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader

from clutch_bag.bag_reader import BagReader, split_order
from clutch_common.qos import SUITE_QOS

from harness import executable
from ros_bench import TestNode, set_stamp

pytestmark = pytest.mark.ros

CHUNK_SIZE_BYTES = 262144          # the recorder's default
FLUSH_PERIOD_S = 1.0               # the recorder's default
MCAP_MESSAGE_OVERHEAD_BYTES = 31   # opcode, length, channel id, sequence, log and publish time
DELIVERY_MARGIN_S = 0.1            # in flight between publish and the recorder's callback
PERIOD_S = 0.001
NAMES = ['engine', 'flywheel', 'clutch_disc', 'gearbox', 'differential', 'left_half_shaft',
         'left_wheel', 'right_half_shaft', 'right_wheel']
TYPES = {'/driveline_state': DrivelineState, '/clutch_contact': ClutchContact, '/clamp_load': ClampLoad}


def suite_messages(k):
    messages = {'/driveline_state': DrivelineState(inertia_names=NAMES, angle=[0.1 * k] * 9,
                                                   angular_velocity=[1.0] * 9, angular_acceleration=[0.0] * 9),
                '/clutch_contact': ClutchContact(friction_torque=float(k), lining='new'),
                '/clamp_load': ClampLoad(clamp_load=float(k), source_id='profile_player')}
    for msg in messages.values():
        set_stamp(msg.header.stamp, k * 1_000_000)
    return messages


def record_and_kill(processes, bag, *params):
    """Record the three topics at 1 kHz for 3.3 s, then SIGKILL the recorder; returns
    ({topic: messages published}, wall time of the kill [ns], rate [Hz])."""
    args = ['-p', f'output:={bag}', '-p', 'discovery_period_s:=0.1',
            '-p', 'include_regex:=/(driveline_state|clutch_contact|clamp_load)']
    for param in params:
        args += ['-p', param]
    recorder = processes.start('clutch_bag', 'recorder', '--ros-args', *args)
    bench = TestNode('recorder_kill_publisher')
    try:
        publishers = {t: bench.node.create_publisher(cls, t, SUITE_QOS) for t, cls in TYPES.items()}
        assert bench.spin_until(lambda: all(p.get_subscription_count() for p in publishers.values()), 20.0), \
            processes.output(recorder)
        published = dict.fromkeys(TYPES, 0)
        start = time.monotonic()
        k = 0
        while time.monotonic() - start < 3.3:           # not a multiple of the flush period
            for topic, msg in suite_messages(k).items():
                publishers[topic].publish(msg)
                published[topic] += 1
            k += 1
            time.sleep(max(0.0, start + k * PERIOD_S - time.monotonic()))
        kill_wall_ns = time.time_ns()
        os.killpg(recorder.pid, signal.SIGKILL)
        recorder.wait()
        rate_hz = k / (time.monotonic() - start)
    finally:
        bench.close()
    return published, kill_wall_ns, rate_hz


def recover_and_check_the_loss(bag, recovered, published, kill_wall_ns, rate_hz):
    """inspect recover BAG; what was lost is within one chunk (module doc). Returns the
    recovered bag's messages per topic."""
    result = subprocess.run([str(executable('clutch_bag', 'inspect')), 'recover', '--no-progress',
                             str(bag), '-o', str(recovered)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    counts = dict.fromkeys(TYPES, 0)
    last_log_ns = 0
    for message in BagReader(recovered, progress=False).messages():
        counts[message.channel.topic] += 1
        last_log_ns = max(last_log_ns, message.log_time_ns)

    bytes_per_period = sum(len(serialize_message(m)) + MCAP_MESSAGE_OVERHEAD_BYTES
                           for m in suite_messages(0).values())
    chunk_fill_s = CHUNK_SIZE_BYTES / (bytes_per_period * rate_hz)
    bound_s = min(FLUSH_PERIOD_S, chunk_fill_s) + DELIVERY_MARGIN_S
    lost_s = (kill_wall_ns - last_log_ns) / 1e9
    lost = {topic: published[topic] - counts[topic] for topic in TYPES}
    print(f'\nrecorder kill -9 at {rate_hz:.0f} Hz x 3 topics ({bytes_per_period} B/period): '
          f'lost {lost} = {lost_s:.3f} s; bound {bound_s:.3f} s '
          f'(chunk fills in {chunk_fill_s:.3f} s, flush_period_s {FLUSH_PERIOD_S})')
    assert all(counts.values()), counts                    # the flushed chunks are there
    assert 0.0 <= lost_s <= bound_s
    assert all(0 <= n <= rate_hz * bound_s for n in lost.values()), lost
    return counts


def test_recorder_killed_mid_write_loses_at_most_one_chunk(processes, tmp_path):
    bag = tmp_path / 'killed'
    published, kill_wall_ns, rate_hz = record_and_kill(processes, bag)
    recover_and_check_the_loss(bag, tmp_path / 'recovered', published, kill_wall_ns, rate_hz)


def test_a_split_bag_killed_keeps_its_closed_files_and_recovers_the_open_one(processes, tmp_path):
    bag = tmp_path / 'killed'
    published, kill_wall_ns, rate_hz = record_and_kill(processes, bag, 'max_bag_duration_s:=0.5')
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    closed = info['relative_file_paths']
    files = [p.name for p in sorted(bag.glob('*.mcap'), key=split_order)]
    # the open one (a kill between a file's close and the next one's opening leaves none)
    assert len(closed) >= 4 and files[:len(closed)] == closed and len(files) - len(closed) <= 1, \
        (closed, files)
    for entry in info['files']:                            # each closed file is complete
        with open(bag / entry['path'], 'rb') as f:
            statistics = make_reader(f).get_summary().statistics
        assert statistics.message_count == entry['message_count'] > 0
        assert statistics.message_start_time == entry['starting_time']['nanoseconds_since_epoch']
    with Reader(bag) as reader:                            # the directory as the kill left it
        assert sum(1 for _ in reader.messages()) == reader.message_count == info['message_count']
    counts = recover_and_check_the_loss(bag, tmp_path / 'recovered', published, kill_wall_ns, rate_hz)
    recovered = yaml.safe_load((tmp_path / 'recovered' / 'metadata.yaml').read_text())
    recovered = recovered['rosbag2_bagfile_information']
    assert [f['message_count'] for f in recovered['files'][:len(closed)]] == \
        [f['message_count'] for f in info['files']]       # file by file
    assert len(recovered['files']) in (len(closed), len(closed) + 1)
    assert sum(counts.values()) > info['message_count']    # the open file's flushed chunks
