"""A message into an mcap ``Writer``'s open chunk, as its ``add_message`` puts it, faster.

``Writer.add_message`` (mcap 1.6) builds a ``Message`` record object and writes it field by
field through six ``struct.pack`` calls and two seeks; for the export's three small JSON
records per prediction that is about half of their cost. :class:`DirectAppend` does the same
bookkeeping on the same objects (the file's statistics, the chunk's times and message index)
and packs the record in one call: the file is the same, byte for byte (a test writes one
both ways; the golden export pins it). It is used only when the writer is laid out as the
mcap it was written against; else :meth:`DirectAppend.of` says None and the writer calls
``add_message``.
"""

from __future__ import annotations

import io
import struct
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mcap.opcode import Opcode
from mcap.records import MessageIndex

# a Message record: opcode, record length, channel id, sequence, log time, publish time
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE_FIELDS_BYTES = 22  # channel id 2, sequence 4, log time 8, publish time 8


@dataclass(frozen=True)
class DirectAppend:
    """mcap's statistics, chunk builder and chunk-closing check of one ``Writer``."""

    stats: Any
    chunk: Any
    maybe_finalize: Callable[[], None]
    chunk_size_bytes: int  # the writer closes the chunk once it holds more than this

    @classmethod
    def of(cls, writer: Any) -> DirectAppend | None:
        """The writer's internals (name-mangled attributes of mcap 1.6's ``Writer``, a
        ``ChunkBuilder`` writing into a ``BytesIO``), or None if they are not there (an
        unchunked writer, another mcap)."""
        stats = getattr(writer, "_Writer__statistics", None)
        chunk = getattr(writer, "_Writer__chunk_builder", None)
        maybe_finalize = getattr(writer, "_Writer__maybe_finalize_chunk", None)
        chunk_size = getattr(writer, "_Writer__chunk_size", None)
        if (
            chunk is None
            or not isinstance(chunk_size, int)
            or not callable(maybe_finalize)
            or not isinstance(
                getattr(getattr(chunk, "record_writer", None), "_buffer", None), io.BytesIO
            )
            or not isinstance(getattr(stats, "channel_message_counts", None), defaultdict)
            or not all(
                hasattr(stats, a)
                for a in ("message_count", "message_start_time", "message_end_time")
            )
            or not all(
                hasattr(chunk, a)
                for a in (
                    "num_messages",
                    "message_start_time",
                    "message_end_time",
                    "message_indices",
                )
            )
        ):
            return None
        return cls(stats, chunk, maybe_finalize, chunk_size)

    def append(
        self, channel_id: int, log_time_ns: int, publish_ns: int, data: bytes, sequence: int
    ) -> None:
        """``Writer.add_message(channel_id, log_time_ns, data, publish_ns, sequence)``. A
        signal that raises part way (SIGTERM, Ctrl-C) leaves everything as it was before the
        message: the file never counts or indexes a message it does not hold."""
        stats, chunk = self.stats, self.chunk
        buf = chunk.record_writer._buffer  # a new BytesIO after each chunk
        pos = buf.tell()
        index = chunk.message_indices.get(channel_id)
        in_index = -1 if index is None else len(index.records)
        before = (
            stats.message_count,
            stats.message_start_time,
            stats.message_end_time,
            chunk.num_messages,
            chunk.message_start_time,
            chunk.message_end_time,
        )
        on_channel = stats.channel_message_counts.get(channel_id)
        try:
            # the file's statistics, then the chunk's, in add_message's order and arithmetic
            if stats.message_count == 0:
                stats.message_start_time = log_time_ns
            else:
                stats.message_start_time = min(log_time_ns, stats.message_start_time)
            stats.message_end_time = max(log_time_ns, stats.message_end_time)
            stats.channel_message_counts[channel_id] += 1
            stats.message_count += 1
            if chunk.num_messages == 0:
                chunk.message_start_time = log_time_ns
            else:
                chunk.message_start_time = min(chunk.message_start_time, log_time_ns)
            chunk.message_end_time = max(chunk.message_end_time, log_time_ns)
            if index is None:
                index = chunk.message_indices[channel_id] = MessageIndex(
                    channel_id=channel_id, records=[]
                )
            index.records.append((log_time_ns, pos))
            chunk.num_messages += 1
            buf.write(
                _MESSAGE_HEAD.pack(
                    Opcode.MESSAGE,
                    _MESSAGE_FIELDS_BYTES + len(data),
                    channel_id,
                    sequence,
                    log_time_ns,
                    publish_ns,
                )
            )
            buf.write(data)
        except BaseException:
            self._undo(channel_id, before, on_channel, in_index, pos)
            raise
        if buf.tell() > self.chunk_size_bytes:  # __maybe_finalize_chunk's own test, inline
            self.maybe_finalize()

    def _undo(
        self,
        channel_id: int,
        before: tuple[int, int, int, int, int, int],
        on_channel: int | None,
        in_index: int,
        pos: int,
    ) -> None:
        stats, chunk = self.stats, self.chunk
        (
            stats.message_count,
            stats.message_start_time,
            stats.message_end_time,
            chunk.num_messages,
            chunk.message_start_time,
            chunk.message_end_time,
        ) = before
        if on_channel is None:
            stats.channel_message_counts.pop(channel_id, None)
        else:
            stats.channel_message_counts[channel_id] = on_channel
        if in_index < 0:
            chunk.message_indices.pop(channel_id, None)
        else:
            del chunk.message_indices[channel_id].records[in_index:]
        buf = chunk.record_writer._buffer
        buf.seek(pos)
        buf.truncate()


__all__ = ["DirectAppend"]
