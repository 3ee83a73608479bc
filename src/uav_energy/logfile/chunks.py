"""A chunk's records: decompressed, checked against its CRC, split into records with one
``struct`` call per message (the replay's hot loop), and the messages a query wants as
the reader's :class:`~uav_energy.logfile.summary.LogRecord`."""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterator, Mapping

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, McapRecord, Message, Schema
from mcap.stream_reader import CRCValidationError

from uav_energy.logfile.damage import RECORD_HEAD
from uav_energy.logfile.summary import LogRecord

_U64 = struct.Struct("<Q")
MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
MESSAGE_HEAD_SIZE = MESSAGE_HEAD.size


def chunk_data(chunk: Chunk) -> bytes:
    """A chunk's records, decompressed and checked against its CRC."""
    if chunk.compression == "zstd":
        data = zstandard.decompress(chunk.data, chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        data = lz4.frame.decompress(chunk.data)
    else:
        data = chunk.data
    if chunk.uncompressed_crc != 0:
        crc = zlib.crc32(data)
        if crc != chunk.uncompressed_crc:
            raise CRCValidationError(chunk.uncompressed_crc, crc, chunk)
    return data


def record_spans(data: bytes) -> Iterator[tuple[int, int, int]]:
    """(opcode, start of body, end) of each record in a chunk's data; ValueError where a
    record is cut short or a message record is too short to hold its header."""
    pos, size = 0, len(data)
    message = int(Opcode.MESSAGE)
    while pos < size:
        if pos + RECORD_HEAD > size:
            raise ValueError(f"a record header at byte {pos} of the chunk is cut short")
        opcode = data[pos]
        body = pos + RECORD_HEAD
        end = body + _U64.unpack_from(data, pos + 1)[0]
        if end > size:
            raise ValueError(f"a record at byte {pos} of the chunk runs past its end")
        if opcode == message and end - body < MESSAGE_HEAD_SIZE:
            raise ValueError(f"a message record at byte {pos} of the chunk is too short")
        yield opcode, body, end
        pos = end


def chunk_records(chunk: Chunk) -> list[McapRecord]:
    """The records in a chunk, as mcap's ``breakup_chunk(chunk, validate_crc=True)`` gives
    them, with message records parsed by one ``struct`` call each instead of a stream read
    per field (the replay's hot loop). Raises ValueError if the chunk is damaged."""
    data = chunk_data(chunk)
    out: list[McapRecord] = []
    message, channel, schema = int(Opcode.MESSAGE), int(Opcode.CHANNEL), int(Opcode.SCHEMA)
    for opcode, body, end in record_spans(data):
        if opcode == message:
            channel_id, sequence, log_time, publish_time = MESSAGE_HEAD.unpack_from(data, body)
            out.append(
                Message(
                    channel_id=channel_id,
                    log_time=log_time,
                    data=data[body + MESSAGE_HEAD_SIZE : end],
                    publish_time=publish_time,
                    sequence=sequence,
                )
            )
        elif opcode in (channel, schema):
            stream = ReadDataStream(io.BytesIO(data[body:end]))
            out.append(Channel.read(stream) if opcode == channel else Schema.read(stream))
    return out


def chunk_payloads(
    chunk: Chunk, channel_ids: frozenset[int], start_ns: int | None, end_ns: int | None
) -> list[tuple[int, bytes]]:
    """(log time, data) of a chunk's messages on ``channel_ids`` in [start_ns, end_ns), in
    log-time order (ties in file order), without building a record object per message."""
    data = chunk_data(chunk)
    out: list[tuple[int, bytes]] = []
    message = int(Opcode.MESSAGE)
    head = MESSAGE_HEAD.unpack_from
    for opcode, body, end in record_spans(data):
        if opcode != message:
            continue
        channel_id, _sequence, log_time, _publish = head(data, body)
        if channel_id not in channel_ids:
            continue
        if (start_ns is not None and log_time < start_ns) or (
            end_ns is not None and log_time >= end_ns
        ):
            continue
        out.append((log_time, data[body + MESSAGE_HEAD_SIZE : end]))
    out.sort(key=_log_time)  # stable, and linear when already in order
    return out


def _log_time(item: tuple[int, bytes]) -> int:
    return item[0]


def wanted_message(
    channel: Channel,
    message: Message,
    wanted: frozenset[str] | None,
    start_ns: int | None,
    end_ns: int | None,
) -> bool:
    if wanted is not None and channel.topic not in wanted:
        return False
    if start_ns is not None and message.log_time < start_ns:
        return False
    return end_ns is None or message.log_time < end_ns


def to_record(channel: Channel, schemas: Mapping[int, Schema], message: Message) -> LogRecord:
    schema = schemas.get(channel.schema_id)
    return LogRecord(
        topic=channel.topic,
        log_time_ns=message.log_time,
        publish_time_ns=message.publish_time,
        data=bytes(message.data),
        message_encoding=channel.message_encoding,
        schema_name=schema.name if schema else "",
    )
