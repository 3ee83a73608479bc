"""A MAVLink link over pymavlink's transports, with the project's errors and counters.

pymavlink's ``mavutil`` swallows socket errors, picks dialects from the environment and
returns None on timeouts; here a :class:`Link` has an explicit dialect (ardupilotmega,
MAVLink 2), loopback-only addresses unless the caller allows others, counted (never
raised) garbage on input, optional MAVLink 2 signing, and frames as bytes so that callers
can record exactly what crossed the wire.

Connection strings are pymavlink's: ``udpout:HOST:PORT`` (send to a listener, as an
autopilot sends to 14550), ``udpin:HOST:PORT`` (bind and learn the peer), ``tcp:HOST:PORT``,
``tcpin:HOST:PORT``, or a serial device path.
"""

from __future__ import annotations

import collections
import contextlib
import hashlib
import ipaddress
import os
import re
import select
import socket
import stat
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from pymavlink import mavutil

from uav_energy.errors import InputError, UavEnergyError
from uav_energy.mavlink.dialect import DIALECT, mavlink
from uav_energy.mavlink.fastpath import decode_frame

NETWORK_SCHEMES = ("udpout", "udpin", "udp", "udpbcast", "tcp", "tcpin")
RECEIVE_BUFFER_BYTES = 8 * 1024 * 1024
RECEIVE_QUEUE_DATAGRAMS = 1_000_000
"""Datagrams the background receiver holds for ``poll`` (~100 s at 10,000 frames/s)."""


class LinkError(UavEnergyError):
    """A link could not be opened (bad connection string, address refused, port in use)."""

    exit_code = 4


def parse_endpoint(url: str) -> tuple[str, str, int] | None:
    """(scheme, host, port) of a network connection string; None for a serial device."""
    parts = url.split(":")
    if parts[0] not in NETWORK_SCHEMES:
        return None
    if len(parts) != 3:
        raise LinkError(
            f"connection string {url!r} must be SCHEME:HOST:PORT, e.g. udpout:127.0.0.1:14550"
        )
    scheme, host, port_s = parts
    try:
        port = int(port_s)
    except ValueError:
        raise LinkError(f"connection string {url!r}: port {port_s!r} is not a number") from None
    if not 0 <= port <= 65535:
        raise LinkError(f"connection string {url!r}: port {port} is outside 0..65535")
    return scheme, host, port


def is_loopback(host: str) -> bool:
    if host in ("localhost", ""):
        return host == "localhost"
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        try:
            return ipaddress.ip_address(socket.gethostbyname(host)).is_loopback
        except OSError:
            return False


def check_connection(url: str) -> None:
    """A link is a network endpoint (SCHEME:HOST:PORT) or a serial device (``/dev/ttyACM0``,
    ``COM3``, optionally ``,BAUD``), nothing else: pymavlink's own rules would open a file
    as a log (or a log to write, replacing it), run an executable, or guess UDP."""
    if parse_endpoint(url) is not None:
        return
    device, _, baud = url.partition(",")
    if baud and not baud.isdigit():
        raise LinkError(f"connection string {url!r}: baud rate {baud!r} is not a number")
    if re.fullmatch(r"COM\d+", device):
        return
    try:
        mode = os.stat(device).st_mode
    except (OSError, ValueError):
        mode = None
    if mode is None or not stat.S_ISCHR(mode):
        raise LinkError(
            f"connection string {url!r}: not SCHEME:HOST:PORT ({', '.join(NETWORK_SCHEMES)}) "
            "nor a serial device",
            hint="e.g. udpin:127.0.0.1:14550 or /dev/ttyACM0,57600; to read a log file, use "
            "`uav-energy replay FILE`",
        )


def check_address(url: str, allow_remote: bool) -> None:
    """Listeners bind and senders send to loopback unless the user names another address."""
    check_connection(url)
    ep = parse_endpoint(url)
    if ep is None or allow_remote:
        return
    _, host, _ = ep
    if not is_loopback(host):
        raise LinkError(
            f"{url!r} is not a loopback address; pass --allow-remote to bind or send to {host!r}",
            hint="by default uav-energy only talks to 127.0.0.1",
        )


def signing_key_from(text: str) -> bytes:
    """A 32-byte MAVLink 2 signing key from 64 hex digits, or the SHA-256 of a passphrase
    (the same derivation as MAVProxy's ``signing setup PASSPHRASE``)."""
    t = text.strip()
    if len(t) == 64:
        try:
            return bytes.fromhex(t)
        except ValueError:
            pass
    if not t:
        raise InputError("signing key is empty; give 64 hex digits or a passphrase")
    return hashlib.sha256(t.encode("utf-8")).digest()


