"""
Rebuild a readable bag from the chunks a killed writer left on disk.

A writer killed before ``finish()`` leaves the header, schemas, channels and every chunk
it flushed, but no summary, so indexed readers refuse the file. :func:`recover` reads the
records in order, keeps every complete chunk (and the messages in it), stops at the first
cut-short or corrupt record, and writes them to a new, finished bag. The input is only
ever read.
"""

from __future__ import annotations

import os
from pathlib import Path
import struct
from typing import NamedTuple

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from pulltoy_ros.bag.errors import BagError
from pulltoy_ros.bag.reader import MAGIC
from pulltoy_ros.bag.writer import BagWriter, RUN_METADATA


class Recovery(NamedTuple):
    """What :func:`recover` kept: output path, message count, and why it stopped."""

    path: Path
    message_count: int
    stopped: str


def recovered_path(source: Path) -> Path:
    """Return the default output ``<stem>.recovered.mcap`` beside the input (new if taken)."""
    candidate = source.with_name(f'{source.stem}.recovered.mcap')
    counter = 1
    while candidate.exists():
        candidate = source.with_name(f'{source.stem}.recovered_{counter}.mcap')
        counter += 1
    return candidate


def recover(source: str | os.PathLike, output: str | os.PathLike | None = None) -> Recovery:
    """Write the messages of the complete chunks of ``source`` to a new finished bag."""
    source = Path(source)
    target = recovered_path(source) if output is None else Path(output)
    if target.resolve() == source.resolve():
        raise BagError(f'{source}: recover never writes over its input; choose another --out')
    try:
        stream = source.open('rb')
    except OSError as error:
        raise BagError(f'{source}: cannot read ({error.strerror})') from None
    with stream:
        if stream.read(len(MAGIC)) != MAGIC:
            raise BagError(f'{source}: not an MCAP file (bad magic at the start)')
        stream.seek(0)
        with BagWriter(target, metadata=None) as writer:
            count, stopped = _copy(StreamReader(stream, validate_crcs=True), writer, source)
    return Recovery(target, count, stopped)


def _copy(reader: StreamReader, writer: BagWriter, source: Path) -> tuple[int, str]:
    schemas: dict[int, Schema] = {}
    channels: dict[int, int] = {}
    count = 0
    try:
        for record in reader.records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel) and record.id not in channels:
                schema = schemas.get(record.schema_id)
                if schema is None:
                    raise BagError(f'{source}: channel {record.topic} has no schema')
                channels[record.id] = writer.add_raw_topic(
                    record.topic, schema.name, schema.encoding, schema.data,
                    record.message_encoding, dict(record.metadata))
            elif isinstance(record, Message) and record.channel_id in channels:
                writer.write(channels[record.channel_id], record.data, record.log_time,
                             record.publish_time)
                count += 1
            elif isinstance(record, Metadata) and record.name == RUN_METADATA:
                writer.add_metadata(record.name, dict(record.metadata))
    except (McapError, struct.error, EOFError, ValueError) as error:
        return count, f'stopped at a cut-short or corrupt record ({type(error).__name__})'
    return count, 'the file was complete'
