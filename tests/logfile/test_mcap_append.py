"""DirectAppend writes what mcap's Writer.add_message writes: the same file, byte for byte
(statistics, chunk times, message indexes, records), over several chunks and topics."""

from __future__ import annotations

import io

import pytest

from tests.logfile import T0_NS, FakeClock, Link
from uav_energy.logfile import LogWriter
from uav_energy.logfile.mcap_append import DirectAppend
from uav_energy.mavlink.dialect import mavlink

SCHEMA = {"type": "object"}


def _write(direct: bool, chunk_size_bytes: int, compression: str) -> bytes:
    out = io.BytesIO()
    link = Link()
    with LogWriter(
        out,
        source="test",
        clock=FakeClock(),
        chunk_size_bytes=chunk_size_bytes,
        compression=compression,
    ) as w:
        if not direct:
            w._direct = None
        else:
            assert w._direct is not None
        a = w.json_topic("/energy/a", "t.A", SCHEMA)
        b = w.json_topic("/energy/b", "t.B", SCHEMA)
        for i in range(400):
            t = T0_NS + 1000 * i
            # out of order now and then, as an input copy and an alert can be
            w.write_json_to(a, {"i": i, "x": i / 7}, t - (5000 if i % 37 == 0 else 0))
            w.write_mavlink(*link.frame(mavlink.MAVLink_heartbeat_message(2, 3, 81, i, 4, 3)), t)
            if i % 3 == 0:
                w.write_json_to(b, {"s": "x" * (i % 50)}, t, publish_time_ns=t + 1)
            if i == 200:
                w.write_json("/energy/late", "t.L", SCHEMA, {"first": True}, t)
    return out.getvalue()


@pytest.mark.parametrize("chunk_size_bytes", [512, 1 << 20])
@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_the_file_is_the_one_mcaps_add_message_writes(chunk_size_bytes, compression):
    direct = _write(True, chunk_size_bytes, compression)
    assert direct == _write(False, chunk_size_bytes, compression)
    assert len(direct) > 10_000


def test_an_mcap_laid_out_otherwise_gets_its_own_add_message():
    class Other:
        pass

    assert DirectAppend.of(Other()) is None
