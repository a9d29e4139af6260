"""Write a rosbag2 (Jazzy, metadata version 9) bag with MCAP storage, from raw CDR bytes.

The layout is what ``ros2 bag record -s mcap`` writes::

    <bag_dir>/metadata.yaml         version 9, storage_identifier mcap, ros_distro jazzy
    <bag_dir>/<bag_name>_0.mcap     profile ros2; one ros2msg schema per type (full
    <bag_dir>/<bag_name>_1.mcap     dependency text, see schemas.py), cdr channels with
    ...                             metadata offered_qos_profiles and topic_type_hash,
                                    and a ``rosbag2`` metadata record (serialized_metadata)

A bag is split into several files, as ``ros2 bag record --max-bag-duration / --max-bag-size``
splits it, when ``max_bag_duration_s`` or ``max_bag_size_bytes`` is set (0 = off): before a
message is written, the open file is closed if the message's log time is more than
max_bag_duration_s after the file's first one, or if the file has reached max_bag_size_bytes
on disk (it ends up larger by at most one chunk and its summary). Each file holds every topic's
schema and channel and is finalized when it closes (mcap_file.py), and metadata.yaml is
rewritten then (atomically: a temporary file renamed), listing the closed files; so a process
killed hard leaves complete closed files, a metadata.yaml that describes exactly them, and the
open file, which ``inspect recover`` rebuilds chunk by chunk (recovery.py). Memory is bounded
by one chunk and the open file's chunk index (about 140 bytes per chunk); a closed file's
index is freed. A split costs about 3-4 ms, mostly the metadata YAML (benchmarks/
bench_bag_split.py). Channel ids are the same in every file. No rclpy here.
"""
import math
import os
import textwrap
from pathlib import Path

import yaml

from clutch_bag.mcap_file import COMPRESSIONS, BagWriteError, McapFile, TopicRecord
from clutch_common.stamps import NS_PER_S

ROS_DISTRO = 'jazzy'
METADATA_VERSION = 9
#: libyaml's emitter when PyYAML has it (5x faster: a split writes the metadata twice)
_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)


def mcap_file_name(bag_dir, index):
    """rosbag2's name of the bag's file number index: ``<bag_name>_<index>.mcap``."""
    return f'{Path(bag_dir).name}_{index}.mcap'


def bag_metadata(topics, files, compression=''):
    """The ``rosbag2_bagfile_information`` dictionary (metadata version 9).

    topics : iterable of TopicRecord (message counts of the whole bag);
    files : the ``files`` entries of the bag's files, in order (McapFile.entry).
    """
    topics = list(topics)
    spans = [(f['starting_time']['nanoseconds_since_epoch'], f['duration']['nanoseconds'])
             for f in files if f['message_count']]
    start_ns = min((start for start, _ in spans), default=0)
    end_ns = max((start + duration for start, duration in spans), default=0)
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': end_ns - start_ns},
        'starting_time': {'nanoseconds_since_epoch': start_ns},
        'message_count': sum(t.message_count for t in topics),
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.type_name,
                                'serialization_format': 'cdr',
                                'offered_qos_profiles': list(t.offered_qos_profiles),
                                'type_description_hash': t.type_hash},
             'message_count': t.message_count}
            for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f['path'] for f in files],
        'files': list(files),
        'custom_data': {'mcap_chunk_compression': compression} if compression else None,
        'ros_distro': ROS_DISTRO,
    }


def dump_yaml(data):
    return yaml.dump(data, Dumper=_DUMPER, default_flow_style=False, sort_keys=False)


def write_metadata_yaml(bag_dir, info_text):
    """Write ``metadata.yaml`` atomically (temporary file, then rename); info_text is the
    YAML of the rosbag2_bagfile_information dictionary (dump_yaml)."""
    path = Path(bag_dir) / 'metadata.yaml'
    tmp = path.with_suffix('.yaml.tmp')
    tmp.write_text('rosbag2_bagfile_information:\n' + textwrap.indent(info_text, '  '),
                   encoding='utf-8')
    os.replace(tmp, path)


def split_limits_problem(chunk_size_bytes, max_bag_duration_s, max_bag_size_bytes):
    """Why the split limits cannot be used ('' when they can); one line."""
    if not 0 <= max_bag_duration_s < math.inf:
        return (f'max_bag_duration_s must be a duration >= 0 [s] (0 = no split by duration), '
                f'got {max_bag_duration_s!r}')
    if max_bag_size_bytes < 0:
        return (f'max_bag_size_bytes must be >= 0 (0 = no split by size), '
                f'got {max_bag_size_bytes!r}')
    if 0 < max_bag_size_bytes < chunk_size_bytes:
        return (f'max_bag_size_bytes ({max_bag_size_bytes}) is below chunk_size_bytes '
                f'({chunk_size_bytes}): a file holds at least one chunk; give '
                f'{chunk_size_bytes} or more, or 0 (no split by size)')
    return ''


