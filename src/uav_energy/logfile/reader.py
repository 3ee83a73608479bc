"""Read the project's MCAP log, also when it was cut short or is damaged.

A finished file (valid footer and summary section, checked by its CRC) is read through
its chunk index, in log-time order. Any other file (the writer was killed, the disk
filled up, a copy is incomplete) is read from the start with mcap's stream reader, in
file order. Either way the reader yields every record it can read, goes on past a chunk
that fails its CRC, and at the end raises :class:`~uav_energy.errors.LogFormatError`
naming the file, the byte offset where reading stopped (or the first damaged chunk) and
how many records were read. It never raises mcap's or struct's exceptions.
"""

from __future__ import annotations

import contextlib
import heapq
import io
import itertools
import json
import mmap
import os
import struct
import zlib
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType, TracebackType
from typing import IO, Any, NamedTuple, cast

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    McapRecord,
    Message,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)
from mcap.stream_reader import CRCValidationError, StreamReader

from uav_energy.errors import InputError, LogFormatError
from uav_energy.logfile import format as fmt

_MAGIC_SIZE = len(fmt.MCAP_MAGIC)
_RECORD_HEAD = 9  # opcode (1 byte) + length (8 bytes)
_FOOTER_SIZE = _RECORD_HEAD + 8 + 8 + 4
_OPCODES = frozenset(int(op) for op in Opcode)
_CUT = "it was cut short (writer killed or crashed, disk full, or an incomplete copy)"


