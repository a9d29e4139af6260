"""One MCAP file of a rosbag2 bag being written (profile ros2): what bag_writer.BagWriter
writes its messages into, one file after the other when a bag is split.

A file opens alone: the bag's schemas and channels are registered in it when it opens, and
:meth:`McapFile.close` writes the ``rosbag2`` metadata record, the summary (schemas,
channels, statistics, chunk indexes, metadata index, summary offsets) and the footer.
Messages go into chunks of ``chunk_size_bytes`` (optionally zstd/lz4 compressed); a full
chunk, or :meth:`McapFile.flush`, writes the chunk and its message indexes to disk, so a
hard kill loses at most the chunk in memory.

The records are mcap's (mcap.records, serialized by the library), in the order and with the
bytes its Writer writes (tested: the same file, byte for byte), with two things done here
instead: a Message record is packed into the chunk with one struct call and its index entry
kept as two integers (the Writer builds a Message object and writes it field by field:
about 8 us a message, a fifth of the realtime suite's CPU per period went to recording four
of them; here about 1.5 us), and a chunk index is serialized when its chunk is written
(about 140 bytes kept per chunk instead of a ChunkIndex object of about 650, and a
shift-long file closes in milliseconds). No rclpy here.
"""
import struct
import zlib
from dataclasses import dataclass, field

import lz4.frame
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Metadata,
                          MetadataIndex, Schema, Statistics, SummaryOffset)

LIBRARY = 'clutch_bag (mcap python writer)'
MAGIC = b'\x89MCAP0\r\n'
COMPRESSORS = {'none': None, 'zstd': zstandard.compress, 'lz4': lz4.frame.compress}
COMPRESSIONS = tuple(COMPRESSORS)
#: a Message record's head: opcode, record length, channel id, sequence, log and publish time
_MESSAGE = struct.Struct('<BQHIQQ')
_MESSAGE_FIELDS_BYTES = _MESSAGE.size - 9          # what the record length counts before data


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


