"""Reading a log from its start, in file order, when it has no usable summary section (the
writer was killed, the disk filled up, a copy is incomplete): every record that can be
read, past a chunk that fails its CRC, with where and why the reading stopped."""

from __future__ import annotations

import mmap
from collections.abc import Iterator
from typing import IO, cast

from mcap.records import Channel, Chunk, Footer, McapRecord, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from uav_energy.logfile import format as fmt
from uav_energy.logfile.chunks import chunk_records, to_record, wanted_message
from uav_energy.logfile.damage import RECORD_HEAD, Problem, opcode_name, stopped_at, why
from uav_energy.logfile.index import MAGIC_SIZE
from uav_energy.logfile.summary import LogRecord


class Cursor:
    """A read position of its own over the mapped file (reads stop at its end)."""

    def __init__(self, mm: mmap.mmap) -> None:
        self._mm = mm
        self._pos = 0

    def read(self, n: int = -1) -> bytes:
        end = len(self._mm) if n < 0 else self._pos + n
        data = self._mm[self._pos : end]
        self._pos += len(data)
        return data

    def tell(self) -> int:
        return self._pos


def scan(
    mm: mmap.mmap,
    wanted: frozenset[str] | None,
    start_ns: int | None,
    end_ns: int | None,
    problems: list[Problem],
    metadata: dict[str, str],
) -> Iterator[tuple[int, LogRecord]]:
    """(offset of the record or enclosing chunk, record) of every message read from the
    start of the mapped file with mcap's stream reader, in file order; what stopped the
    reading is appended to ``problems``, the ``uav_energy`` metadata met into ``metadata``."""
    cursor = Cursor(mm)  # its own position: queries may interleave
    stream = StreamReader(
        cast(IO[bytes], cursor),
        emit_chunks=True,
        validate_crcs=True,
        record_size_limit=len(mm),
    )
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    orphans = 0  # messages whose channel was defined in a damaged chunk
    pos, footer = MAGIC_SIZE, False
    records = iter(stream.records)
    while True:
        try:
            record = next(records)
        except StopIteration:
            break
        except Exception as exc:  # mcap, struct, zlib, unicode: all mean "damaged here"
            problems.append(stopped_at(mm, pos, exc, footer))
            break
        end = cursor.tell()
        length = int.from_bytes(mm[pos + 1 : pos + RECORD_HEAD], "little")
        if end != pos + RECORD_HEAD + length:
            problems.append(
                Problem(
                    pos,
                    f"damaged {opcode_name(mm[pos])} record: its fields do not fit its length",
                )
            )
            break
        inner: list[McapRecord] = [record]
        if isinstance(record, Chunk):
            try:
                inner = chunk_records(record)
            except Exception as exc:
                problems.append(Problem(pos, f"damaged chunk, its messages are lost ({why(exc)})"))
                inner = []
        for item in inner:
            if isinstance(item, Schema):
                schemas[item.id] = item
            elif isinstance(item, Channel):
                channels[item.id] = item
            elif isinstance(item, Metadata) and item.name == fmt.METADATA_NAME:
                metadata.update(item.metadata)
            elif isinstance(item, Message):
                channel = channels.get(item.channel_id)
                if channel is None:
                    orphans += 1
                elif wanted_message(channel, item, wanted, start_ns, end_ns):
                    yield pos, to_record(channel, schemas, item)
        footer = footer or isinstance(record, Footer)
        pos = end
    if orphans:
        problems.append(
            Problem(
                pos,
                f"{orphans} messages belong to channels defined in a damaged chunk and were skipped",
            )
        )
