"""Crash safety: what a killed writer leaves behind reads back up to its last flush."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from tests.cli_guard import GuardedProcess
from tests.logfile import T0_NS, FakeClock, Link
from uav_energy.errors import LogFormatError
from uav_energy.logfile import LogReader, LogWriter
from uav_energy.mavlink.dialect import mavlink

posix_only = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")


def _read(path):
    got = []
    with LogReader(path) as reader:
        try:
            for r in reader.records():
                got.append(r)
        except LogFormatError as exc:
            return got, exc
    return got, None


def test_every_message_up_to_the_last_flush_survives_a_kill(tmp_path):
    """A fake clock advances 0.3 s per write, so the writer flushes every fourth write;
    the file's bytes are taken while the writer is still open, as SIGKILL would leave them."""
    path = tmp_path / "live.mcap"
    clock = FakeClock()
    link = Link()
    w = LogWriter(path, source="test", clock=clock, flush_interval_s=1.0)
    flushed_at = []  # total messages on disk after each write, as seen from outside
    size = path.stat().st_size
    for i in range(30):
        clock.advance(0.3)
        msg = mavlink.MAVLink_global_position_int_message(i, i, i, i, i, 0, 0, 0, 0)
        w.write_mavlink(*link.frame(msg), T0_NS + i * 300_000_000)
        if path.stat().st_size != size:
            size = path.stat().st_size
            flushed_at.append(sum(w.counts.values()))
    killed = path.read_bytes()
    w.finish()
    assert flushed_at == [8 * k for k in range(1, 8)]  # every 4th write: raw + JSON each
    crashed = tmp_path / "crashed.mcap"
    crashed.write_bytes(killed)
    got, error = _read(crashed)
    assert len(got) == flushed_at[-1] == 56
    assert [r.log_time_ns for r in got if r.topic == "/mavlink/raw"] == [
        T0_NS + i * 300_000_000 for i in range(28)
    ]
    assert error is not None and "without the MCAP footer" in error.reason
    assert error.offset == len(killed) and error.readable == 56


def test_an_explicit_flush_makes_everything_so_far_recoverable(tmp_path):
    path = tmp_path / "live.mcap"
    link = Link()
    with LogWriter(path, source="test", clock=FakeClock()) as w:
        for i in range(5):
            w.write_mavlink(
                *link.frame(mavlink.MAVLink_heartbeat_message(2, 3, 81, i, 4, 3)), T0_NS + i
            )
        before = path.read_bytes()
        w.flush()
        after = path.read_bytes()
    for content, expected in ((before, 0), (after, 10)):
        (tmp_path / "copy.mcap").write_bytes(content)
        got, error = _read(tmp_path / "copy.mcap")
        assert len(got) == expected and error is not None


def test_a_clock_that_steps_back_still_flushes(tmp_path):
    path = tmp_path / "live.mcap"
    clock = FakeClock()
    link = Link()
    with LogWriter(path, source="test", clock=clock) as w:
        size = path.stat().st_size
        clock.advance(-3600)  # NTP stepped the wall clock back an hour
        w.write_mavlink(*link.frame(mavlink.MAVLink_heartbeat_message(2, 3, 81, 0, 4, 3)), T0_NS)
        assert path.stat().st_size > size


CHILD = textwrap.dedent(
    """
    import signal, sys, time
    from uav_energy.logfile import LogWriter
    from uav_energy.mavlink.dialect import mavlink

    path, mode = sys.argv[1], sys.argv[2]
    if mode == "sigterm":
        signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    if mode == "sigint":
        # Python leaves SIGINT ignored when it starts with it ignored (a background job of
        # a non-interactive shell): Ctrl-C must raise here whatever the test was started from
        signal.signal(signal.SIGINT, signal.default_int_handler)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    parser = mavlink.MAVLink(None)
    with LogWriter(path, source="test:child", flush_interval_s=0.2) as w:
        i = 0
        while True:
            msg = mavlink.MAVLink_global_position_int_message(i % 2**32, i, i, i, i, 0, 0, 0, 0)
            frame = msg.pack(mav)
            mav.seq = (mav.seq + 1) % 256
            w.write_mavlink(frame, parser.parse_char(frame), time.time_ns())
            if i == 0:
                print("writing", flush=True)
            i += 1
            time.sleep(0.002)
    """
)


