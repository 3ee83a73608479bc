"""The batch's table: rows kept in memory and written to one Parquet file as they come.

The file is rewritten whole, beside its name and renamed over it when complete
(:class:`uav_energy.outputs.PendingFile`), at most every ``flush_every_s`` (or ten times
the last write's time, for a large table) and at the end:
a reader (or a kill) never sees half a file, and an interrupted batch leaves every row
that was written. Rows are sorted by ``source``, so two runs of the same logs give the
same table whatever order their tasks finished in.

``--resume`` reads the file back: a log whose sha256 has an ok row is done; a log with
an error row is read again (the error may have been the machine's: a missing extra, a
worker killed), its new row replacing the old one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uav_energy.errors import InputError
from uav_energy.fleet.schema import COLUMNS, FlightRow, arrow_schema
from uav_energy.outputs import OutputError, PendingFile

REQUIRED = ("source", "sha256", "status")


def _key(row: dict[str, Any]) -> str:
    return row["sha256"] or f"unread:{row['source']}"


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of a table ``batch`` wrote (a column it lacks, added since, is null)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise InputError(
            f"--out {path}: cannot be read as a Parquet table: {exc}",
            hint="give the table an earlier batch wrote, or another --out without --resume",
        ) from None
    missing = [c for c in REQUIRED if c not in table.column_names]
    if missing:
        raise InputError(
            f"--out {path}: not a table batch wrote (no column {', '.join(missing)})",
            hint="give another --out",
        )
    known = [c for c in table.column_names if c in COLUMNS]
    return [{c: row.get(c) for c in COLUMNS} for row in table.select(known).to_pylist()]


@dataclass
class Resumed:
    done: set[str]
    """sha256 of the logs with an ok row."""
    kept: int
    errors: int


class RowStore:
    """The table at ``path``: :meth:`add` rows, :meth:`flush` writes them."""

    def __init__(self, path: Path, flush_every_s: float = 1.0) -> None:
        self.path = Path(path)
        self.flush_every_s = flush_every_s
        self.rows: dict[str, dict[str, Any]] = {}
        self._dirty = False
        self._last_flush = time.monotonic()
        self._wait_s = flush_every_s
        self.flushes = 0

    def resume(self, profile: str, calibrated: bool) -> Resumed:
        """Take the file's rows; refuse one made with other settings (its rows would not
        compare with the new ones)."""
        rows = read_rows(self.path)
        for row in rows:
            if row["status"] == "ok" and (
                row.get("profile") != profile or bool(row.get("calibrated")) != calibrated
            ):
                was = f"profile {row.get('profile')}" + (
                    ", --calibrate" if row.get("calibrated") else ""
                )
                now = f"profile {profile}" + (", --calibrate" if calibrated else "")
                raise InputError(
                    f"--out {self.path}: its rows were made with {was}; this batch runs with {now}",
                    hint="give the same --profile / --calibrate, or another --out",
                )
            self.rows[_key(row)] = row
        done = {r["sha256"] for r in rows if r["status"] == "ok" and r["sha256"]}
        return Resumed(done, len(done), sum(r["status"] != "ok" for r in rows))

    def add(self, row: FlightRow) -> None:
        d = row.as_dict()
        self.rows[_key(d)] = d
        self._dirty = True
        if time.monotonic() - self._last_flush >= self._wait_s:
            self.flush()

    def flush(self) -> None:
        """Write every row now (nothing new since the last write: nothing to do)."""
        if not self._dirty:
            return
        import pyarrow as pa
        import pyarrow.parquet as pq

        started = time.monotonic()
        rows = sorted(self.rows.values(), key=lambda r: (r["source"], r["sha256"] or ""))
        table = pa.Table.from_pylist(rows, schema=arrow_schema())
        try:
            with PendingFile(self.path) as out:
                pq.write_table(table, out.partial)
        except OSError as exc:
            raise OutputError(f"--out {self.path}: cannot write the table: {exc}") from None
        self._dirty = False
        self._last_flush = time.monotonic()
        self.flushes += 1
        # a large table takes a while to write: at most a tenth of the time goes to it
        self._wait_s = max(self.flush_every_s, 10.0 * (self._last_flush - started))