def guard_stream_timestamps(mav: Any) -> None:
    """pymavlink 2.4.50's check_signature stores a stream's timestamp *before* it checks the
    signature, so one forged frame with a far-future timestamp makes every genuine frame of
    that stream "old" from then on (a denial of service). Keep the stored timestamp only
    when the signature verified."""
    original = mav.check_signature

    def checked(msgbuf: Any, src_system: int, src_component: int) -> bool:
        key = (msgbuf[-13], src_system, src_component)
        stamps = mav.signing.stream_timestamps
        had, before = key in stamps, stamps.get(key)
        ok = bool(original(msgbuf, src_system, src_component))
        if not ok:
            if had:
                stamps[key] = before
            else:
                stamps.pop(key, None)
        return ok

    mav.check_signature = checked


@dataclass
class LinkStats:
    frames_in: int = 0
    bytes_in: int = 0
    datagrams_in: int = 0
    """Reads that returned data: datagrams on UDP, chunks of the stream on TCP or serial.
    With ``frames_in`` 0, what arrived was not MAVLink this link could accept."""
    frames_out: int = 0
    bytes_out: int = 0
    bad_data: int = 0
    """Garbage, truncated frames, wrong CRC, unknown message ids."""
    bad_signature: int = 0
    """Unsigned or wrongly signed frames rejected while signing is required."""
    write_errors: int = 0
    dropped: int = 0
    """Datagrams lost because the background receiver's queue was full (poll not called)."""
    os_dropped: int | None = None
    """Datagrams the operating system dropped before the receiver read them (its socket
    buffer was full), as of the last :meth:`Link.count_os_drops`; None where the system
    does not tell (not Linux, not UDP)."""
    reasons: dict[str, int] = field(default_factory=dict)


SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)  # Linux's value; Python lacks the name
FORCED_RECEIVE_BUFFER_BYTES = 64 * 1024 * 1024
"""Where the process may (CAP_NET_ADMIN: root, a ground-station service), a buffer that
holds ~5 s of a 10,000 frame/s burst: the time a busy interpreter (a dashboard rendering, a
garbage collection) can keep the receiver thread from the socket."""


def _enlarge_receive_buffer(sock: socket.socket) -> None:
    """Bursts of small datagrams overflow the default ~200 kB buffer (~270 frames): ask for
    8 MB (capped by net.core.rmem_max), and where the system allows it, force 64 MB past
    that cap. What the kernel still drops is counted (:func:`udp_receive_drops`)."""
    with contextlib.suppress(OSError):
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, FORCED_RECEIVE_BUFFER_BYTES)


def udp_receive_drops(sock: socket.socket) -> int | None:
    """Datagrams the kernel dropped on ``sock`` because its receive buffer was full, from
    /proc/net/udp (Linux); None where that is not known."""
    table = "/proc/net/udp6" if sock.family == socket.AF_INET6 else "/proc/net/udp"
    try:
        with open(table, encoding="ascii") as f:
            lines = f.readlines()[1:]
    except OSError:
        return None
    inode = os.fstat(sock.fileno()).st_ino
    for line in lines:
        fields = line.split()
        # sl local_address rem_address st tx:rx tr:when retrnsmt uid timeout inode ref ptr drops
        if len(fields) >= 13 and fields[9] == str(inode):
            return int(fields[12])
    return None


@dataclass(frozen=True)
class Received:
    frame: bytes
    msg: mavlink.MAVLink_message
    time_s: float
    """Wall clock (time.time()) when read."""


