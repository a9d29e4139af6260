"""Recover a bag whose recorder was killed hard (``kill -9``, power loss).

Such a bag has an MCAP file with every chunk written before the kill but no summary and no
footer; unsplit, it has no ``metadata.yaml`` either. A split bag (bag_writer.py) has its
closed files complete, a metadata.yaml that lists them, and the open file like an unsplit
bag's. :func:`recover` streams every file's chunks that made it to disk (skipping damaged
ones, see bag_reader.py) and rewrites them, bytes unchanged, as a new finalized bag with its
``metadata.yaml``, one file per file of the bag (a file with no readable message adds none).
The original is left untouched.

What is lost is the chunk that was still in the recorder's memory: at most
``chunk_size_bytes`` of messages or ``flush_period_s`` of time, whichever is less.
No rclpy here.
"""
from dataclasses import dataclass
from pathlib import Path

from clutch_bag import qos_yaml
from clutch_bag.bag_reader import BagReader
from clutch_bag.bag_writer import BagWriter


@dataclass
class RecoveryResult:
    output: Path
    messages: int
    topics: int
    files: int
    skipped: str        # what the scan had to skip ('' = nothing)


def default_output(bag):
    bag = Path(bag)
    return bag.with_name(f'{bag.name}_recovered')


def recover(bag, output=None, compression='none', progress=True):
    """Rewrite the readable messages of ``bag`` as a finalized bag at ``output``."""
    reader = BagReader(bag, progress=progress)
    output = Path(output) if output else default_output(reader.path)
    writer = BagWriter(output, compression=compression)
    channel_ids = {}
    file_index = 0
    try:
        for message in reader.messages():
            if message.file_index != file_index:
                writer.split()
                file_index = message.file_index
            channel = message.channel
            new_id = channel_ids.get(channel.id)
            if new_id is None:
                offered = channel.metadata.get('offered_qos_profiles', '')
                new_id = writer.add_topic(
                    channel.topic, channel.type_name, channel.definition, offered,
                    qos_yaml.load_profiles(offered), channel.metadata.get('topic_type_hash', ''))
                channel_ids[channel.id] = new_id
            writer.write(new_id, message.data, message.log_time_ns, message.publish_time_ns)
    finally:
        writer.close()
    return RecoveryResult(output, writer.message_count, len(channel_ids), writer.file_count,
                          reader.report.summary())