class BagWriter:
    """A rosbag2 MCAP bag being written, split or not (module doc). Not thread safe: call
    from one thread.

    bag_dir : directory to create (must not exist yet);
    chunk_size_bytes : uncompressed chunk size that triggers a write to disk;
    compression : 'none', 'zstd' or 'lz4' (per chunk);
    max_bag_duration_s [s], max_bag_size_bytes : split limits per file, 0 = none.
    """

    def __init__(self, bag_dir, *, chunk_size_bytes=256 * 1024, compression='none',
                 max_bag_duration_s=0.0, max_bag_size_bytes=0):
        if compression not in COMPRESSIONS:
            raise ValueError(f'compression must be one of {sorted(COMPRESSIONS)}, '
                             f'not {compression!r}')
        problem = split_limits_problem(chunk_size_bytes, max_bag_duration_s, max_bag_size_bytes)
        if problem:
            raise ValueError(problem)
        self.bag_dir = Path(bag_dir)
        self._compression = compression
        self._chunk_size_bytes = chunk_size_bytes
        self._max_duration_ns = round(max_bag_duration_s * NS_PER_S)
        self._max_size_bytes = max_bag_size_bytes
        try:
            self.bag_dir.mkdir(parents=True, exist_ok=False)
        except FileExistsError as error:
            raise BagWriteError(f'{self.bag_dir} already exists; choose another output '
                                'path') from error
        except OSError as error:
            raise BagWriteError(f'cannot create bag {self.bag_dir}: {error.strerror}') from error
        self._topics = {}           # channel id (the same in every file) -> TopicRecord
        self.files = []             # metadata.yaml's `files` entries of the closed files
        self._file = self._open_file()
        self.closed = False

    @property
    def topics(self):
        return list(self._topics.values())

    @property
    def message_count(self):
        """Messages written, in all files."""
        return sum(t.message_count for t in self._topics.values())

    @property
    def file_count(self):
        """Files of the bag so far (closed and open)."""
        return len(self.files) + (0 if self.closed else 1)

    def _open_file(self):
        """The next file, with every topic registered (in channel id order: same ids)."""
        mcap = McapFile(self.bag_dir / mcap_file_name(self.bag_dir, len(self.files)),
                        chunk_size_bytes=self._chunk_size_bytes, compression=self._compression)
        for topic in self._topics.values():
            mcap.add_channel(topic)
        return mcap

    def add_topic(self, name, type_name, definition, offered_qos_yaml='',
                  offered_qos_profiles=(), type_hash=''):
        """Register a topic; returns its channel id for :meth:`write`.

        definition : ros2msg schema text (schemas.full_definition);
        offered_qos_yaml : the channel's offered_qos_profiles string (qos_yaml.dump_profiles).
        """
        topic = TopicRecord(name, type_name, definition, offered_qos_yaml,
                            list(offered_qos_profiles), type_hash)
        channel_id = self._file.add_channel(topic)
        self._topics[channel_id] = topic
        return channel_id

    def write(self, channel_id, data, log_time_ns, publish_time_ns=None):
        """Append one message: the raw CDR bytes as received, times in ns since epoch. The
        open file is closed first when the message would take it past a split limit."""
        if self._split_due(log_time_ns):
            self.split()
        self._file.write_many(((channel_id, data, log_time_ns),), self._topics,
                              publish_time_ns=publish_time_ns)

    def write_many(self, messages):
        """Append messages [(channel id, CDR bytes, log time [ns]), ...] in order, each
        published at its log time: the same bag as write() one by one, splitting where it
        would, in one call for the block."""
        limited = self._max_size_bytes or self._max_duration_ns
        start, count = 0, len(messages)
        while start < count:
            if limited and self._split_due(messages[start][2]):
                self.split()
            block = messages if not start else messages[start:]
            start += self._file.write_many(block, self._topics,
                                           self._split_due if limited else None)

    def _split_due(self, log_time_ns):
        mcap = self._file
        return bool(mcap.message_count) and (
            (self._max_size_bytes and mcap.size_bytes >= self._max_size_bytes)
            or (self._max_duration_ns and log_time_ns - mcap.start_ns > self._max_duration_ns))

    def split(self):
        """Close the open file (finalized, listed in metadata.yaml) and go on in the next
        one; nothing to do while the open file holds no message."""
        if self._file.message_count:
            self._close_file()
            self._file = self._open_file()

    def flush(self):
        """Write the chunk in progress to disk (bounds the loss of a hard kill)."""
        self._file.flush()

    def _close_file(self):
        """Finalize the open file with the bag's metadata so far and rewrite metadata.yaml:
        the one way a file closes, at a split and at the end."""
        entry = self._file.entry()
        info_text = dump_yaml(bag_metadata(self._topics.values(), [*self.files, entry],
                                           '' if self._compression == 'none' else self._compression))
        self._file.close(info_text, ROS_DISTRO)
        self.files.append(entry)
        write_metadata_yaml(self.bag_dir, info_text)

    def close(self):
        """Finalize the open file and metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        self._close_file()
