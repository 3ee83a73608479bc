"""Write the project's MCAP log: raw MAVLink frames, decoded MAVLink as JSON, project topics.

The file is chunked and compressed (zstd by default; lz4 or none on request: both
codecs are dependencies of the ``mcap`` package itself). For crash safety the writer
closes the chunk in progress and flushes the file whenever ``flush_interval_s`` of
``clock`` time has passed since the last flush, checked on every write; after a SIGKILL
everything up to the last flush reads back with :class:`~uav_energy.logfile.reader.LogReader`.
A caller whose message stream can stall should call :meth:`LogWriter.flush` from its idle
tick as well. The writer is not thread-safe: one writer, one thread.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Callable, Mapping
from types import MappingProxyType, TracebackType
from typing import IO, Any, NamedTuple

import orjson
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType
from mcap.writer import Writer as McapWriter

from uav_energy import __version__
from uav_energy.errors import InputError, UavEnergyError
from uav_energy.logfile import format as fmt
from uav_energy.logfile.mcap_append import DirectAppend
from uav_energy.mavlink.json_codec import is_known, json_schema_for, message_to_dict, schema_name

_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
_MAX_TIME_NS = 2**64 - 1
_MAVLINK_MAGICS = (0xFD, 0xFE)  # MAVLink 2, MAVLink 1 start-of-frame bytes


def _timestamp(name: str, value: object) -> int:
    """A timestamp as given, if it is a non-negative int of at most 64 bits (ns)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(
            f"{name} must be an int of Unix-epoch nanoseconds, got {type(value).__name__} {value!r}",
            hint="convert seconds with int(t_s * 1e9), or use time.time_ns()",
        )
    if not 0 <= value <= _MAX_TIME_NS:
        raise InputError(f"{name} must be in [0, 2**64) ns, got {value}")
    return value


_ENCODER = json.JSONEncoder(separators=(",", ":"), allow_nan=False)  # one, not one per call
_ORJSON_OPTIONS = orjson.OPT_SERIALIZE_NUMPY


def _json_bytes(payload: Any) -> bytes:
    """Compact JSON (UTF-8); NaN and +-inf (not JSON) are written as null; a dataclass
    instance as the object of its fields, those whose names start with "_" left out
    (orjson's rule, kept on both paths).

    orjson writes the common payloads (dicts of numbers, strings, lists, tuples, numpy
    scalars, dataclass instances) about 20x faster than the standard library, with NaN/inf
    as null already; anything it declines (ints beyond 64 bits, str subclasses with
    surrogates...) goes through the standard encoder, which raises the TypeError/ValueError
    callers report."""
    try:
        return orjson.dumps(payload, option=_ORJSON_OPTIONS)
    except TypeError:
        pass
    return _ENCODER.encode(_plain(payload)).encode("ascii")


def _is_record(payload: object) -> bool:
    """A dataclass instance (not a dataclass itself)."""
    return dataclasses.is_dataclass(payload) and not isinstance(payload, type)


def _plain(value: Any) -> Any:
    """``value`` as the standard encoder can write it the way orjson does: non-finite
    floats as None, mappings as dicts, lists and tuples as lists, a dataclass instance as
    the dict of its fields in order (none whose name starts with "_")."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if _is_record(value):
        return {
            f.name: _plain(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if not f.name.startswith("_")
        }
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _is_json_object(payload: object) -> bool:
    """What write_json takes as a message: a mapping, or a dataclass instance (its fields)."""
    return type(payload) is dict or isinstance(payload, Mapping) or _is_record(payload)


def _check_json_topic(topic: object) -> None:
    if not isinstance(topic, str) or not topic:
        raise InputError(f"topic must be a non-empty string, got {topic!r}")
    if topic.startswith(fmt.MAVLINK_TOPIC_PREFIX):
        raise InputError(
            f"topic {topic!r}: {fmt.MAVLINK_TOPIC_PREFIX}* topics are written by write_mavlink only"
        )


def _checked_metadata(metadata: Mapping[str, str] | None) -> dict[str, str]:
    """``metadata`` as a dict of strings, none of the format's reserved keys."""
    extra = dict(metadata or {})
    bad = {k: v for k, v in extra.items() if not isinstance(k, str) or not isinstance(v, str)}
    if bad:
        raise InputError(f"log metadata keys and values must be strings, got {bad!r}")
    reserved = sorted(fmt.METADATA_RESERVED_KEYS & extra.keys())
    if reserved:
        raise InputError(f"log metadata keys {reserved} are reserved by the log format")
    return extra


