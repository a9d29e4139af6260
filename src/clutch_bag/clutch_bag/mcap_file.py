"""One MCAP file of a rosbag2 bag being written (profile ros2): what bag_writer.BagWriter
writes its messages into, one file after the other when a bag is split.

A file opens alone: the bag's schemas and channels are registered in it when it opens, and
:meth:`McapFile.close` writes the ``rosbag2`` metadata record, the summary (schemas,
channels, statistics, chunk indexes, metadata index) and the footer. Messages go into
chunks of ``chunk_size_bytes`` (optionally zstd/lz4 compressed); a full chunk, or
:meth:`McapFile.flush`, writes the chunk to disk, so a hard kill loses at most the chunk in
memory.

Closing is cheap and the index small: mcap's Writer keeps one ChunkIndex object per chunk
(about 650 bytes) and serializes them all in finish(), about 12 µs each (35 ms for the 3000
chunks of a minute of the 1 kHz suite at 16 KiB chunks; benchmarks/bench_bag_split.py).
Here each is serialized when its chunk is written (SerializedChunkIndexes, about 140 bytes
kept per chunk) and finish() writes them as one block: the same bytes, 1.6 ms. This hands
the Writer the list it appends its chunk indexes to (its private ``_Writer__chunk_indices``,
mcap 1.x, pinned); should mcap rename it, the Writer would keep its own list, write the same
files and only close them more slowly (test_bag_writer checks that the list is the one used).
No rclpy here.
"""
from dataclasses import dataclass, field

from mcap.data_stream import RecordBuilder
from mcap.writer import CompressionType, Writer

LIBRARY = 'clutch_bag (mcap python writer)'
COMPRESSIONS = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD,
                'lz4': CompressionType.LZ4}


class BagWriteError(OSError):
    """The bag cannot be created or written."""


@dataclass
class TopicRecord:
    """One recorded topic: what a file registers as its channel and what metadata.yaml lists
    under topics_with_message_count (message_count: in the whole bag)."""

    name: str
    type_name: str
    definition: str = ''                  # ros2msg schema text (schemas.full_definition)
    offered_qos_yaml: str = ''            # the channel's offered_qos_profiles string
    offered_qos_profiles: list = field(default_factory=list)   # rosbag2 v9 dicts
    type_hash: str = ''
    message_count: int = 0


class SerializedChunkIndexes:
    """The chunk index records of one MCAP file, serialized as each chunk is written: the
    list mcap's Writer appends a ChunkIndex to per chunk and iterates over in finish()
    (module doc)."""

    def __init__(self):
        self.data = bytearray()
        self.count = 0

    def append(self, index):
        builder = RecordBuilder()
        index.write(builder)
        self.data += builder.end()
        self.count += 1

    def __iter__(self):
        yield self                      # finish() writes the one block

    def write(self, builder):
        builder.write(self.data)


class McapFile:
    """One MCAP file being written (module doc). Not thread safe.

    path : pathlib.Path of the file to create (must not exist); compression : a key of
    COMPRESSIONS.
    Counts for the bag's metadata: message_count, start_ns / end_ns (log times [ns]).
    """

    def __init__(self, path, *, chunk_size_bytes, compression):
        self.path = path
        try:
            # buffered (the mcap writer would wrap a raw file in a buffer anyway); flush()
            # pushes the buffer to the OS, so a hard kill loses nothing flushed
            self._stream = open(path, 'xb')
        except OSError as error:
            raise BagWriteError(f'cannot create {path}: {error.strerror}') from error
        self._writer = Writer(self._stream, chunk_size=chunk_size_bytes,
                              compression=COMPRESSIONS[compression])
        self.chunk_indexes = SerializedChunkIndexes()
        self._writer._Writer__chunk_indices = self.chunk_indexes
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas = {}          # type name -> schema id in this file
        self.message_count = 0
        self.start_ns = None
        self.end_ns = 0

    @property
    def size_bytes(self):
        """Bytes written so far (the chunk in memory not included)."""
        return self._stream.tell()

    def add_channel(self, topic):
        """Register a TopicRecord (and its type's schema, once); returns the channel id."""
        schema_id = self._schemas.get(topic.type_name)
        if schema_id is None:
            schema_id = self._schemas[topic.type_name] = self._writer.register_schema(
                name=topic.type_name, encoding='ros2msg', data=topic.definition.encode('utf-8'))
        return self._writer.register_channel(
            topic=topic.name, message_encoding='cdr', schema_id=schema_id,
            metadata={'offered_qos_profiles': topic.offered_qos_yaml,
                      'topic_type_hash': topic.type_hash})

    def write(self, channel_id, data, log_time_ns, publish_time_ns, sequence):
        self._writer.add_message(channel_id=channel_id, log_time=log_time_ns, data=bytes(data),
                                 publish_time=publish_time_ns, sequence=sequence)
        self.message_count += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = max(self.end_ns, log_time_ns)

    def flush(self):
        """Write the chunk in progress to disk (bounds the loss of a hard kill)."""
        self._writer.flush()

    def entry(self):
        """The file's entry in metadata.yaml's ``files`` (its path relative to the bag)."""
        start_ns = self.start_ns if self.message_count else 0
        return {'path': self.path.name,
                'starting_time': {'nanoseconds_since_epoch': start_ns},
                'duration': {'nanoseconds': self.end_ns - start_ns if self.message_count else 0},
                'message_count': self.message_count}

    def close(self, serialized_metadata, ros_distro):
        """Finalize: the ``rosbag2`` metadata record, the summary and the footer; the file
        is closed (its index freed with this object)."""
        self._writer.flush()
        self._writer.add_metadata('rosbag2', {'serialized_metadata': serialized_metadata,
                                              'ROS_DISTRO': ros_distro})
        self._writer.finish()
        self._stream.close()
