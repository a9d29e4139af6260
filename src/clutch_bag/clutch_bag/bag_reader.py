"""Read rosbag2 MCAP bags as a stream, tolerant of damage; decode CDR from the bag's schemas.

:class:`BagReader` scans the MCAP file(s) record by record (bounded memory: one chunk at
a time), so it reads finalized bags, bags of other tools, and bags cut short by a hard
kill alike. A chunk whose CRC does not match, or that does not decompress, is skipped
and counted; a record that cannot be parsed ends the scan of its file (what follows is
unreachable without an index), and the next file is read. :attr:`BagReader.report` says
what was read and what was skipped.

A split bag (several files) reads as one: the files in the order metadata.yaml lists them,
then any .mcap file of the directory it does not list (the file a recorder had open when it
was killed), in rosbag2's numbering (``_9`` before ``_10``). Each file has its own channel
ids; a channel of the same topic, type, schema and metadata in several files is one
:class:`TopicChannel` of the reader (ids numbered in order of appearance).

:class:`MessageDecoder` turns raw CDR bytes into message objects with ``rosbags``, using
only the type definitions stored in the bag (no ROS packages needed).
No rclpy here.
"""
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

MCAP_MAGIC = b'\x89MCAP0\r\n'
RECORD_SIZE_LIMIT_BYTES = 1 << 30
_OTHER_FORMATS = {b'SQLite format 3\x00': 'an SQLite file (rosbag2 sqlite3 storage is not '
                                          'supported; convert it to MCAP)',
                  b'#ROSBAG V2.0': 'a ROS 1 bag (not supported)'}


class BagError(Exception):
    """The path is not a readable bag; the message is one line for the user."""


@dataclass
class TopicChannel:
    """One channel of the bag: topic, type and the schema text to decode it."""

    id: int                # the reader's (the same channel in every file of a split bag)
    topic: str
    type_name: str
    schema_encoding: str
    definition: str
    message_encoding: str
    metadata: dict


@dataclass
class RawMessage:
    channel: TopicChannel
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    file_index: int        # the file of BagReader.files it is in


@dataclass
class ScanReport:
    """What a scan read and what it had to skip."""

    files: list = field(default_factory=list)
    profile: str = ''
    library: str = ''
    chunks_read: int = 0
    chunks_skipped: int = 0
    messages: int = 0
    messages_without_channel: int = 0
    finalized: set = field(default_factory=set)     # files whose footer was read
    stopped: dict = field(default_factory=dict)     # file -> why its scan ended before the footer
    problems: list = field(default_factory=list)
    metadata_records: dict = field(default_factory=dict)

    @property
    def damaged(self):
        return bool(self.chunks_skipped or self.stopped or self.messages_without_channel)

    def summary(self):
        """One line: what was skipped, or '' if the bag read cleanly."""
        parts = []
        if self.chunks_skipped:
            parts.append(f'skipped {self.chunks_skipped} damaged chunk(s)')
        if self.messages_without_channel:
            parts.append(f'skipped {self.messages_without_channel} message(s) of unknown '
                         'channels')
        for path in self.files:
            where = f' in {Path(path).name}' if len(self.files) > 1 else ''
            if path in self.stopped:
                parts.append(f'stopped early{where}: {self.stopped[path]}')
            elif path not in self.finalized:
                parts.append(f'no MCAP footer{where} (not finalized)')
        return '; '.join(parts)


def read_metadata_yaml(bag_dir):
    """The ``rosbag2_bagfile_information`` of ``bag_dir/metadata.yaml``, or None."""
    path = Path(bag_dir) / 'metadata.yaml'
    if not path.is_file():
        return None
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        raise BagError(f'{path}: not valid YAML ({str(error).splitlines()[0]})') from error
    info = doc.get('rosbag2_bagfile_information') if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise BagError(f'{path}: no rosbag2_bagfile_information')
    return info


