"""Read the project's MCAP log, also when it was cut short or is damaged.

A finished file (valid footer and summary section, checked by its CRC) is read through
its chunk index, in log-time order. Any other file (the writer was killed, the disk
filled up, a copy is incomplete) is read from the start with mcap's stream reader, in
file order. Either way the reader yields every record it can read, goes on past a chunk
that fails its CRC, and at the end raises :class:`~uav_energy.errors.LogFormatError`
naming the file, the byte offset where reading stopped (or the first damaged chunk) and
how many records were read. It never raises mcap's or struct's exceptions.

The rooms: :mod:`~uav_energy.logfile.index` (the summary section and which chunks a query
needs), :mod:`~uav_energy.logfile.scan` (the reading from the start),
:mod:`~uav_energy.logfile.chunks` (a chunk's records), :mod:`~uav_energy.logfile.damage`
(what stopped a reading, in words) and :mod:`~uav_energy.logfile.summary` (the records
and the summary it yields). This module picks the indexed or the scanning read per file.
"""

from __future__ import annotations

import contextlib
import heapq
import io
import json
import mmap
import os
from collections.abc import Iterable, Iterator
from types import MappingProxyType, TracebackType
from typing import Any

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Chunk, ChunkIndex, McapRecord, Message, Metadata, MetadataIndex

from uav_energy.errors import InputError, LogFormatError
from uav_energy.logfile import format as fmt
from uav_energy.logfile.chunks import chunk_payloads, chunk_records, to_record, wanted_message
from uav_energy.logfile.damage import CUT, RECORD_HEAD, Problem, first_problem, why
from uav_energy.logfile.index import MAGIC_SIZE, Index, chunk_in_window, in_order_chunks, read_index
from uav_energy.logfile.scan import scan
from uav_energy.logfile.summary import LogRecord, LogSummary, TopicSummary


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
        self._index: Index | None = None
        self._index_problem: Problem | None = None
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
        chunks = None if index is None else in_order_chunks(index, fmt.RAW_TOPIC, start_ns, end_ns)
        if index is None or chunks is None:
            for _, record in self._records(fmt.RAW_TOPIC, start_ns, end_ns):
                yield record.log_time_ns, record.data
            return
        # chunks one after the other in log time: the merge is their concatenation
        ids = frozenset(i for i, c in index.channels.items() if c.topic == fmt.RAW_TOPIC)
        problems: list[Problem] = []
        count = 0
        for ci in chunks:
            try:
                payloads = chunk_payloads(self._chunk_record_at(ci), ids, start_ns, end_ns)
            except Exception as exc:
                problems.append(
                    Problem(
                        ci.chunk_start_offset, f"damaged chunk, its messages are lost ({why(exc)})"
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
                    f"a message on {record.topic} in the chunk here is not valid JSON ({why(exc)})",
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
        problems: list[Problem] = []
        count = 0
        messages = (
            self._indexed(index, wanted, start_ns, end_ns, problems)
            if index
            else scan(self._checked_map(), wanted, start_ns, end_ns, problems, {})
        )
        for item in messages:
            count += 1
            yield item
        self._raise_problems(problems, count)

    def _raise_problems(self, problems: list[Problem], readable: int) -> None:
        """At the end of a read: LogFormatError for the first problem met, if any."""
        if self._index_problem is not None:
            problems.insert(0, self._index_problem)
        error = first_problem(self.path, problems, readable)
        if error is not None:
            raise error

    def _checked_map(self) -> mmap.mmap:
        """The mapped file, once it is known to start with the MCAP magic."""
        if self._map is None:
            raise LogFormatError(
                self.path,
                0,
                "the file is empty: the writer never started, or was killed before its first flush",
                readable=0,
            )
        head = self._map[:MAGIC_SIZE]
        if head != fmt.MCAP_MAGIC:
            if len(head) < MAGIC_SIZE and fmt.MCAP_MAGIC.startswith(head):
                reason = f"the file ends inside the MCAP magic bytes: {CUT}"
            else:
                reason = (
                    f"not an MCAP file: it starts with {head.hex()} instead of the MCAP magic bytes"
                )
            raise LogFormatError(self.path, 0, reason, readable=0)
        return self._map

    # --- the summary section of a finished file ----------------------------------------

    def _read_index(self) -> Index | None:
        """The summary section if the footer and the summary's CRC are valid, else None."""
        if not self._index_read:
            self._index_read = True
            self._index, self._index_problem = read_index(self._checked_map())
        return self._index

    def _indexed(
        self,
        index: Index,
        wanted: frozenset[str] | None,
        start_ns: int | None,
        end_ns: int | None,
        problems: list[Problem],
    ) -> Iterator[tuple[int, LogRecord]]:
        """Messages in log-time order (ties in file order), one chunk in memory at a time
        per overlap: a chunk is opened when the merge reaches its first log time."""
        ids = (
            None if wanted is None else {i for i, c in index.channels.items() if c.topic in wanted}
        )
        heap: list[tuple[int, int, int, ChunkIndex | Message]] = []
        for ci in index.chunk_indexes:
            if not chunk_in_window(ci, start_ns, end_ns):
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
                yield offset, to_record(index.channels[item.channel_id], index.schemas, item)
                continue
            try:
                inner = self._chunk_at(item)
            except Exception as exc:
                problems.append(
                    Problem(offset, f"damaged chunk, its messages are lost ({why(exc)})")
                )
                continue
            for n, record in enumerate(inner):
                if isinstance(record, Message):
                    channel = index.channels.get(record.channel_id)
                    if channel is not None and wanted_message(
                        channel, record, wanted, start_ns, end_ns
                    ):
                        heapq.heappush(heap, (record.log_time, offset, n, record))

    def _chunk_at(self, ci: ChunkIndex) -> list[McapRecord]:
        return chunk_records(self._chunk_record_at(ci))

    def _chunk_record_at(self, ci: ChunkIndex) -> Chunk:
        assert self._map is not None
        at, end = ci.chunk_start_offset, ci.chunk_start_offset + ci.chunk_length
        if end > self._size or self._map[at] != Opcode.CHUNK:
            raise InputError("the chunk index points at no chunk")
        chunk = Chunk.read(ReadDataStream(io.BytesIO(self._map[at + RECORD_HEAD : end])))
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

    def _summary_from_index(self, index: Index) -> LogSummary:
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
            body = self._map[mi.offset + RECORD_HEAD : mi.offset + mi.length]
            return dict(Metadata.read(ReadDataStream(io.BytesIO(body))).metadata)
        except Exception:  # mcap's record parser raises bare errors on damaged bytes
            return None

    def _summary_from_scan(self) -> LogSummary:
        counts: dict[str, int] = {}
        kinds: dict[str, tuple[str, str]] = {}
        first: int | None = None
        last: int | None = None
        problems: list[Problem] = []
        metadata: dict[str, str] = {}
        for _, record in scan(self._checked_map(), None, None, None, problems, metadata):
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


__all__ = ["LogReader", "LogRecord", "LogSummary", "TopicSummary"]
