"""Write a rosbag2 (Jazzy, metadata version 9) bag with MCAP storage, from raw CDR bytes.

The layout is what ``ros2 bag record -s mcap`` writes::

    <bag_dir>/metadata.yaml         version 9, storage_identifier mcap, ros_distro jazzy
    <bag_dir>/<bag_name>_0.mcap     profile ros2; one ros2msg schema per type (full
                                    dependency text, see schemas.py), cdr channels with
                                    metadata offered_qos_profiles and topic_type_hash,
                                    and a ``rosbag2`` metadata record (serialized_metadata)

Messages go into chunks of ``chunk_size_bytes`` (optionally zstd/lz4 compressed); a
chunk is written to the file when it is full or when :meth:`BagWriter.flush` is called,
so a process killed hard loses at most the chunk in memory (see recovery.py). Memory is
bounded by one chunk plus one index entry per chunk. No rclpy here.
"""
import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.writer import CompressionType, Writer

ROS_DISTRO = 'jazzy'
METADATA_VERSION = 9
LIBRARY = 'clutch_bag (mcap python writer)'
COMPRESSIONS = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD,
                'lz4': CompressionType.LZ4}


class BagWriteError(OSError):
    """The bag cannot be created or written."""


@dataclass
class TopicRecord:
    """One recorded topic: what metadata.yaml lists under topics_with_message_count."""

    name: str
    type_name: str
    offered_qos_profiles: list = field(default_factory=list)   # rosbag2 v9 dicts
    type_hash: str = ''
    message_count: int = 0


def mcap_file_name(bag_dir):
    return f'{Path(bag_dir).name}_0.mcap'


def bag_metadata(topics, file_name, start_ns, end_ns, compression=''):
    """The ``rosbag2_bagfile_information`` dictionary (metadata version 9).

    topics : iterable of TopicRecord; start_ns, end_ns : first / last log time [ns].
    """
    topics = list(topics)
    count = sum(t.message_count for t in topics)
    start_ns = start_ns if count else 0
    duration_ns = max(0, end_ns - start_ns) if count else 0
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration_ns},
        'starting_time': {'nanoseconds_since_epoch': start_ns},
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.type_name,
                                'serialization_format': 'cdr',
                                'offered_qos_profiles': list(t.offered_qos_profiles),
                                'type_description_hash': t.type_hash},
             'message_count': t.message_count}
            for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name,
                   'starting_time': {'nanoseconds_since_epoch': start_ns},
                   'duration': {'nanoseconds': duration_ns},
                   'message_count': count}],
        'custom_data': {'mcap_chunk_compression': compression} if compression else None,
        'ros_distro': ROS_DISTRO,
    }


def dump_yaml(data):
    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False)


def write_metadata_yaml(bag_dir, info):
    """Write ``metadata.yaml`` atomically (temporary file, then rename)."""
    path = Path(bag_dir) / 'metadata.yaml'
    tmp = path.with_suffix('.yaml.tmp')
    tmp.write_text(dump_yaml({'rosbag2_bagfile_information': info}), encoding='utf-8')
    os.replace(tmp, path)


class BagWriter:
    """A rosbag2 MCAP bag being written. Not thread safe: call from one thread.

    bag_dir : directory to create (must not exist yet);
    chunk_size_bytes : uncompressed chunk size that triggers a write to disk;
    compression : 'none', 'zstd' or 'lz4' (per chunk).
    """

    def __init__(self, bag_dir, *, chunk_size_bytes=256 * 1024, compression='none'):
        if compression not in COMPRESSIONS:
            raise ValueError(f'compression must be one of {sorted(COMPRESSIONS)}, '
                             f'not {compression!r}')
        self.bag_dir = Path(bag_dir)
        self.file_name = mcap_file_name(self.bag_dir)
        self.compression = '' if compression == 'none' else compression
        try:
            self.bag_dir.mkdir(parents=True, exist_ok=False)
            # buffered (the mcap writer would wrap a raw file in a buffer anyway); flush()
            # pushes the buffer to the OS, so a hard kill loses nothing flushed
            self._file = open(self.bag_dir / self.file_name, 'wb')
        except FileExistsError as error:
            raise BagWriteError(f'{self.bag_dir} already exists; choose another output '
                                'path') from error
        except OSError as error:
            raise BagWriteError(f'cannot create bag {self.bag_dir}: {error}') from error
        self._writer = Writer(self._file, chunk_size=chunk_size_bytes,
                              compression=COMPRESSIONS[compression])
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas = {}        # type name -> schema id
        self._channels = {}       # channel id -> TopicRecord
        self.start_ns = None
        self.end_ns = 0
        self.closed = False

    @property
    def topics(self):
        return list(self._channels.values())

    @property
    def message_count(self):
        return sum(t.message_count for t in self._channels.values())

    def add_topic(self, name, type_name, definition, offered_qos_yaml='',
                  offered_qos_profiles=(), type_hash=''):
        """Register a topic; returns its channel id for :meth:`write`.

        definition : ros2msg schema text (schemas.full_definition);
        offered_qos_yaml : the channel's offered_qos_profiles string (qos_ros.dump_profiles).
        """
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=type_name, encoding='ros2msg', data=definition.encode('utf-8'))
            self._schemas[type_name] = schema_id
        channel_id = self._writer.register_channel(
            topic=name, message_encoding='cdr', schema_id=schema_id,
            metadata={'offered_qos_profiles': offered_qos_yaml, 'topic_type_hash': type_hash})
        self._channels[channel_id] = TopicRecord(
            name, type_name, list(offered_qos_profiles), type_hash)
        return channel_id

    def write(self, channel_id, data, log_time_ns, publish_time_ns=None):
        """Append one message: the raw CDR bytes as received, times in ns since epoch."""
        record = self._channels[channel_id]
        self._writer.add_message(
            channel_id=channel_id, log_time=log_time_ns, data=bytes(data),
            publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
            sequence=record.message_count)
        record.message_count += 1
        if self.start_ns is None:
            self.start_ns = log_time_ns
        self.start_ns = min(self.start_ns, log_time_ns)
        self.end_ns = max(self.end_ns, log_time_ns)

    def flush(self):
        """Write the chunk in progress to disk (bounds the loss of a hard kill)."""
        self._writer.flush()

    def info(self):
        return bag_metadata(self.topics, self.file_name, self.start_ns or 0, self.end_ns,
                            self.compression)

    def close(self):
        """Finalize: rosbag2 metadata record, MCAP summary and footer, metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        info = self.info()
        self._writer.flush()
        self._writer.add_metadata('rosbag2', {'serialized_metadata': dump_yaml(info),
                                              'ROS_DISTRO': ROS_DISTRO})
        self._writer.finish()
        self._file.close()
        write_metadata_yaml(self.bag_dir, info)