class Link:
    """One MAVLink endpoint. ``send``/``write`` never raise on a dead peer (counted);
    ``poll`` never raises on bad input (counted)."""

    def __init__(
        self,
        url: str,
        *,
        source_system: int,
        source_component: int,
        allow_remote: bool = False,
        signing_key: bytes | None = None,
        sign_outgoing: bool = True,
        accept_unsigned: bool = False,
        background_receive: bool = False,
    ) -> None:
        """``background_receive`` (datagram links only): a thread drains the socket as
        datagrams arrive and ``poll`` takes them from its queue. Without it the kernel's
        receive buffer (a few thousand small datagrams) is all that holds a burst while the
        caller is busy, e.g. sharing the interpreter with a dashboard; with it the thread
        gets the interpreter every few milliseconds and nothing is dropped."""
        check_address(url, allow_remote)
        try:
            self.conn = mavutil.mavlink_connection(
                url,
                source_system=source_system,
                source_component=source_component,
                dialect=DIALECT,
                autoreconnect=True,
            )
        except (OSError, ValueError) as err:
            raise LinkError(f"cannot open {url!r}: {err}") from None
        self.url = url
        ep = parse_endpoint(url)
        self.datagrams = ep is not None and ep[0].startswith("udp")
        if self.datagrams:
            _enlarge_receive_buffer(self.conn.port)
        self.mav = self.conn.mav
        self.mav.robust_parsing = True
        self.stats = LinkStats()
        self.signing = signing_key is not None
        if signing_key is not None:
            if len(signing_key) != 32:
                raise InputError("a MAVLink 2 signing key has 32 bytes")
            allow = (lambda _mav, _msgid: True) if accept_unsigned else None
            self.conn.setup_signing(
                signing_key, sign_outgoing=sign_outgoing, allow_unsigned_callback=allow
            )
            guard_stream_timestamps(self.mav)
        self._queue: collections.deque[tuple[Any, float]] | None = None
        self._receiver: threading.Thread | None = None
        self._closing = threading.Event()
        if background_receive and self.datagrams:
            self._queue = collections.deque()
            self._receiver = threading.Thread(
                target=self._receive_loop, name=f"mavlink receive {url}", daemon=True
            )
            self._receiver.start()

    def pack(self, msg: mavlink.MAVLink_message) -> bytes:
        """The wire frame for ``msg`` (sequence number and signature applied)."""
        return bytes(msg.pack(self.mav))

    def write(self, frame: bytes) -> None:
        try:
            self.conn.write(frame)
        except OSError:
            self.stats.write_errors += 1
            return
        self.stats.frames_out += 1
        self.stats.bytes_out += len(frame)

    def send(self, msg: mavlink.MAVLink_message) -> bytes:
        frame = self.pack(msg)
        self.write(frame)
        return frame

    def _count_bad(self, reason: str) -> None:
        key = reason.split(":")[0][:40] or "bad data"
        self.stats.reasons[key] = self.stats.reasons.get(key, 0) + 1
        if "signature" in reason.lower() or "unsigned" in reason.lower():
            self.stats.bad_signature += 1
        else:
            self.stats.bad_data += 1

    def _receive_loop(self) -> None:
        """The background receiver: wait for the socket, then read all that is there."""
        queue = self._queue
        assert queue is not None
        sock = self.conn.port
        while not self._closing.is_set():
            try:
                ready, _, _ = select.select([sock], [], [], 0.05)
            except (OSError, ValueError):
                return  # the socket was closed
            if not ready:
                continue
            while True:
                try:
                    data = self.conn.recv()
                except OSError:
                    break
                if not data:
                    break
                if len(queue) >= RECEIVE_QUEUE_DATAGRAMS:
                    self.stats.dropped += 1
                    continue
                queue.append((data, time.time()))

    def _next_datagram(self) -> tuple[Any, float] | None:
        if self._queue is not None:
            return self._queue.popleft() if self._queue else None
        try:
            data = self.conn.recv()
        except OSError:
            return None
        return (data, time.time()) if data else None

    def poll(self, max_reads: int = 1000) -> list[Received]:
        """Everything that arrived since the last poll (up to ``max_reads`` reads),
        decoded; garbage is counted."""
        out: list[Received] = []
        for _ in range(max_reads):
            got = self._next_datagram()
            if got is None:
                break
            data, now = got
            self.stats.datagrams_in += 1
            self.stats.bytes_in += len(data)
            if self.datagrams and self.mav.signing.secret_key is None:
                frame = bytes(data) if isinstance(data, bytearray | bytes) else None
                m = decode_frame(frame) if frame is not None else None
                if m is not None:  # one whole unsigned frame (see .fastpath); else pymavlink
                    self.stats.frames_in += 1
                    out.append(Received(frame, m, now))  # type: ignore[arg-type]
                    continue
            try:
                msgs = self.mav.parse_buffer(
                    bytes(data) if isinstance(data, bytearray | bytes) else data.encode("latin-1")
                )
            except Exception as err:  # pymavlink raises bare MAVError/struct errors
                self._count_bad(str(err))
                continue
            for m in msgs or []:
                if m.get_type() == "BAD_DATA":
                    self._count_bad(getattr(m, "reason", "bad data"))
                    continue
                if m.get_msgId() < 0:  # pymavlink's MAVLink_unknown: an id the dialect lacks
                    self._count_bad("unknown message id")
                    continue
                self.stats.frames_in += 1
                out.append(Received(bytes(m.get_msgbuf()), m, now))
            if self.datagrams:
                self._drop_partial()
        return out

    def _drop_partial(self) -> None:
        """A datagram holds whole frames: bytes left over are a truncated frame, not the
        start of the next datagram (pymavlink's stream parser would glue them on)."""
        mav = self.mav
        if len(mav.buf) - mav.buf_index > 0:
            self._count_bad("truncated frame")
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2

    def count_os_drops(self) -> int | None:
        """Refresh and return :attr:`LinkStats.os_dropped` (Linux: the socket's drop
        counter in /proc/net/udp; None elsewhere)."""
        if self.datagrams:
            with contextlib.suppress(OSError, AttributeError, ValueError):
                self.stats.os_dropped = udp_receive_drops(self.conn.port)
        return self.stats.os_dropped

    def close(self) -> None:
        self._closing.set()
        if self._receiver is not None:
            self._receiver.join(timeout=1.0)
        with contextlib.suppress(OSError):
            self.conn.close()