def _check_mcap_file(path):
    try:
        with open(path, 'rb') as f:
            head = f.read(16)
    except OSError as error:
        raise BagError(f'{path}: {error.strerror}') from error
    if not head:
        raise BagError(f'{path}: empty file')
    if not head.startswith(MCAP_MAGIC):
        for magic, what in _OTHER_FORMATS.items():
            if head.startswith(magic):
                raise BagError(f'{path}: {what}')
        raise BagError(f'{path}: not an MCAP file')


def split_order(path):
    """Sort key of a bag's files: rosbag2 numbers them ``<bag>_<N>.mcap``, N compared as a
    number."""
    return [int(part) if part.isdigit() else part for part in re.split(r'(\d+)', path.name)]


def mcap_files(path):
    """The MCAP file(s) of a bag, in reading order: a rosbag2 directory (the files its
    metadata.yaml lists, then the others of the directory; module doc) or one ``.mcap``."""
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such file or directory')
    if path.is_dir():
        info = read_metadata_yaml(path)
        if info is not None and info.get('storage_identifier', 'mcap') != 'mcap':
            raise BagError(f'{path}: storage {info.get("storage_identifier")!r} is not '
                           'supported (only mcap)')
        names = (info or {}).get('relative_file_paths') or []
        listed = [path / n for n in names if (path / n).is_file()]
        files = listed + sorted(set(path.glob('*.mcap')) - set(listed), key=split_order)
        if not files:
            raise BagError(f'{path}: not a bag (no .mcap file in the directory)')
    else:
        files = [path]
    for f in files:
        _check_mcap_file(f)
    return files


class Progress:
    """Progress on stderr, once a second, for scans that take longer than a second."""

    def __init__(self, label, total_bytes, stream=None):
        self.label, self.total = label, max(1, total_bytes)
        self.stream = stream or sys.stderr
        self.start = self.last = time.monotonic()
        self.shown = False

    def update(self, done_bytes, messages):
        now = time.monotonic()
        if now - self.last >= 1.0:
            self.last = now
            self.shown = True
            print(f'{self.label}: {100.0 * done_bytes / self.total:5.1f} % '
                  f'({messages} messages, {now - self.start:.0f} s)',
                  file=self.stream, flush=True)

    def done(self, messages):
        if self.shown:
            print(f'{self.label}: done ({messages} messages)', file=self.stream, flush=True)


class BagReader:
    """Streams a bag's messages, file after file (a split bag as one); see the module
    docstring.

    progress : show progress on stderr for long scans.
    """

    def __init__(self, path, progress=True):
        self.path = Path(path)
        self.files = mcap_files(self.path)
        self.metadata = read_metadata_yaml(self.path) if self.path.is_dir() else None
        self.progress = progress
        self.channels = {}          # the reader's channel id -> TopicChannel
        self._channel_ids = {}      # what makes a channel the same in two files -> its id
        self.report = ScanReport(files=[str(f) for f in self.files])

    @property
    def size_bytes(self):
        return sum(f.stat().st_size for f in self.files)

    def messages(self, topics=None):
        """Yield :class:`RawMessage` (optionally only of ``topics``, a set of names)."""
        progress = Progress(f'reading {self.path}', self.size_bytes) if self.progress else None
        done_before = 0
        for index, path in enumerate(self.files):
            with open(path, 'rb') as f:
                for item in _FileScan(self, index, str(path)).messages(f, topics):
                    yield item
                    if progress and self.report.messages % 4096 == 0:
                        progress.update(done_before + f.tell(), self.report.messages)
            done_before += path.stat().st_size
        if progress:
            progress.done(self.report.messages)

    def _channel_of(self, record, schema):
        """The reader's TopicChannel of an MCAP Channel record (and its Schema or None)."""
        fields = (record.topic, schema.name if schema else '', schema.encoding if schema else '',
                  schema.data.decode('utf-8', 'replace') if schema else '',
                  record.message_encoding, dict(record.metadata))
        key = fields[:-1] + (tuple(sorted(fields[-1].items())),)
        channel_id = self._channel_ids.get(key)
        if channel_id is None:
            channel_id = self._channel_ids[key] = len(self.channels) + 1
            self.channels[channel_id] = TopicChannel(channel_id, *fields)
        return self.channels[channel_id]