def _child(path, mode):
    proc = GuardedProcess(  # the input-hash guard: the child is handed no input, only its output
        [sys.executable, "-c", CHILD, str(path), mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    line = proc.stdout.readline()  # blocks until the child writes, or exits
    if line.strip() != "writing":
        proc.kill()
        pytest.fail(f"child did not start: {proc.communicate()[1]}")
    time.sleep(1.0)
    return proc


@posix_only
def test_a_sigkilled_writer_leaves_a_readable_prefix_and_a_clear_error(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = _child(path, "sigkill")
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    got, error = _read(path)
    assert len(got) > 100  # ~1 s at ~400 records/s, less the last < 0.2 s
    assert error is not None and str(path) in str(error)
    assert "without the MCAP footer" in error.reason or "cut short" in error.reason
    with LogReader(path) as reader:
        summary = reader.summary()
    assert not summary.has_summary and summary.message_count == len(got)
    assert summary.metadata["source"] == "test:child"
    now = time.time_ns()
    assert now - 30_000_000_000 < got[0].log_time_ns <= got[-1].log_time_ns < now


@posix_only
@pytest.mark.parametrize(
    ("mode", "sig"),
    [("sigterm", signal.SIGTERM), ("sigint", signal.SIGINT)],
    ids=["SIGTERM", "SIGINT"],
)
def test_a_signal_turned_into_an_exception_lets_the_with_block_finish_the_file(tmp_path, mode, sig):
    path = tmp_path / f"{mode}.mcap"
    proc = _child(path, mode)
    os.kill(proc.pid, sig)
    try:
        _, stderr = proc.communicate(timeout=10)
    finally:
        proc.kill()  # a child that did not stop must not go on writing after the test
    expected = "KeyboardInterrupt" if sig == signal.SIGINT else None
    if expected:
        assert expected in stderr
    else:
        assert proc.returncode == 128 + signal.SIGTERM, stderr
    got, error = _read(path)
    assert error is None and len(got) > 10  # ~1 s of writing; fewer when the machine is loaded
    with LogReader(path) as reader:
        summary = reader.summary()
    assert summary.has_summary and summary.problem is None
    assert summary.message_count == len(got)


def test_a_write_interrupted_inside_mcap_leaves_a_summary_that_matches_the_messages(tmp_path):
    # mcap counts a message in its statistics before the message reaches the chunk; a
    # signal handler raising in between (SIGTERM, Ctrl-C) must not leave a summary that
    # claims one message more than the file holds (seen once in a fresh-clone run)
    path = tmp_path / "interrupted.mcap"
    link = Link()
    with pytest.raises(KeyboardInterrupt), LogWriter(path, source="test", clock=FakeClock()) as w:
        for i in range(5):
            w.write_mavlink(
                *link.frame(mavlink.MAVLink_heartbeat_message(2, 3, 81, i, 4, 3)), T0_NS + i
            )
        w._direct = None  # mcap's own add_message (the path without DirectAppend)
        builder = w._internals[1]
        real = builder.add_message

        def interrupted(message):  # the signal lands after the statistics were updated
            builder.add_message = real
            raise KeyboardInterrupt

        builder.add_message = interrupted
        w.write_mavlink(
            *link.frame(mavlink.MAVLink_heartbeat_message(2, 3, 81, 9, 4, 3)), T0_NS + 9
        )
    got, error = _read(path)
    assert error is None and len(got) == 10  # 5 frames, each raw + JSON
    with LogReader(path) as reader:
        summary = reader.summary()
    assert summary.has_summary and summary.message_count == len(got)
    assert summary.end_log_time_ns == T0_NS + 4


class _InterruptedBuffer(io.BytesIO):
    """A chunk buffer whose ``write`` number ``at`` raises KeyboardInterrupt (a signal)."""

    def __init__(self, content: bytes, at: int) -> None:
        super().__init__()
        super().write(content)
        self.writes, self.at = 0, at

    def write(self, b):  # type: ignore[override]
        self.writes += 1
        if self.writes == self.at:
            raise KeyboardInterrupt
        return super().write(b)


@pytest.mark.parametrize("at", [1, 2], ids=["in the record head", "in the payload"])
def test_a_write_interrupted_inside_the_direct_append_leaves_the_file_as_before_it(tmp_path, at):
    """DirectAppend (mcap's add_message, faster): a signal raising part way through a
    message takes back its counts, its index entry and its bytes; the file reads back with
    the messages before it and a summary that matches them."""
    path = tmp_path / "interrupted.mcap"
    link = Link()
    with pytest.raises(KeyboardInterrupt), LogWriter(path, source="test", clock=FakeClock()) as w:
        for i in range(5):
            w.write_mavlink(
                *link.frame(mavlink.MAVLink_heartbeat_message(2, 3, 81, i, 4, 3)), T0_NS + i
            )
        assert w._direct is not None
        record_writer = w._direct.chunk.record_writer
        record_writer._buffer = _InterruptedBuffer(record_writer._buffer.getvalue(), at)
        w.write_mavlink(
            *link.frame(mavlink.MAVLink_heartbeat_message(2, 3, 81, 9, 4, 3)), T0_NS + 9
        )
    got, error = _read(path)
    assert error is None and len(got) == 10  # 5 frames, each raw + JSON
    with LogReader(path) as reader:
        summary = reader.summary()
    assert summary.has_summary and summary.message_count == len(got)
    assert summary.end_log_time_ns == T0_NS + 4