def record_bytes(record):
    """The bytes of one mcap record (opcode, length, fields)."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


def message_index_bytes(channel_id, entries):
    """A MessageIndex record of entries [log time, offset, log time, offset, ...]."""
    return struct.pack(f'<BQHI{len(entries)}Q', Opcode.MESSAGE_INDEX, 6 + 8 * len(entries),
                       channel_id, 8 * len(entries), *entries)


class _Sequence:
    """The sequence number of one message written alone (McapFile.write)."""

    __slots__ = ('message_count',)

    def __init__(self, sequence):
        self.message_count = sequence


class McapFile:
    """One MCAP file being written (module doc). Not thread safe.

    path : pathlib.Path of the file to create (must not exist); compression : one of
    COMPRESSIONS.
    Counts for the bag's metadata: message_count, start_ns / end_ns (log times [ns]).
    """

    def __init__(self, path, *, chunk_size_bytes, compression):
        self.path = path
        self._chunk_size = chunk_size_bytes
        self._compression = '' if compression == 'none' else compression
        self._compress = COMPRESSORS[compression]
        try:
            # buffered; flush() pushes the buffer to the OS, so a hard kill loses nothing flushed
            self._stream = open(path, 'xb')
        except OSError as error:
            raise BagWriteError(f'cannot create {path}: {error.strerror}') from error
        self._schemas = {}          # type name -> Schema
        self._channels = []         # Channel records, in id order
        self._channel_counts = {}   # channel id -> messages (from its first message on)
        self._chunk = bytearray()   # the chunk being built: its records
        self._chunk_entries = {}    # channel id -> [log time, offset in the chunk, ...]
        self._chunk_start_ns = self._chunk_end_ns = 0
        self._chunk_messages = 0
        self._chunk_count = 0
        self._chunk_indexes = bytearray()   # ChunkIndex records of the chunks written
        self._metadata_indexes = []
        self.message_count = 0
        self.start_ns = None
        self.end_ns = 0
        self._stream.write(MAGIC + record_bytes(Header(profile='ros2', library=LIBRARY)))

    @property
    def size_bytes(self):
        """Bytes written so far (the chunk in memory not included)."""
        return self._stream.tell()

    def add_channel(self, topic):
        """Register a TopicRecord (and its type's schema, once); returns the channel id."""
        schema = self._schemas.get(topic.type_name)
        if schema is None:
            schema = self._schemas[topic.type_name] = Schema(
                id=len(self._schemas) + 1, name=topic.type_name, encoding='ros2msg',
                data=topic.definition.encode('utf-8'))
            self._chunk += record_bytes(schema)
        channel = Channel(id=len(self._channels) + 1, topic=topic.name, message_encoding='cdr',
                          schema_id=schema.id,
                          metadata={'offered_qos_profiles': topic.offered_qos_yaml,
                                    'topic_type_hash': topic.type_hash})
        self._channels.append(channel)
        self._chunk += record_bytes(channel)
        if len(self._chunk) > self._chunk_size:
            self._write_chunk()
        return channel.id

    def write(self, channel_id, data, log_time_ns, publish_time_ns, sequence):
        """One message, its publish time and sequence number given."""
        self.write_many(((channel_id, data, log_time_ns),), {channel_id: _Sequence(sequence)},
                        publish_time_ns=publish_time_ns)

    def write_many(self, messages, topics, stop=None, publish_time_ns=None):
        """Write messages [(channel id, CDR bytes, log time [ns]), ...] in order, each
        published at its log time (or at publish_time_ns) and numbered by its topic's
        message_count (topics: channel id -> TopicRecord, counted here); stops before
        the first message after the first for which stop(log time) is true. Returns how
        many were written. One call for a block of messages: the recorder writes what a
        few periods brought with one call instead of three per message."""
        chunk, entries_of, counts = self._chunk, self._chunk_entries, self._channel_counts
        pack, opcode, chunk_size = _MESSAGE.pack, Opcode.MESSAGE, self._chunk_size
        written = 0
        for channel_id, data, log_time_ns in messages:
            if written and stop is not None and stop(log_time_ns):
                break
            topic = topics[channel_id]
            entries = entries_of.get(channel_id)
            if entries is None:
                entries = entries_of[channel_id] = []
            entries += (log_time_ns, len(chunk))
            chunk += pack(opcode, _MESSAGE_FIELDS_BYTES + len(data), channel_id, topic.message_count,
                          log_time_ns, log_time_ns if publish_time_ns is None else publish_time_ns)
            chunk += data
            topic.message_count += 1
            if not self._chunk_messages or log_time_ns < self._chunk_start_ns:
                self._chunk_start_ns = log_time_ns
            if log_time_ns > self._chunk_end_ns:
                self._chunk_end_ns = log_time_ns
            self._chunk_messages += 1
            counts[channel_id] = counts.get(channel_id, 0) + 1
            self.message_count += 1
            if self.start_ns is None or log_time_ns < self.start_ns:
                self.start_ns = log_time_ns
            if log_time_ns > self.end_ns:
                self.end_ns = log_time_ns
            written += 1
            if len(chunk) > chunk_size:
                self._write_chunk()
                chunk, entries_of = self._chunk, self._chunk_entries
        return written

    def _write_chunk(self):
        """The chunk in memory, then its message indexes, to the file (nothing without a
        message: the schemas and channels it holds are in the summary anyway)."""
        if not self._chunk_messages:
            return
        data = bytes(self._chunk)
        compressed = data if self._compress is None else self._compress(data)
        chunk = record_bytes(Chunk(
            message_start_time=self._chunk_start_ns, message_end_time=self._chunk_end_ns,
            uncompressed_size=len(data), uncompressed_crc=zlib.crc32(data),
            compression=self._compression, data=compressed))
        stream = self._stream
        chunk_start = stream.tell()
        stream.write(chunk)
        index_start, offsets, length = stream.tell(), {}, 0
        for channel_id, entries in self._chunk_entries.items():
            offsets[channel_id] = index_start + length
            index = message_index_bytes(channel_id, entries)
            stream.write(index)
            length += len(index)
        self._chunk_indexes += record_bytes(ChunkIndex(
            message_start_time=self._chunk_start_ns, message_end_time=self._chunk_end_ns,
            chunk_start_offset=chunk_start, chunk_length=len(chunk),
            message_index_offsets=offsets, message_index_length=length,
            compression=self._compression, compressed_size=len(compressed),
            uncompressed_size=len(data)))
        self._chunk_count += 1
        self._chunk = bytearray()
        self._chunk_entries = {}
        self._chunk_start_ns = self._chunk_end_ns = 0
        self._chunk_messages = 0

    def flush(self):
        """Write the chunk in progress to disk (bounds the loss of a hard kill)."""
        self._write_chunk()
        self._stream.flush()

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
        self._write_chunk()
        self._add_metadata('rosbag2', {'serialized_metadata': serialized_metadata,
                                       'ROS_DISTRO': ros_distro})
        stream = self._stream
        stream.write(record_bytes(DataEnd(data_section_crc=0)))
        summary_start = stream.tell()
        summary, offsets = bytearray(), []

        def group(opcode, records):
            start = len(summary)
            for record in records:
                summary.extend(record if isinstance(record, (bytes, bytearray)) else record_bytes(record))
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                         group_length=len(summary) - start))
        group(Opcode.SCHEMA, self._schemas.values())
        group(Opcode.CHANNEL, self._channels)
        group(Opcode.STATISTICS, [Statistics(
            message_count=self.message_count, schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0,
            metadata_count=len(self._metadata_indexes), chunk_count=self._chunk_count,
            message_start_time=self.start_ns or 0, message_end_time=self.end_ns,
            channel_message_counts=self._channel_counts)])
        group(Opcode.CHUNK_INDEX, [self._chunk_indexes])
        group(Opcode.ATTACHMENT_INDEX, [])
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + len(summary)
        for offset in offsets:
            summary.extend(record_bytes(offset))
        crc = zlib.crc32(struct.pack('<BQQQ', Opcode.FOOTER, 8 + 8 + 4, summary_start,
                                     offset_start), zlib.crc32(summary))
        stream.write(summary)
        stream.write(record_bytes(Footer(summary_start=summary_start,
                                         summary_offset_start=offset_start, summary_crc=crc)))
        stream.write(MAGIC)
        stream.close()

    def _add_metadata(self, name, values):
        offset = self._stream.tell()
        data = record_bytes(Metadata(name=name, metadata=values))
        self._stream.write(data)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(data), name=name))
