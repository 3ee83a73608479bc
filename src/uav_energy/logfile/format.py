"""The names and constants of the project's MCAP log format (``docs/log_format.md``).

Plain data only: the writer and the reader both take their topic, encoding and
metadata names from here, so the two cannot drift apart.
"""

from __future__ import annotations

FORMAT = "uav-energy-log"
FORMAT_VERSION = "1"
METADATA_NAME = "uav_energy"  # name of the MCAP metadata record describing the file
METADATA_RESERVED_KEYS = frozenset({"format", "format_version", "dialect", "source"})

# The dialect a reader needs to decode the raw frames. It must equal
# uav_energy.mavlink.dialect.DIALECT (a test checks); it is repeated here so that reading
# a log does not import pymavlink.
DIALECT = "ardupilotmega"
MAVLINK_VERSION = "2"

# Raw MAVLink: one channel, each message is one wire frame (MAVLink 1 or 2, signature included).
RAW_TOPIC = "/mavlink/raw"
RAW_MESSAGE_ENCODING = "mavlink2"
RAW_SCHEMA_NAME = "mavlink.frame"
RAW_SCHEMA_ENCODING = "mavlink-dialect"

# Decoded MAVLink and project topics: JSON objects with a JSON Schema.
MAVLINK_TOPIC_PREFIX = "/mavlink/"
JSON_MESSAGE_ENCODING = "json"
JSON_SCHEMA_ENCODING = "jsonschema"

MCAP_MAGIC = b"\x89MCAP0\r\n"
COMPRESSIONS = ("zstd", "lz4", "none")


def mavlink_topic(msgname: str) -> str:
    """The decoded topic of a MAVLink message type, e.g. ``/mavlink/ESC_TELEMETRY_1_TO_4``."""
    return f"{MAVLINK_TOPIC_PREFIX}{msgname}"