@dataclass(frozen=True)
class LogRecord:
    """One message of the log; times are Unix-epoch nanoseconds."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    message_encoding: str
    schema_name: str


@dataclass(frozen=True)
class TopicSummary:
    """One topic of the log and how many messages it holds."""

    topic: str
    message_count: int
    schema_name: str
    message_encoding: str


@dataclass(frozen=True)
class LogSummary:
    """What a log holds. Times are Unix-epoch ns (None when there is no message).

    ``has_summary`` is True for a finished file (valid footer and summary section); its
    numbers then come from the summary alone. Otherwise they come from reading the file
    through, and ``problem`` says why and where that reading stopped (None if it did not).
    ``metadata`` is the file's ``uav_energy`` metadata record (empty for a foreign MCAP).
    """

    path: str
    topics: tuple[TopicSummary, ...]
    message_count: int
    start_log_time_ns: int | None
    end_log_time_ns: int | None
    has_summary: bool
    metadata: Mapping[str, str]
    problem: str | None

    @property
    def format_version(self) -> str | None:
        """The log format version the writer declared, or None for a foreign MCAP."""
        return self.metadata.get("format_version")


class _Problem(NamedTuple):
    offset: int
    reason: str


@dataclass
class _Index:
    """The summary section of a finished file."""

    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    statistics: Statistics
    chunk_indexes: list[ChunkIndex]
    metadata_indexes: list[MetadataIndex]


def _why(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:120]}" if text else type(exc).__name__


def _opcode_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name
    except ValueError:
        return f"unknown (opcode {opcode:#04x})"


def _as_topics(topics: Iterable[str] | str | None) -> frozenset[str] | None:
    if topics is None:
        return None
    return frozenset([topics] if isinstance(topics, str) else topics)


class LogReader:
    """Reads one log file (a path); a context manager that closes it.

    Every query (:meth:`records`, :meth:`frames`, :meth:`json_messages`) reads afresh, so
    a reader can be queried any number of times. Time filters are ``start_ns <= log_time
    < end_ns`` in Unix-epoch ns.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        try:
            self._file = open(self.path, "rb")  # noqa: SIM115 - closed by close()
        except OSError as exc:
            raise InputError(f"{self.path}: cannot open the log: {exc.strerror}") from None
        self._size = os.fstat(self._file.fileno()).st_size
        self._map = (
            mmap.mmap(self._file.fileno(), 0, access=mmap.ACCESS_READ) if self._size else None
        )
        self._index_read = False
        self._index: _Index | None = None
        self._index_problem: _Problem | None = None
        self._summary: LogSummary | None = None

    def __enter__(self) -> LogReader:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Release the file."""
        if self._map is not None:
            self._map.close()
            self._map = None
        self._file.close()

    # --- queries -----------------------------------------------------------------------

    def summary(self) -> LogSummary:
        """Topics, counts and time span; for an unfinished file, of what can be read.

        Raises :class:`LogFormatError` only when nothing at all can be read (empty file,
        not an MCAP file).
        """
        if self._summary is None:
            index = self._read_index()
            self._summary = self._summary_from_index(index) if index else self._summary_from_scan()
        return self._summary

    def records(
        self,
        topics: Iterable[str] | str | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[LogRecord]:
        """Every message (of ``topics``, in the time range): log-time order for a finished
        file, file order otherwise. Raises :class:`LogFormatError` after the last readable
        record if the file is cut short or damaged."""
        for _, record in self._records(topics, start_ns, end_ns):
            yield record

    def frames(
        self, start_ns: int | None = None, end_ns: int | None = None
    ) -> Iterator[tuple[int, bytes]]:
        """(log_time_ns, MAVLink wire frame) of every raw frame, as :meth:`records` reads them."""
        index = self._read_index()
        chunks = None if index is None else _in_order_chunks(index, fmt.RAW_TOPIC, start_ns, end_ns)
        if index is None or chunks is None:
            for _, record in self._records(fmt.RAW_TOPIC, start_ns, end_ns):
                yield record.log_time_ns, record.data
            return
        # chunks one after the other in log time: the merge is their concatenation
        ids = frozenset(i for i, c in index.channels.items() if c.topic == fmt.RAW_TOPIC)
        problems: list[_Problem] = []
        count = 0
        for ci in chunks:
            try:
                payloads = _chunk_payloads(self._chunk_record_at(ci), ids, start_ns, end_ns)
            except Exception as exc:
                problems.append(
                    _Problem(
                        ci.chunk_start_offset, f"damaged chunk, its messages are lost ({_why(exc)})"
                    )
                )
                continue
            count += len(payloads)
            yield from payloads
        self._raise_problems(problems, count)

    def json_messages(
        self,
        topics: Iterable[str] | str | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[tuple[str, int, dict[str, Any]]]:
        """(topic, log_time_ns, object) of every JSON message, as :meth:`records` reads them."""
        count = 0
        for offset, record in self._records(topics, start_ns, end_ns):
            if record.message_encoding != fmt.JSON_MESSAGE_ENCODING:
                continue
            try:
                value = json.loads(record.data)
            except RecursionError:  # the decoder recurses once per level: [[[[ ...
                raise LogFormatError(
                    self.path,
                    offset,
                    f"a message on {record.topic} in the chunk here is JSON nested too deeply to read",
                    readable=count,
                ) from None
            except ValueError as exc:
                raise LogFormatError(
                    self.path,
                    offset,
                    f"a message on {record.topic} in the chunk here is not valid JSON ({_why(exc)})",
                    readable=count,
                ) from None
            count += 1
            yield record.topic, record.log_time_ns, value

    # --- reading -----------------------------------------------------------------------

    def _records(
        self, topics: Iterable[str] | str | None, start_ns: int | None, end_ns: int | None
    ) -> Iterator[tuple[int, LogRecord]]:
        """(offset of the enclosing chunk or record, record); raises at the end if damaged."""
        wanted = _as_topics(topics)
        index = self._read_index()
        problems: list[_Problem] = []
        count = 0
        messages = (
            self._indexed(index, wanted, start_ns, end_ns, problems)
            if index
            else self._scan(wanted, start_ns, end_ns, problems, {})
        )
        for item in messages:
            count += 1
            yield item
        self._raise_problems(problems, count)

    def _raise_problems(self, problems: list[_Problem], readable: int) -> None:
        """At the end of a read: LogFormatError for the first problem met, if any."""
        if self._index_problem is not None:
            problems.insert(0, self._index_problem)
        if problems:
            first = problems[0]
            more = (
                f" (and {len(problems) - 1} more problems further on)" if len(problems) > 1 else ""
            )
            raise LogFormatError(self.path, first.offset, first.reason + more, readable=readable)

    def _checked_map(self) -> mmap.mmap:
        """The mapped file, once it is known to start with the MCAP magic."""
        if self._map is None:
            raise LogFormatError(
                self.path,
                0,
                "the file is empty: the writer never started, or was killed before its first flush",
                readable=0,
            )
        head = self._map[:_MAGIC_SIZE]
        if head != fmt.MCAP_MAGIC:
            if len(head) < _MAGIC_SIZE and fmt.MCAP_MAGIC.startswith(head):
                reason = f"the file ends inside the MCAP magic bytes: {_CUT}"
            else:
                reason = (
                    f"not an MCAP file: it starts with {head.hex()} instead of the MCAP magic bytes"
                )
            raise LogFormatError(self.path, 0, reason, readable=0)
        return self._map

    def _scan(
        self,
        wanted: frozenset[str] | None,
        start_ns: int | None,
        end_ns: int | None,
        problems: list[_Problem],
        metadata: dict[str, str],
    ) -> Iterator[tuple[int, LogRecord]]:
        """Read the file from the start with mcap's stream reader, in file order."""
        mm = self._checked_map()
        cursor = _Cursor(mm)  # its own position: queries may interleave
        stream = StreamReader(
            cast(IO[bytes], cursor),
            emit_chunks=True,
            validate_crcs=True,
            record_size_limit=self._size,
        )
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        orphans = 0  # messages whose channel was defined in a damaged chunk
        pos, footer = _MAGIC_SIZE, False
        records = iter(stream.records)
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except Exception as exc:  # mcap, struct, zlib, unicode: all mean "damaged here"
                problems.append(self._stopped(pos, exc, footer))
                break
            end = cursor.tell()
            length = int.from_bytes(mm[pos + 1 : pos + _RECORD_HEAD], "little")
            if end != pos + _RECORD_HEAD + length:
                problems.append(
                    _Problem(
                        pos,
                        f"damaged {_opcode_name(mm[pos])} record: its fields do not fit its length",
                    )
                )
                break
            inner: list[McapRecord] = [record]
            if isinstance(record, Chunk):
                try:
                    inner = _chunk_records(record)
                except Exception as exc:
                    problems.append(
                        _Problem(pos, f"damaged chunk, its messages are lost ({_why(exc)})")
                    )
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
                    elif _wanted(channel, item, wanted, start_ns, end_ns):
                        yield pos, _record(channel, schemas, item)
            footer = footer or isinstance(record, Footer)
            pos = end
        if orphans:
            problems.append(
                _Problem(
                    pos,
                    f"{orphans} messages belong to channels defined in a damaged chunk and were skipped",
                )
            )

    def _stopped(self, pos: int, exc: BaseException, footer: bool) -> _Problem:
        """Why the stream reader stopped at ``pos``, in words."""
        assert self._map is not None
        size = self._size
        if isinstance(exc, CRCValidationError) and isinstance(exc.record, DataEnd):
            return _Problem(
                pos,
                "the data section fails its CRC: a byte outside the chunks is damaged (every chunk read passed its own CRC)",
            )
        if footer:
            return _Problem(pos, f"the closing MCAP magic bytes are missing or wrong ({_why(exc)})")
        if pos >= size:
            return _Problem(
                pos,
                "the file ends without the MCAP footer: the writer did not finish (killed, crashed, or still writing)",
            )
        if pos + _RECORD_HEAD > size:
            return _Problem(pos, f"the file ends inside a record header: {_CUT}")
        opcode = self._map[pos]
        name = _opcode_name(opcode)
        length = int.from_bytes(self._map[pos + 1 : pos + _RECORD_HEAD], "little")
        if pos + _RECORD_HEAD + length <= size:
            return _Problem(pos, f"damaged {name} record ({_why(exc)})")
        if opcode in _OPCODES and length < 2**32:
            return _Problem(pos, f"the file ends inside a {name} record of {length} bytes: {_CUT}")
        return _Problem(
            pos, f"damaged record header ({name}, length {length}, beyond the end of the file)"
        )

    # --- the summary section of a finished file ----------------------------------------

    def _read_index(self) -> _Index | None:
        """The summary section if the footer and the summary's CRC are valid, else None."""
        if self._index_read:
            return self._index
        self._index_read = True
        mm = self._checked_map()
        size = self._size
        footer_at = size - _MAGIC_SIZE - _FOOTER_SIZE
        if footer_at < _MAGIC_SIZE or mm[size - _MAGIC_SIZE :] != fmt.MCAP_MAGIC:
            return None
        if mm[footer_at] != Opcode.FOOTER:
            return None
        try:
            footer = Footer.read(
                ReadDataStream(io.BytesIO(mm[footer_at + _RECORD_HEAD : size - _MAGIC_SIZE]))
            )
        except Exception:
            return None
        start = footer.summary_start
        if not _MAGIC_SIZE <= start < footer_at:
            return None
        if (
            footer.summary_crc
            and zlib.crc32(mm[start : size - _MAGIC_SIZE - 4]) != footer.summary_crc
        ):
            self._index_problem = _Problem(
                start, "the summary section fails its CRC; the file was read from the start instead"
            )
            return None
        try:
            index = _parse_summary(mm[start:size])
        except Exception as exc:
            self._index_problem = _Problem(
                start,
                f"damaged summary section ({_why(exc)}); the file was read from the start instead",
            )
            return None
        if index is None or len(index.chunk_indexes) != index.statistics.chunk_count:
            return None  # no statistics, or messages outside chunks: read the file through
        self._index = index
        return index

    def _indexed(
        self,
        index: _Index,
        wanted: frozenset[str] | None,
        start_ns: int | None,
        end_ns: int | None,
        problems: list[_Problem],
    ) -> Iterator[tuple[int, LogRecord]]:
        """Messages in log-time order (ties in file order), one chunk in memory at a time
        per overlap: a chunk is opened when the merge reaches its first log time."""
        ids = (
            None if wanted is None else {i for i, c in index.channels.items() if c.topic in wanted}
        )
        heap: list[tuple[int, int, int, ChunkIndex | Message]] = []
        for ci in index.chunk_indexes:
            if not _chunk_in_window(ci, start_ns, end_ns):
                continue
            if (
                ids is not None
                and ci.message_index_offsets
                and not ids & ci.message_index_offsets.keys()
            ):
                continue
            heap.append((ci.message_start_time, ci.chunk_start_offset, -1, ci))
        heapq.heapify(heap)
        while heap:
            _, offset, _, item = heapq.heappop(heap)
            if isinstance(item, Message):
                yield offset, _record(index.channels[item.channel_id], index.schemas, item)
                continue
            try:
                inner = self._chunk_at(item)
            except Exception as exc:
                problems.append(
                    _Problem(offset, f"damaged chunk, its messages are lost ({_why(exc)})")
                )
                continue
            for n, record in enumerate(inner):
                if isinstance(record, Message):
                    channel = index.channels.get(record.channel_id)
                    if channel is not None and _wanted(channel, record, wanted, start_ns, end_ns):
                        heapq.heappush(heap, (record.log_time, offset, n, record))

    def _chunk_at(self, ci: ChunkIndex) -> list[McapRecord]:
        return _chunk_records(self._chunk_record_at(ci))

    def _chunk_record_at(self, ci: ChunkIndex) -> Chunk:
        assert self._map is not None
        at, end = ci.chunk_start_offset, ci.chunk_start_offset + ci.chunk_length
        if end > self._size or self._map[at] != Opcode.CHUNK:
            raise InputError("the chunk index points at no chunk")
        chunk = Chunk.read(ReadDataStream(io.BytesIO(self._map[at + _RECORD_HEAD : end])))
        self._release(at, end)
        return chunk

    def _release(self, start: int, end: int) -> None:
        """Let go of the mapped pages of a chunk that was copied out: otherwise every page of
        the file read so far stays resident in this process (memory that grows with the log).
        The pages stay in the OS cache; reading them again maps them again."""
        if self._map is None or not hasattr(mmap, "MADV_DONTNEED"):
            return
        first = start - start % mmap.PAGESIZE
        with contextlib.suppress(OSError, ValueError):  # only an optimisation
            self._map.madvise(mmap.MADV_DONTNEED, first, end - first)

    def _summary_from_index(self, index: _Index) -> LogSummary:
        stats = index.statistics
        topics = []
        for channel_id, count in stats.channel_message_counts.items():
            channel = index.channels[channel_id]
            schema = index.schemas.get(channel.schema_id)
            topics.append(
                TopicSummary(
                    channel.topic, count, schema.name if schema else "", channel.message_encoding
                )
            )
        metadata: dict[str, str] = {}
        problem = None
        for mi in index.metadata_indexes:
            if mi.name == fmt.METADATA_NAME:
                found = self._metadata_at(mi)
                if found is None:  # said, not swallowed: the log's keys are missing
                    problem = (
                        f"byte {mi.offset}: the {fmt.METADATA_NAME!r} metadata record cannot be "
                        "read; its keys (source, mission, truth...) are missing"
                    )
                else:
                    metadata.update(found)
        empty = stats.message_count == 0
        return LogSummary(
            path=self.path,
            topics=tuple(sorted(topics, key=lambda t: t.topic)),
            message_count=stats.message_count,
            start_log_time_ns=None if empty else stats.message_start_time,
            end_log_time_ns=None if empty else stats.message_end_time,
            has_summary=True,
            metadata=MappingProxyType(metadata),
            problem=problem,
        )

    def _metadata_at(self, mi: MetadataIndex) -> dict[str, str] | None:
        """The metadata record the index points at; None when it is not one or is damaged."""
        assert self._map is not None
        try:
            if self._map[mi.offset] != Opcode.METADATA:
                return None
            body = self._map[mi.offset + _RECORD_HEAD : mi.offset + mi.length]
            return dict(Metadata.read(ReadDataStream(io.BytesIO(body))).metadata)
        except Exception:  # mcap's record parser raises bare errors on damaged bytes
            return None

    def _summary_from_scan(self) -> LogSummary:
        counts: dict[str, int] = {}
        kinds: dict[str, tuple[str, str]] = {}
        first: int | None = None
        last: int | None = None
        problems: list[_Problem] = []
        metadata: dict[str, str] = {}
        for _, record in self._scan(None, None, None, problems, metadata):
            counts[record.topic] = counts.get(record.topic, 0) + 1
            kinds.setdefault(record.topic, (record.schema_name, record.message_encoding))
            first = record.log_time_ns if first is None else min(first, record.log_time_ns)
            last = record.log_time_ns if last is None else max(last, record.log_time_ns)
        if self._index_problem is not None:
            problems.insert(0, self._index_problem)
        problem = None
        if problems:
            total = sum(counts.values())
            problem = str(
                LogFormatError(self.path, problems[0].offset, problems[0].reason, readable=total)
            )
        return LogSummary(
            path=self.path,
            topics=tuple(TopicSummary(t, counts[t], *kinds[t]) for t in sorted(counts)),
            message_count=sum(counts.values()),
            start_log_time_ns=first,
            end_log_time_ns=last,
            has_summary=False,
            metadata=MappingProxyType(metadata),
            problem=problem,
        )