class JsonTopic(NamedTuple):
    """A JSON topic of one :class:`LogWriter`, from :meth:`LogWriter.json_topic`."""

    name: str
    channel_id: int


class LogWriter:
    """Writes one log file; a context manager that finishes the file on every exit path.

    ``output`` is a path (the file is created, and closed by :meth:`finish`) or a binary
    stream (left open). ``source`` says what produced the log (e.g. ``"udp:14550"``,
    ``"sim"``); ``metadata`` adds string keys to the file's ``uav_energy`` metadata record.
    ``clock`` returns Unix-epoch nanoseconds; it stamps ``publish_time`` and paces the
    flushes. ``chunk_size_bytes`` bounds a chunk's uncompressed size.
    """

    def __init__(
        self,
        output: str | os.PathLike[str] | IO[bytes],
        *,
        source: str,
        metadata: Mapping[str, str] | None = None,
        flush_interval_s: float = 1.0,
        clock: Callable[[], int] = time.time_ns,
        compression: str = "zstd",
        chunk_size_bytes: int = 1024 * 1024,
    ) -> None:
        extra = _checked_metadata(metadata)
        if not isinstance(source, str) or not source:
            raise InputError(f"log source must be a non-empty string, got {source!r}")
        if not (isinstance(flush_interval_s, int | float) and 0 < flush_interval_s < math.inf):
            raise InputError(
                f"flush_interval_s must be a finite number > 0 s, got {flush_interval_s!r}"
            )
        if compression not in _COMPRESSION:
            raise InputError(f"compression must be one of {fmt.COMPRESSIONS}, got {compression!r}")
        if (
            isinstance(chunk_size_bytes, bool)
            or not isinstance(chunk_size_bytes, int)
            or chunk_size_bytes < 1
        ):
            raise InputError(f"chunk_size_bytes must be an int >= 1, got {chunk_size_bytes!r}")

        self._stream: IO[bytes]
        if isinstance(output, str | os.PathLike):
            self.name = os.fspath(output)
            self._stream = open(output, "wb")  # noqa: SIM115 - closed by finish()
            self._owns_stream = True
        else:
            self.name = str(getattr(output, "name", "<stream>"))
            self._stream = output
            self._owns_stream = False
        self._clock = clock
        self._flush_interval_ns = int(flush_interval_s * 1e9)
        self._finished = False
        self._channels: dict[str, tuple[int, str]] = {}  # topic -> (channel id, schema name)
        self._schemas: dict[tuple[str, bytes], int] = {}
        self._counts: dict[str, int] = {}
        try:
            self._mcap = McapWriter(
                self._stream,
                chunk_size=chunk_size_bytes,
                compression=_COMPRESSION[compression],
                enable_data_crcs=True,
            )
            self._mcap.start(profile="", library=f"uav-energy/{__version__} {LIBRARY_IDENTIFIER}")
            # mcap's statistics and chunk builder, to keep them consistent when a signal
            # interrupts a write (see _undo_counted_but_unwritten); None if mcap changes
            self._internals: tuple[Any, Any] = (
                getattr(self._mcap, "_Writer__statistics", None),
                getattr(self._mcap, "_Writer__chunk_builder", None),
            )
            self._direct = DirectAppend.of(self._mcap)  # mcap's add_message, faster
            self._mcap.add_metadata(
                fmt.METADATA_NAME,
                {
                    "format": fmt.FORMAT,
                    "format_version": fmt.FORMAT_VERSION,
                    "dialect": fmt.DIALECT,
                    "source": source,
                    **extra,
                },
            )
            self.flush()
        except BaseException:
            if self._owns_stream:
                self._stream.close()
            raise

    def add_metadata(self, metadata: Mapping[str, str]) -> None:
        """More string keys for the file's ``uav_energy`` metadata, learnt while writing
        (an import's vehicle identity): a further record of that name, which readers merge
        with the first (a key given twice: the later record's value)."""
        self._check_open()
        extra = _checked_metadata(metadata)
        if extra:
            self._mcap.add_metadata(fmt.METADATA_NAME, extra)

    # --- lifecycle ---------------------------------------------------------------------

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.finish()

    @property
    def finished(self) -> bool:
        """True once :meth:`finish` has run."""
        return self._finished

    def finish(self) -> None:
        """Write the summary and footer and close a file the writer opened. Idempotent."""
        if self._finished:
            return
        self._finished = True
        try:
            self._mcap.finish()
            self._stream.flush()
        finally:
            if self._owns_stream:
                self._stream.close()

    def flush(self) -> None:
        """Close the chunk in progress and flush the file, so a crash cannot lose it."""
        self._check_open()
        self._mcap.flush()  # the chunk in progress, written out (mcap >= 1.6)
        self._stream.flush()
        self._last_flush_ns = self._clock()

    @property
    def counts(self) -> Mapping[str, int]:
        """Messages written so far, per topic (read-only view)."""
        return MappingProxyType(self._counts)

    # --- writing -----------------------------------------------------------------------

    def write_mavlink(
        self,
        frame: bytes | bytearray | memoryview,
        msg: Any,
        log_time_ns: int,
        *,
        decoded: bool = True,
        publish_time_ns: int | None = None,
    ) -> None:
        """Log one MAVLink wire frame and, if ``decoded``, its message as JSON.

        ``msg`` is the pymavlink message parsed from ``frame`` (or None); a message the
        dialect does not define (unknown id, bad data) is logged as a raw frame only.
        ``log_time_ns`` is when the frame was received or sent, Unix-epoch ns.
        """
        self._check_open()
        log_time_ns = _timestamp("log_time_ns", log_time_ns)
        publish = self._publish_time(publish_time_ns)
        data = bytes(frame)
        if len(data) < 8 or data[0] not in _MAVLINK_MAGICS:
            raise InputError(
                f"not a MAVLink frame: {len(data)} bytes starting {data[:1].hex() or 'with nothing'}"
            )
        raw = self._channel(
            fmt.RAW_TOPIC,
            fmt.RAW_SCHEMA_NAME,
            fmt.RAW_SCHEMA_ENCODING,
            fmt.DIALECT.encode(),
            fmt.RAW_MESSAGE_ENCODING,
            {"dialect": fmt.DIALECT, "mavlink_version": fmt.MAVLINK_VERSION},
        )
        self._add(fmt.RAW_TOPIC, raw, log_time_ns, publish, data)
        if decoded and msg is not None and is_known(msg):
            topic = fmt.mavlink_topic(msg.get_type())
            channel = self._json_channel(topic, schema_name(msg.get_type()), type(msg))
            self._add(topic, channel, log_time_ns, publish, _json_bytes(message_to_dict(msg)))
        self._maybe_flush()

    def write_json(
        self,
        topic: str,
        schema_name: str,
        schema: Mapping[str, Any],
        payload: Mapping[str, Any] | Any,
        log_time_ns: int,
        *,
        publish_time_ns: int | None = None,
    ) -> None:
        """Log one JSON object on a project topic (predictions, truth, alerts, ...).

        ``schema`` is the topic's JSON Schema, stored once, on the topic's first message;
        one topic has one schema name. ``payload`` is a mapping or a dataclass instance
        (written as the object of its fields, tuples as arrays). NaN and +-inf in it are
        written as null.
        """
        self._check_open()
        log_time_ns = _timestamp("log_time_ns", log_time_ns)
        publish = self._publish_time(publish_time_ns)
        _check_json_topic(topic)
        if not isinstance(schema, Mapping) or not _is_json_object(payload):
            raise InputError(
                f"topic {topic!r}: schema and payload must be JSON objects (mappings; "
                "a payload may also be a dataclass instance)"
            )
        topic_id = self.json_topic(topic, schema_name, schema)
        self.write_json_to(topic_id, payload, log_time_ns, publish_time_ns=publish)

    def json_topic(self, topic: str, schema_name: str, schema: Mapping[str, Any]) -> JsonTopic:
        """The JSON topic (registered on first use) for :meth:`write_json_to`: a writer of
        many messages on a few topics checks and looks up each topic once."""
        self._check_open()
        _check_json_topic(topic)
        if not isinstance(schema, Mapping):
            raise InputError(f"topic {topic!r}: schema and payload must be JSON objects (mappings)")
        try:
            return JsonTopic(topic, self._json_channel(topic, schema_name, schema))
        except (TypeError, ValueError) as exc:
            raise InputError(f"topic {topic!r}: not representable as JSON: {exc}") from None

    def write_json_to(
        self,
        topic: JsonTopic,
        payload: Mapping[str, Any] | Any,
        log_time_ns: int,
        *,
        publish_time_ns: int | None = None,
    ) -> None:
        """:meth:`write_json` on a topic from :meth:`json_topic`."""
        self._check_open()
        log_time_ns = _timestamp("log_time_ns", log_time_ns)
        publish = self._publish_time(publish_time_ns)
        known = self._channels.get(topic.name)
        if known is None or known[0] != topic.channel_id:
            raise InputError(f"topic {topic.name!r}: not a JSON topic of this log's json_topic()")
        if not _is_json_object(payload):
            raise InputError(
                f"topic {topic.name!r}: schema and payload must be JSON objects (mappings; "
                "a payload may also be a dataclass instance)"
            )
        try:
            data = _json_bytes(payload)
        except (TypeError, ValueError) as exc:
            raise InputError(f"topic {topic.name!r}: not representable as JSON: {exc}") from None
        self._add(topic.name, topic.channel_id, log_time_ns, publish, data)
        self._maybe_flush()

    # --- internals ---------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._finished:
            raise UavEnergyError(f"log {self.name}: already finished; nothing more can be written")

    def _publish_time(self, publish_time_ns: int | None) -> int:
        if publish_time_ns is None:
            return _timestamp("clock()", self._clock())
        return _timestamp("publish_time_ns", publish_time_ns)

    def _json_channel(self, topic: str, name: str, schema: Mapping[str, Any] | type) -> int:
        known = self._channels.get(topic)
        if known is not None:
            if known[1] != name:
                raise InputError(f"topic {topic!r} has schema {known[1]!r}, not {name!r}")
            return known[0]
        schema_dict = json_schema_for(schema) if isinstance(schema, type) else schema
        data = json.dumps(schema_dict, separators=(",", ":"), allow_nan=False).encode()
        return self._channel(
            topic, name, fmt.JSON_SCHEMA_ENCODING, data, fmt.JSON_MESSAGE_ENCODING, {}
        )

    def _channel(
        self,
        topic: str,
        name: str,
        schema_encoding: str,
        schema_data: bytes,
        message_encoding: str,
        metadata: dict[str, str],
    ) -> int:
        known = self._channels.get(topic)
        if known is not None:
            return known[0]
        schema_id = self._schemas.get((name, schema_data))
        if schema_id is None:
            schema_id = self._mcap.register_schema(name, schema_encoding, schema_data)
            self._schemas[(name, schema_data)] = schema_id
        channel_id = self._mcap.register_channel(topic, message_encoding, schema_id, metadata)
        self._channels[topic] = (channel_id, name)
        return channel_id

    def _add(
        self, topic: str, channel_id: int, log_time_ns: int, publish_ns: int, data: bytes
    ) -> None:
        count = self._counts.get(topic, 0)
        if self._direct is not None:
            self._direct.append(channel_id, log_time_ns, publish_ns, data, count % 2**32)
            self._counts[topic] = count + 1
            return
        stats, chunk = self._internals
        before = (
            None
            if stats is None or chunk is None
            else (
                stats.message_count,
                stats.message_start_time,
                stats.message_end_time,
                stats.channel_message_counts.get(channel_id, 0),
                chunk.num_messages,
            )
        )
        try:
            self._mcap.add_message(
                channel_id, log_time_ns, data, publish_ns, sequence=count % 2**32
            )
        except BaseException:
            self._undo_counted_but_unwritten(channel_id, before)
            raise
        self._counts[topic] = count + 1

    def _undo_counted_but_unwritten(
        self, channel_id: int, before: tuple[int, int, int, int, int] | None
    ) -> None:
        """A signal handler that raises (SIGTERM -> SystemExit, Ctrl-C -> KeyboardInterrupt)
        can interrupt mcap's ``add_message`` after it counted the message in the file's
        statistics and before the message reached the chunk: the summary would then claim
        one message more than the file holds. Take the count back in that case."""
        stats, chunk = self._internals
        if before is None or stats is None or chunk is None:
            return
        count, start, end, on_channel, in_chunk = before
        if chunk.num_messages == in_chunk:  # the message did not reach the chunk
            stats.message_count = count
            stats.message_start_time, stats.message_end_time = start, end
            stats.channel_message_counts[channel_id] = on_channel

    def _maybe_flush(self) -> None:
        elapsed_ns = self._clock() - self._last_flush_ns
        if elapsed_ns >= self._flush_interval_ns or elapsed_ns < 0:  # < 0: the clock stepped back
            self.flush()


__all__ = ["LogWriter"]