class _FileScan:
    """One file of a BagReader's scan: its schemas and channels (ids of this file)."""

    def __init__(self, reader, index, path):
        self.reader, self.report = reader, reader.report
        self.index, self.path = index, path
        self.schemas = {}           # schema id -> Schema record
        self.channels = {}          # channel id of this file -> the reader's TopicChannel
        self.chunks_read = 0

    def messages(self, f, topics):
        records = StreamReader(f, emit_chunks=True,
                               record_size_limit=RECORD_SIZE_LIMIT_BYTES).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except (McapError, ValueError, EOFError, OSError, MemoryError,
                    UnicodeDecodeError) as error:
                self.report.stopped[self.path] = (
                    f'unreadable record after {self.chunks_read} chunk(s) '
                    f'({type(error).__name__}: {error})' if str(error) else 'file truncated')
                return
            except Exception as error:   # the mcap parser raises many kinds on garbage
                self.report.stopped[self.path] = (f'corrupt record '
                                                  f'({type(error).__name__}: {error})')
                return
            if isinstance(record, Chunk):
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except Exception as error:   # CRC mismatch, bad compression, garbage inside
                    self.report.chunks_skipped += 1
                    self.report.problems.append(f'chunk skipped: {error}')
                    continue
                self.report.chunks_read += 1
                self.chunks_read += 1
                for item in inner:
                    message = self._handle(item, topics)
                    if message is not None:
                        yield message
            else:
                message = self._handle(record, topics)
                if message is not None:
                    yield message

    def _handle(self, record, topics):
        if isinstance(record, Message):
            channel = self.channels.get(record.channel_id)
            if channel is None:
                self.report.messages_without_channel += 1
                return None
            if topics is not None and channel.topic not in topics:
                return None
            self.report.messages += 1
            return RawMessage(channel, record.log_time, record.publish_time, record.data,
                              self.index)
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            schema = self.schemas.get(record.schema_id)
            self.channels[record.id] = self.reader._channel_of(record, schema)
        elif isinstance(record, Header):
            self.report.profile, self.report.library = record.profile, record.library
        elif isinstance(record, Metadata):
            self.report.metadata_records[record.name] = dict(record.metadata)
        elif isinstance(record, Footer):
            self.report.finalized.add(self.path)
        return None


class DecodeError(ValueError):
    """A message that cannot be decoded with its channel's schema."""


class MessageDecoder:
    """Decodes CDR messages with the definitions stored in the bag (rosbags typestore)."""

    def __init__(self):
        self.store = get_typestore(Stores.EMPTY)
        self.failed = {}      # type name -> reason

    def _register(self, channel):
        if channel.type_name in self.store.fielddefs:
            return
        if channel.message_encoding != 'cdr' or channel.schema_encoding != 'ros2msg':
            raise DecodeError(f'{channel.topic}: encoding {channel.message_encoding}/'
                              f'{channel.schema_encoding or "no schema"} is not cdr/ros2msg')
        try:
            types = get_types_from_msg(channel.definition, channel.type_name)
            self.store.register({k: v for k, v in types.items()
                                 if k not in self.store.fielddefs})
        except Exception as error:   # rosbags raises several types on a bad definition
            raise DecodeError(f'{channel.topic}: bad schema for {channel.type_name}: '
                              f'{error}') from error

    def decode(self, message):
        """RawMessage → message object (attributes as in the .msg; arrays as numpy)."""
        channel = message.channel
        if channel.type_name in self.failed:
            raise DecodeError(self.failed[channel.type_name])
        try:
            self._register(channel)
            return self.store.deserialize_cdr(message.data, channel.type_name)
        except DecodeError as error:
            self.failed[channel.type_name] = str(error)
            raise
        except Exception as error:   # truncated or foreign bytes
            raise DecodeError(f'{channel.topic}: undecodable message: {error}') from error