class _Cursor:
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


_U64 = struct.Struct("<Q")
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_MESSAGE_HEAD_SIZE = _MESSAGE_HEAD.size


def _chunk_data(chunk: Chunk) -> bytes:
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


def _record_spans(data: bytes) -> Iterator[tuple[int, int, int]]:
    """(opcode, start of body, end) of each record in a chunk's data; ValueError where a
    record is cut short or a message record is too short to hold its header."""
    pos, size = 0, len(data)
    message = int(Opcode.MESSAGE)
    while pos < size:
        if pos + _RECORD_HEAD > size:
            raise ValueError(f"a record header at byte {pos} of the chunk is cut short")
        opcode = data[pos]
        body = pos + _RECORD_HEAD
        end = body + _U64.unpack_from(data, pos + 1)[0]
        if end > size:
            raise ValueError(f"a record at byte {pos} of the chunk runs past its end")
        if opcode == message and end - body < _MESSAGE_HEAD_SIZE:
            raise ValueError(f"a message record at byte {pos} of the chunk is too short")
        yield opcode, body, end
        pos = end


def _chunk_records(chunk: Chunk) -> list[McapRecord]:
    """The records in a chunk, as mcap's ``breakup_chunk(chunk, validate_crc=True)`` gives
    them, with message records parsed by one ``struct`` call each instead of a stream read
    per field (the replay's hot loop). Raises ValueError if the chunk is damaged."""
    data = _chunk_data(chunk)
    out: list[McapRecord] = []
    message, channel, schema = int(Opcode.MESSAGE), int(Opcode.CHANNEL), int(Opcode.SCHEMA)
    for opcode, body, end in _record_spans(data):
        if opcode == message:
            channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, body)
            out.append(
                Message(
                    channel_id=channel_id,
                    log_time=log_time,
                    data=data[body + _MESSAGE_HEAD_SIZE : end],
                    publish_time=publish_time,
                    sequence=sequence,
                )
            )
        elif opcode in (channel, schema):
            stream = ReadDataStream(io.BytesIO(data[body:end]))
            out.append(Channel.read(stream) if opcode == channel else Schema.read(stream))
    return out


