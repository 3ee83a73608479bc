"""ArduPilot DataFlash logs (``.bin``) read with pymavlink's ``DFReader_binary``.

:class:`DataFlashLog` yields the records in file order, one at a time (memory-mapped),
and reports the bytes the reader had to skip.

pymavlink's warts are kept in here: DFReader prints to stdout and stderr (silenced while
it reads a record: ``sys.stdout``/``sys.stderr`` point elsewhere for that moment, process
wide), and its index and clock scan the whole file before the first record and stop at
the first unknown message type (not used: records are read one after the other and the
importer works out the time base itself).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
from collections.abc import Callable, Collection, Iterator, Mapping
from dataclasses import dataclass
from functools import cache
from types import MappingProxyType
from typing import Any

from uav_energy.errors import InputError


@dataclass(frozen=True)
class DataFlashRecord:
    """One DataFlash message: its type name (``BAT``, ``GPS``, ...) and its columns with
    DFReader's multipliers applied (so ``Lat`` is degrees, ``TimeUS`` microseconds)."""

    offset: int
    name: str
    fields: Mapping[str, Any]


@dataclass(frozen=True)
class DataFlashDamage:
    """Bytes the reader skipped (``kind`` ``"garbage"``) or could not finish reading at the
    end of the file (``"truncated"``), or a record whose fields did not decode (``"record"``)."""

    offset: int
    length_bytes: int
    kind: str
    reason: str


@cache
def _sequential_reader() -> type:
    """DFReader_binary without its up-front index and clock: records in file order only.
    Made on first use: pymavlink's DFReader imports mavutil and every dialect (~0.25 s),
    which a process that reads no DataFlash log (a replay of an MCAP log) does not need."""
    from pymavlink import DFReader

    class _SequentialReader(DFReader.DFReader_binary):  # type: ignore[misc]
        def init_arrays(self, progress_callback: Any = None) -> None:
            self.offsets: list[list[int]] = [[] for _ in range(256)]
            self.counts = [0] * 256
            self._count = 0
            self.name_to_id: dict[str, int] = {}
            self.id_to_name: dict[int, str] = {}
            self.offset = 0

        init_arrays_fast = init_arrays

        def init_clock(self) -> None:
            self.clock = None

    return _SequentialReader


_QUIET = io.StringIO()


class DataFlashLog:
    """An ArduPilot DataFlash log read with pymavlink, one record at a time (memory-mapped).

    :meth:`records` reads the file afresh on each call. :attr:`position` is the byte
    offset reached by the current reading (for progress).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        try:
            self.size = os.path.getsize(self.path)
        except OSError as exc:
            raise InputError(f"{self.path}: cannot read the log: {exc.strerror}") from None
        self.position = 0

    def records(
        self, decode: Collection[str] | None = None
    ) -> Iterator[DataFlashRecord | DataFlashDamage]:
        """Every record in file order, with the damage between them. Only the fields of
        message types in ``decode`` are decoded (all when None); the others come with
        ``fields`` holding just ``TimeUS`` (when they have one)."""
        if self.size == 0:
            return
        reader = _quiet(lambda: _sequential_reader()(self.path))
        try:
            yield from self._walk(reader, None if decode is None else frozenset(decode))
        finally:
            with contextlib.suppress(Exception):
                reader.close()

    def _walk(
        self, reader: Any, decode: frozenset[str] | None
    ) -> Iterator[DataFlashRecord | DataFlashDamage]:
        while True:
            before = reader.offset
            try:
                m = _quiet(reader.recv_msg)
            except Exception as exc:  # DFReader raises whatever its parsing hits
                yield DataFlashDamage(
                    before,
                    self.size - before,
                    "record",
                    f"reading stopped: {type(exc).__name__}: {str(exc)[:80]}",
                )
                return
            self.position = reader.offset
            if m is None:
                if before < self.size:
                    yield DataFlashDamage(
                        before,
                        self.size - before,
                        "truncated",
                        "the file ends inside a record (or with bytes that are no record)",
                    )
                return
            start = reader.offset - m.fmt.len
            if start > before:
                yield DataFlashDamage(before, start - before, "garbage", "bytes that are no record")
            name = m.get_type()
            try:
                if decode is None or name in decode:
                    fields = {c: getattr(m, c) for c in m.get_fieldnames()}
                else:
                    fields = {"TimeUS": m.TimeUS} if "TimeUS" in m.fmt.colhash else {}
            except Exception as exc:
                yield DataFlashDamage(
                    start,
                    m.fmt.len,
                    "record",
                    f"{name} fields do not decode ({type(exc).__name__})",
                )
                continue
            yield DataFlashRecord(start, name, MappingProxyType(fields))


def _quiet(call: Callable[[], Any]) -> Any:
    """``call()`` with stdout and stderr going nowhere: DFReader prints its complaints,
    and the importer reports them itself. (Cheaper than contextlib per record.)"""
    out, err = sys.stdout, sys.stderr
    sys.stdout = sys.stderr = _QUIET
    try:
        return call()
    finally:
        sys.stdout, sys.stderr = out, err
        if _QUIET.tell() > 1 << 16:
            _QUIET.seek(0)
            _QUIET.truncate()


__all__ = ["DataFlashDamage", "DataFlashLog", "DataFlashRecord"]
