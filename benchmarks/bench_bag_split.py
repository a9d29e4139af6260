"""Benchmark: what splitting a bag costs the recorder (clutch_bag.bag_writer.BagWriter, no ROS).

Writes --minutes of the 1 kHz suite's traffic (the CDR bytes of the offline simulation of
short_test, repeated with log times 1 ms apart: driveline_state, clutch_contact,
clutch_temperatures and clamp_load every period, /clock every coupling block) at the
recorder's chunk size, and prints:
- each split as the recorder's housekeeping sees it (the write() that closes a file: its last
  chunk, the rosbag2 metadata record, summary and footer, metadata.yaml, the next file opened):
  median and maximum, with a file every --max-bag-duration-s;
- closing one file of that length, with its chunk indexes kept serialized (McapFile) and with
  mcap's Writer keeping its own list of ChunkIndex objects;
- the writer's memory after the run (tracemalloc), unsplit and split: the chunk index grows in
  one file and is freed at each split.

    source scripts/env.sh && python benchmarks/bench_bag_split.py [--minutes 3]
"""
import argparse
import statistics
import tempfile
import time
import tracemalloc
from pathlib import Path

from bench_common import entry

from clutch_bag import qos_yaml, schemas
from clutch_bag.bag_writer import BagWriter
from clutch_bag.mcap_file import McapFile, TopicRecord
from clutch_bringup import coupled
from clutch_bringup import scenario as scn
from clutch_bringup.resimulate import SUITE_QOS
from clutch_bringup.suite_messages import SUITE_TOPICS, expected_bytes
from clutch_common import cdr

PERIOD_NS = 1_000_000
START_NS = 1_700_000_000_000_000_000


def suite_periods():
    """[(topic, CDR bytes) of one period] for every period of short_test (0.4 s)."""
    s = scn.load_scenario('short_test')
    result = coupled.simulate(scn.clamp_loads(s), **scn.simulate_arguments(s))
    by_topic = expected_bytes(result)
    block = result.coupling_periods
    periods = []
    for k in range(len(result.stamp_ns)):
        period = [('/clamp_load', cdr.write_clamp_load(k * PERIOD_NS, 1000.0, 0.5, 'profile_player'))]
        period += [(topic, by_topic[topic][k])
                   for topic in ('/driveline_state', '/clutch_contact', '/clutch_temperatures')]
        if k % block == 0:
            period.append(('/clock', by_topic['/clock'][k // block]))
        periods.append(period)
    return periods


def write(writer, periods, minutes, split_times_s=None):
    """The suite's traffic for minutes into writer (its topics with the suite's QoS, as the
    recorder registers them); the duration of each write() that split."""
    qos_text = qos_yaml.dump_profiles([SUITE_QOS])
    channels = {topic: writer.add_topic(topic, type_name, schemas.full_definition(type_name),
                                        qos_text, [SUITE_QOS], schemas.installed_type_hash(type_name))
                for topic, type_name in SUITE_TOPICS.items()}
    for k in range(round(minutes * 60_000)):
        log_ns = START_NS + k * PERIOD_NS
        for topic, data in periods[k % len(periods)]:
            files = writer.file_count
            start = time.perf_counter()
            writer.write(channels[topic], data, log_ns)
            if split_times_s is not None and writer.file_count != files:
                split_times_s.append(time.perf_counter() - start)


def close_cost_s(path, periods, seconds, chunk_size_bytes, own_list):
    """Seconds McapFile.close() takes after `seconds` of traffic (own_list: mcap's Writer
    keeps its ChunkIndex objects, as without McapFile's serialized list)."""
    mcap = McapFile(path, chunk_size_bytes=chunk_size_bytes, compression='none')
    if own_list:
        mcap._writer._Writer__chunk_indices = []
    channels = {topic: mcap.add_channel(TopicRecord(topic, type_name, schemas.full_definition(type_name)))
                for topic, type_name in SUITE_TOPICS.items()}
    for k in range(round(seconds * 1000)):
        for topic, data in periods[k % len(periods)]:
            mcap.write(channels[topic], data, START_NS + k * PERIOD_NS, START_NS + k * PERIOD_NS, k)
    mcap.flush()
    start = time.perf_counter()
    mcap.close('', 'jazzy')
    return time.perf_counter() - start, mcap.chunk_indexes.count


def memory_kib(directory, periods, minutes, chunk_size_bytes, **limits):
    """The writer's memory [KiB] after minutes of traffic (tracemalloc: what it still holds)."""
    tracemalloc.start()
    writer = BagWriter(directory, chunk_size_bytes=chunk_size_bytes, **limits)
    write(writer, periods, minutes)
    held = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    writer.close()
    return held / 1024


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--minutes', type=float, default=3.0, help='traffic written [min]')
    parser.add_argument('--max-bag-duration-s', type=float, default=60.0)
    parser.add_argument('--chunk-size-bytes', type=int, default=16384, help="the recorder's default")
    args = parser.parse_args()
    periods = suite_periods()
    with tempfile.TemporaryDirectory(prefix='bench_bag_split_') as tmp:
        tmp = Path(tmp)
        split_times_s = []
        writer = BagWriter(tmp / 'split', chunk_size_bytes=args.chunk_size_bytes,
                           max_bag_duration_s=args.max_bag_duration_s)
        start = time.perf_counter()
        write(writer, periods, args.minutes, split_times_s)
        wall = time.perf_counter() - start
        writer.close()
        sizes = [(tmp / 'split' / f['path']).stat().st_size for f in writer.files]
        print(f'{args.minutes:g} min of the 1 kHz suite ({writer.message_count} messages, '
              f'{writer.message_count / wall:.0f} msg/s), a file every {args.max_bag_duration_s:g} s, '
              f'{args.chunk_size_bytes} B chunks: {writer.file_count} files of '
              f'{statistics.median(sizes) / 1e6:.1f} MB')
        if split_times_s:
            print(f'split (the write() that closes a file and opens the next): median '
                  f'{1e3 * statistics.median(split_times_s):.2f} ms, max {1e3 * max(split_times_s):.2f} ms '
                  f'over {len(split_times_s)} splits')
        for own_list in (False, True):
            cost_s, chunks = close_cost_s(tmp / f'close_{own_list}.mcap', periods,
                                          args.max_bag_duration_s, args.chunk_size_bytes, own_list)
            how = "mcap's Writer keeping its ChunkIndex objects" if own_list else 'chunk indexes serialized'
            print(f'closing a {args.max_bag_duration_s:g} s file ({chunks if not own_list else "as many"} '
                  f'chunks), {how}: {1e3 * cost_s:.2f} ms')
        unsplit = memory_kib(tmp / 'mem_unsplit', periods, args.minutes, args.chunk_size_bytes)
        split = memory_kib(tmp / 'mem_split', periods, args.minutes, args.chunk_size_bytes,
                           max_bag_duration_s=args.max_bag_duration_s)
        print(f'writer memory after {args.minutes:g} min: unsplit {unsplit:.0f} KiB '
              f'({1024 * unsplit / args.minutes / 60:.0f} B/s of recording), split {split:.0f} KiB')


if __name__ == '__main__':
    entry(main)
