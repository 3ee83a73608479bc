"""The words for what went wrong reading a log: where a reading stopped and why (the
file cut short, a damaged record or chunk, a missing footer), as the problems the reader
collects and the :class:`~uav_energy.errors.LogFormatError` it raises after the last
readable record."""

from __future__ import annotations

import mmap
from typing import NamedTuple

from mcap.opcode import Opcode
from mcap.records import DataEnd
from mcap.stream_reader import CRCValidationError

from uav_energy.errors import LogFormatError

RECORD_HEAD = 9  # opcode (1 byte) + length (8 bytes)
OPCODES = frozenset(int(op) for op in Opcode)
CUT = "it was cut short (writer killed or crashed, disk full, or an incomplete copy)"


class Problem(NamedTuple):
    offset: int
    reason: str


def why(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:120]}" if text else type(exc).__name__


def opcode_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name
    except ValueError:
        return f"unknown (opcode {opcode:#04x})"


def first_problem(path: str, problems: list[Problem], readable: int) -> LogFormatError | None:
    """The error for the first problem met in a reading (None if there was none), saying how
    many more there were and how many records were read."""
    if not problems:
        return None
    first = problems[0]
    more = f" (and {len(problems) - 1} more problems further on)" if len(problems) > 1 else ""
    return LogFormatError(path, first.offset, first.reason + more, readable=readable)


def stopped_at(mm: mmap.mmap, pos: int, exc: BaseException, footer: bool) -> Problem:
    """Why the stream reader stopped at ``pos``, in words."""
    size = len(mm)
    if isinstance(exc, CRCValidationError) and isinstance(exc.record, DataEnd):
        return Problem(
            pos,
            "the data section fails its CRC: a byte outside the chunks is damaged (every chunk read passed its own CRC)",
        )
    if footer:
        return Problem(pos, f"the closing MCAP magic bytes are missing or wrong ({why(exc)})")
    if pos >= size:
        return Problem(
            pos,
            "the file ends without the MCAP footer: the writer did not finish (killed, crashed, or still writing)",
        )
    if pos + RECORD_HEAD > size:
        return Problem(pos, f"the file ends inside a record header: {CUT}")
    opcode = mm[pos]
    name = opcode_name(opcode)
    length = int.from_bytes(mm[pos + 1 : pos + RECORD_HEAD], "little")
    if pos + RECORD_HEAD + length <= size:
        return Problem(pos, f"damaged {name} record ({why(exc)})")
    if opcode in OPCODES and length < 2**32:
        return Problem(pos, f"the file ends inside a {name} record of {length} bytes: {CUT}")
    return Problem(
        pos, f"damaged record header ({name}, length {length}, beyond the end of the file)"
    )
