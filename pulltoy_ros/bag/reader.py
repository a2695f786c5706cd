"""
A streaming reader of rosbag2 MCAP bags, rosbags-style: a context manager, int nanoseconds.

``open()`` checks what makes a file a readable rosbag2 bag (not empty, MCAP magic at both
ends, profile ``ros2``, a summary with chunk indexes) and raises :class:`BagError` naming
the file otherwise. Messages are read one chunk at a time, never the whole file:

- :meth:`BagReader.messages` yields ``(topic, log_time, publish_time, data)`` in file
  order (log-time order for bags our writer made);
- :meth:`BagReader.batches` yields, per chunk and topic, numpy arrays of log times and
  payload offsets into the decompressed chunk, taken straight from the message index
  records: no per-message Python work, for the analysis (decode with
  :mod:`pulltoy_ros.bag.cdr`).
"""

from __future__ import annotations

import os
from pathlib import Path
import struct
from typing import Any, Iterator, NamedTuple

from mcap.exceptions import McapError
from mcap.reader import SeekingReader
import numpy as np

from pulltoy_ros.bag import qos
from pulltoy_ros.bag.errors import BagError
from pulltoy_ros.bag.writer import MESSAGE_ENCODING, PROFILE

MAGIC = b'\x89MCAP0\r\n'
MESSAGE_OPCODE = 0x05
CHUNK_OPCODE = 0x06
MESSAGE_INDEX_OPCODE = 0x07
# Message record: opcode u8, length u64, channel u16, sequence u32, log and publish u64.
MESSAGE_HEADER_SIZE = 1 + 8 + 2 + 4 + 8 + 8
_MESSAGE_HEAD = struct.Struct('<BQHIQQ')
_RECORD_HEAD = struct.Struct('<BQ')
_INDEX_ENTRY = np.dtype([('log_time', '<u8'), ('offset', '<u8')])


class TopicInfo(NamedTuple):
    """One channel of a bag: its topic, type, message count and QoS metadata."""

    topic: str
    type_name: str
    channel_id: int
    count: int
    profiles: list[dict[str, Any]]
    type_hash: str
    message_encoding: str


class Batch(NamedTuple):
    """One topic's messages in one chunk: ``data[offset[i]:offset[i] + length[i]]``."""

    topic: str
    log_time: np.ndarray    # int64 ns
    offset: np.ndarray      # int64, start of each CDR payload in ``data``
    length: np.ndarray      # int64
    data: np.ndarray        # uint8, the decompressed chunk


def _decompress(compression: str, data: bytes, size: int, path: Path) -> bytes:
    if compression == '':
        return data
    if compression == 'zstd':
        import zstandard
        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == 'lz4':
        import lz4.frame
        return lz4.frame.decompress(data)
    raise BagError(f'{path}: chunk compression {compression!r} is not supported')


def check_mcap_file(path: Path) -> None:
    """Raise :class:`BagError` if ``path`` is missing, empty, not MCAP or truncated."""
    try:
        size = path.stat().st_size
        with path.open('rb') as stream:
            head = stream.read(len(MAGIC))
            stream.seek(max(size - len(MAGIC), 0))
            tail = stream.read(len(MAGIC))
    except FileNotFoundError:
        raise BagError(f'{path}: no such file') from None
    except OSError as error:
        raise BagError(f'{path}: cannot read ({error.strerror})') from None
    if size == 0:
        raise BagError(f'{path}: empty file, not a bag')
    if head != MAGIC[:len(head)] or len(head) < len(MAGIC):
        raise BagError(f'{path}: not an MCAP file (bad magic at the start)')
    if tail != MAGIC or size < 2 * len(MAGIC) + 29:
        raise BagError(f'{path}: truncated MCAP (no footer: the writer was killed before it '
                       'finished); `pulltoy recover` rebuilds what reached the disk')


