"""The project's MCAP log format: :class:`LogWriter`, :class:`LogReader` (``docs/log_format.md``)."""

from uav_energy.logfile.reader import LogReader, LogRecord, LogSummary, TopicSummary
from uav_energy.logfile.writer import LogWriter

__all__ = ["LogReader", "LogRecord", "LogSummary", "LogWriter", "TopicSummary"]
