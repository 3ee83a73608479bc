"""The summary section of a finished log: read when the footer and the section's CRC are
valid, and which chunks a query needs, in the order their messages come."""

from __future__ import annotations

import io
import itertools
import mmap
import zlib
from dataclasses import dataclass

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, ChunkIndex, Footer, MetadataIndex, Schema, Statistics
from mcap.stream_reader import StreamReader

from uav_energy.logfile import format as fmt
from uav_energy.logfile.damage import RECORD_HEAD, Problem, why

MAGIC_SIZE = len(fmt.MCAP_MAGIC)
FOOTER_SIZE = RECORD_HEAD + 8 + 8 + 4


@dataclass
class Index:
    """The summary section of a finished file."""

    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    statistics: Statistics
    chunk_indexes: list[ChunkIndex]
    metadata_indexes: list[MetadataIndex]


def read_index(mm: mmap.mmap) -> tuple[Index | None, Problem | None]:
    """The summary section of the mapped file if its footer and CRC are valid, else None;
    with the problem to report when a summary section is there but cannot be used (the
    file is then read from the start)."""
    size = len(mm)
    footer_at = size - MAGIC_SIZE - FOOTER_SIZE
    if footer_at < MAGIC_SIZE or mm[size - MAGIC_SIZE :] != fmt.MCAP_MAGIC:
        return None, None
    if mm[footer_at] != Opcode.FOOTER:
        return None, None
    try:
        footer = Footer.read(
            ReadDataStream(io.BytesIO(mm[footer_at + RECORD_HEAD : size - MAGIC_SIZE]))
        )
    except Exception:
        return None, None
    start = footer.summary_start
    if not MAGIC_SIZE <= start < footer_at:
        return None, None
    if footer.summary_crc and zlib.crc32(mm[start : size - MAGIC_SIZE - 4]) != footer.summary_crc:
        return None, Problem(
            start, "the summary section fails its CRC; the file was read from the start instead"
        )
    try:
        index = parse_summary(mm[start:size])
    except Exception as exc:
        return None, Problem(
            start,
            f"damaged summary section ({why(exc)}); the file was read from the start instead",
        )
    if index is None or len(index.chunk_indexes) != index.statistics.chunk_count:
        return None, None  # no statistics, or messages outside chunks: read the file through
    return index, None


def parse_summary(section: bytes) -> Index | None:
    """The records of a summary section (ending with the footer and the closing magic)."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    statistics: Statistics | None = None
    chunk_indexes: list[ChunkIndex] = []
    metadata_indexes: list[MetadataIndex] = []
    reader = StreamReader(io.BytesIO(section), skip_magic=True, record_size_limit=len(section))
    for record in reader.records:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Statistics):
            statistics = record
        elif isinstance(record, ChunkIndex):
            chunk_indexes.append(record)
        elif isinstance(record, MetadataIndex):
            metadata_indexes.append(record)
    if statistics is None or not set(statistics.channel_message_counts) <= set(channels):
        return None
    return Index(schemas, channels, statistics, chunk_indexes, metadata_indexes)


def in_order_chunks(
    index: Index, topic: str, start_ns: int | None, end_ns: int | None
) -> list[ChunkIndex] | None:
    """The chunks that may hold ``topic`` in the window, in file order, if each starts (in
    log time) no earlier than the one before it ends: the log-time merge of their messages
    is then their concatenation. None if they overlap (the merge is needed) or if a chunk
    has no message index to tell which topics it holds."""
    ids = {i for i, c in index.channels.items() if c.topic == topic}
    chunks = []
    for ci in index.chunk_indexes:
        if not chunk_in_window(ci, start_ns, end_ns):
            continue
        if not ci.message_index_offsets:
            return None
        if ids & ci.message_index_offsets.keys():
            chunks.append(ci)
    chunks.sort(key=_chunk_offset)
    for before, after in itertools.pairwise(chunks):
        if after.message_start_time < before.message_end_time:
            return None
    return chunks


def chunk_in_window(ci: ChunkIndex, start_ns: int | None, end_ns: int | None) -> bool:
    """Whether a chunk may hold messages with log times in [start_ns, end_ns)."""
    if start_ns is not None and ci.message_end_time < start_ns:
        return False
    return end_ns is None or ci.message_start_time < end_ns


def _chunk_offset(ci: ChunkIndex) -> int:
    return ci.chunk_start_offset