class BagReader:
    """Read one rosbag2 ``.mcap`` bag; use as a context manager."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._stream: Any = None
        self._topics: dict[str, TopicInfo] = {}
        self._by_channel: dict[int, TopicInfo] = {}
        self._chunks: list[Any] = []
        self._metadata: dict[str, dict[str, str]] = {}
        self._statistics: Any = None

    def open(self) -> BagReader:  # noqa: A003 - rosbags' reader shape
        check_mcap_file(self.path)
        self._stream = self.path.open('rb')
        try:
            self._load_summary()
        except BaseException:
            self.close()
            raise
        return self

    def _load_summary(self) -> None:
        reader = SeekingReader(self._stream)
        try:
            header = reader.get_header()
            summary = reader.get_summary()
            metadata = list(reader.iter_metadata())
        except (McapError, struct.error, ValueError, EOFError) as error:
            raise BagError(f'{self.path}: corrupt MCAP ({error})') from None
        if header.profile != PROFILE:
            raise BagError(f'{self.path}: MCAP profile is {header.profile!r}, not a rosbag2 '
                           f'bag (profile {PROFILE!r})')
        if summary is None:
            raise BagError(f'{self.path}: MCAP has no summary section (not finished?); '
                           '`pulltoy recover` rebuilds one')
        if summary.statistics is not None and summary.statistics.message_count and \
                not summary.chunk_indexes:
            raise BagError(f'{self.path}: unchunked MCAP is not supported')
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            where = f'{self.path}: topic {channel.topic}'
            info = TopicInfo(
                topic=channel.topic, type_name=schema.name if schema else '',
                channel_id=channel.id, count=int(counts.get(channel.id, 0)),
                profiles=qos.load(channel.metadata.get('offered_qos_profiles', ''), where),
                type_hash=channel.metadata.get('topic_type_hash', ''),
                message_encoding=channel.message_encoding)
            self._topics[info.topic] = info
            self._by_channel[info.channel_id] = info
        self._chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        self._statistics = summary.statistics
        for record in metadata:
            self._metadata.setdefault(record.name, {}).update(record.metadata)

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()
            self._stream = None

    def __enter__(self) -> BagReader:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._stream is None:
            raise BagError(f'{self.path}: reader is not open')

    # -- summary ----------------------------------------------------------------------

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Topic name -> :class:`TopicInfo`, for every channel of the bag."""
        self._check_open()
        return dict(self._topics)

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """Metadata records by name (e.g. ``pulltoy``: what run this was)."""
        self._check_open()
        return {name: dict(values) for name, values in self._metadata.items()}

    @property
    def message_count(self) -> int:
        self._check_open()
        return int(self._statistics.message_count) if self._statistics else 0

    @property
    def start_time(self) -> int:
        """Earliest log time (ns)."""
        self._check_open()
        return int(self._statistics.message_start_time) if self._statistics else 0

    @property
    def end_time(self) -> int:
        """Latest log time (ns)."""
        self._check_open()
        return int(self._statistics.message_end_time) if self._statistics else 0

    def require_cdr(self, topics: list[str]) -> None:
        for topic in topics:
            info = self._topics[topic]
            if info.message_encoding != MESSAGE_ENCODING:
                raise BagError(f'{self.path}: topic {topic} has message encoding '
                               f'{info.message_encoding!r}, expected {MESSAGE_ENCODING!r}')

    # -- chunks -----------------------------------------------------------------------

    def _read_chunk(self, index: Any) -> tuple[bytes, bytes]:
        """Return one chunk's decompressed records and the message-index bytes after it."""
        self._stream.seek(index.chunk_start_offset)
        raw = self._stream.read(index.chunk_length + index.message_index_length)
        if len(raw) < index.chunk_length + index.message_index_length:
            raise BagError(f'{self.path}: chunk at byte {index.chunk_start_offset} is cut short')
        # Chunk: opcode, length, start, end, uncompressed size, crc, compression, records.
        opcode, _length, _start, _end, size, _crc, name_length = struct.unpack_from(
            '<BQQQQII', raw, 0)
        if opcode != CHUNK_OPCODE:
            raise BagError(f'{self.path}: no chunk at byte {index.chunk_start_offset}')
        position = 41
        compression = raw[position:position + name_length].decode()
        position += name_length
        (records_length,) = struct.unpack_from('<Q', raw, position)
        position += 8
        records = _decompress(compression, raw[position:position + records_length], size,
                              self.path)
        return records, raw[index.chunk_length:]

    def _index_entries(self, index: Any, index_bytes: bytes, channel: int) -> np.ndarray | None:
        """``(log_time, offset)`` entries of the message index of ``channel`` in one chunk."""
        start = index.message_index_offsets.get(channel)
        if start is None:
            return None
        position = start - (index.chunk_start_offset + index.chunk_length)
        opcode, _length, channel_id, entries_length = struct.unpack_from(
            '<BQHI', index_bytes, position)
        if opcode != MESSAGE_INDEX_OPCODE or channel_id != channel:
            raise BagError(f'{self.path}: bad message index for channel {channel}')
        return np.frombuffer(index_bytes, _INDEX_ENTRY, entries_length // 16, position + 15)

    @staticmethod
    def _scan(records: bytes) -> Iterator[tuple[int, int, int, int, int]]:
        """``(channel, log_time, publish_time, start, length)`` of each message record."""
        position = 0
        end = len(records)
        while position < end:
            opcode, length = _RECORD_HEAD.unpack_from(records, position)
            if opcode == MESSAGE_OPCODE:
                _, _, channel, _, log_time, publish_time = _MESSAGE_HEAD.unpack_from(
                    records, position)
                yield (channel, log_time, publish_time, position + MESSAGE_HEADER_SIZE,
                       length - (MESSAGE_HEADER_SIZE - 9))
            position += 9 + length

    def _wanted(self, topics: list[str] | None) -> dict[int, TopicInfo]:
        if topics is None:
            return dict(self._by_channel)
        missing = [t for t in topics if t not in self._topics]
        if missing:
            raise BagError(f'{self.path}: no topic {", ".join(missing)} in the bag')
        return {self._topics[t].channel_id: self._topics[t] for t in topics}

    def messages(self, topics: list[str] | None = None
                 ) -> Iterator[tuple[str, int, int, bytes]]:
        """Yield ``(topic, log_time, publish_time, cdr_bytes)`` for ``topics`` (all if None)."""
        self._check_open()
        wanted = self._wanted(topics)
        for index in self._chunks:
            if not any(c in index.message_index_offsets for c in wanted) and \
                    index.message_index_offsets:
                continue
            records, _ = self._read_chunk(index)
            for channel, log_time, publish_time, start, length in self._scan(records):
                info = wanted.get(channel)
                if info is not None:
                    yield info.topic, log_time, publish_time, records[start:start + length]

    def batches(self, topics: list[str]) -> Iterator[Batch]:
        """Yield one :class:`Batch` per chunk and wanted topic, from the message indexes."""
        self._check_open()
        wanted = self._wanted(topics)
        for index in self._chunks:
            present = [c for c in wanted if c in index.message_index_offsets]
            if index.message_index_offsets and not present:
                continue
            records, index_bytes = self._read_chunk(index)
            data = np.frombuffer(records, np.uint8)
            if not index.message_index_offsets:
                yield from self._scanned_batches(records, data, wanted)
                continue
            for channel in present:
                entries = self._index_entries(index, index_bytes, channel)
                if entries is None or not len(entries):
                    continue
                starts = entries['offset'].astype(np.int64)
                if np.any(starts > len(data) - MESSAGE_HEADER_SIZE) or \
                        np.any(data[starts] != MESSAGE_OPCODE):
                    raise BagError(f'{self.path}: message index of {wanted[channel].topic} '
                                   "points outside its chunk's messages")
                lengths = np.zeros(len(starts), np.int64)
                for byte in range(8):
                    lengths |= data[starts + 1 + byte].astype(np.int64) << (8 * byte)
                yield Batch(wanted[channel].topic, entries['log_time'].astype(np.int64),
                            starts + MESSAGE_HEADER_SIZE, lengths - (MESSAGE_HEADER_SIZE - 9),
                            data)

    def _scanned_batches(self, records: bytes, data: np.ndarray,
                         wanted: dict[int, TopicInfo]) -> Iterator[Batch]:
        """Batches of a chunk without message indexes (other writers): one Python scan."""
        found: dict[int, list[tuple[int, int, int]]] = {}
        for channel, log_time, _, start, length in self._scan(records):
            if channel in wanted:
                found.setdefault(channel, []).append((log_time, start, length))
        for channel, rows in found.items():
            table = np.array(rows, dtype=np.int64)
            yield Batch(wanted[channel].topic, table[:, 0], table[:, 1], table[:, 2], data)
