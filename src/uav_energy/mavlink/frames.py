"""Frames (bytes) to pymavlink messages, one frame at a time, with counted rejects."""

from __future__ import annotations

from collections import Counter
from typing import Any

from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.fastpath import decode_frame
from uav_energy.mavlink.json_codec import dict_to_message


class FrameParser:
    """Parses whole frames (one per call). Bad CRCs, unknown ids and truncated frames are
    counted in :attr:`rejects` by reason and give no message.

    Without a signing key a whole, well-formed frame is decoded by :mod:`.fastpath`;
    everything else (signed, damaged, several frames in one buffer) goes through pymavlink.
    ``fast=False`` sends every frame through pymavlink (the benchmark's bare baseline)."""

    def __init__(self, signing_key: bytes | None = None, *, fast: bool = True) -> None:
        self.fast = fast and signing_key is None
        self.mav = mavlink.MAVLink(None)
        self.mav.robust_parsing = True
        if signing_key is not None:
            from uav_energy.mavlink.connection import guard_stream_timestamps

            self.mav.signing.secret_key = signing_key
            self.mav.signing.allow_unsigned_callback = None
            guard_stream_timestamps(self.mav)
        self.rejects: Counter[str] = Counter()
        self.parsed = 0

    def direct_samples(self, frame: bytes, t_ns: int, decoder: Any) -> list[Any] | None:
        """The samples of a frame decoded straight from its bytes
        (:meth:`Decoder.decode_wire`: the frequent fixed-layout types) when this parser
        takes the fast path, counted as parsed; None when the frame needs :meth:`parse`."""
        if not self.fast:
            return None
        samples = decoder.decode_wire(frame, t_ns)
        if samples is not None:
            self.parsed += 1
        return samples

    def parse(self, frame: bytes) -> list[Any]:
        if self.fast:
            m = decode_frame(frame if isinstance(frame, bytes) else bytes(frame))
            if m is not None:
                self.parsed += 1
                return [m]
        try:
            msgs = self.mav.parse_buffer(frame) or []
        except Exception as err:  # pymavlink raises bare errors on some inputs
            self.rejects[f"parse error: {type(err).__name__}"] += 1
            self._reset()
            return []
        out = []
        for m in msgs:
            if m.get_type() == "BAD_DATA":
                self.rejects[str(getattr(m, "reason", "bad data")).split(":")[0][:40]] += 1
            elif m.get_msgId() < 0:  # pymavlink's MAVLink_unknown: an id the dialect lacks
                self.rejects["unknown message id"] += 1
            else:
                out.append(m)
        if len(self.mav.buf) - self.mav.buf_index:
            self.rejects["truncated frame"] += 1
        self._reset()
        self.parsed += len(out)
        return out

    def _reset(self) -> None:
        self.mav.buf = bytearray()
        self.mav.buf_index = 0
        self.mav.expected_length = mavlink.HEADER_LEN_V1 + 2

    def from_json(self, payload: dict[str, Any]) -> Any | None:
        """A message rebuilt from its JSON topic (logs without the raw channel)."""
        try:
            return dict_to_message(payload)
        except Exception as err:
            self.rejects[f"json: {type(err).__name__}"] += 1
            return None
