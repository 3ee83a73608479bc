"""What a log holds and what reading it gives: the records the reader yields and the
summary of a file (its topics, counts, time span, metadata and what stopped a reading)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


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