def _chunk_payloads(
    chunk: Chunk, channel_ids: frozenset[int], start_ns: int | None, end_ns: int | None
) -> list[tuple[int, bytes]]:
    """(log time, data) of a chunk's messages on ``channel_ids`` in [start_ns, end_ns), in
    log-time order (ties in file order), without building a record object per message."""
    data = _chunk_data(chunk)
    out: list[tuple[int, bytes]] = []
    message = int(Opcode.MESSAGE)
    head = _MESSAGE_HEAD.unpack_from
    for opcode, body, end in _record_spans(data):
        if opcode != message:
            continue
        channel_id, _sequence, log_time, _publish = head(data, body)
        if channel_id not in channel_ids:
            continue
        if (start_ns is not None and log_time < start_ns) or (
            end_ns is not None and log_time >= end_ns
        ):
            continue
        out.append((log_time, data[body + _MESSAGE_HEAD_SIZE : end]))
    out.sort(key=_log_time)  # stable, and linear when already in order
    return out


def _log_time(item: tuple[int, bytes]) -> int:
    return item[0]


def _in_order_chunks(
    index: _Index, topic: str, start_ns: int | None, end_ns: int | None
) -> list[ChunkIndex] | None:
    """The chunks that may hold ``topic`` in the window, in file order, if each starts (in
    log time) no earlier than the one before it ends: the log-time merge of their messages
    is then their concatenation. None if they overlap (the merge is needed) or if a chunk
    has no message index to tell which topics it holds."""
    ids = {i for i, c in index.channels.items() if c.topic == topic}
    chunks = []
    for ci in index.chunk_indexes:
        if not _chunk_in_window(ci, start_ns, end_ns):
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


def _chunk_in_window(ci: ChunkIndex, start_ns: int | None, end_ns: int | None) -> bool:
    """Whether a chunk may hold messages with log times in [start_ns, end_ns)."""
    if start_ns is not None and ci.message_end_time < start_ns:
        return False
    return end_ns is None or ci.message_start_time < end_ns


def _chunk_offset(ci: ChunkIndex) -> int:
    return ci.chunk_start_offset


def _wanted(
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


def _record(channel: Channel, schemas: Mapping[int, Schema], message: Message) -> LogRecord:
    schema = schemas.get(channel.schema_id)
    return LogRecord(
        topic=channel.topic,
        log_time_ns=message.log_time,
        publish_time_ns=message.publish_time,
        data=bytes(message.data),
        message_encoding=channel.message_encoding,
        schema_name=schema.name if schema else "",
    )


def _parse_summary(section: bytes) -> _Index | None:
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
    return _Index(schemas, channels, statistics, chunk_indexes, metadata_indexes)


__all__ = ["LogReader", "LogRecord", "LogSummary", "TopicSummary"]
