"""A DataFlash log's time base: ``TimeUS`` (microseconds since boot) to Unix time, from the
first ``GPS`` message with a 3D fix and a GPS week (``GWk`` weeks + ``GMS`` ms since the GPS
epoch 1980-01-06, minus the GPS-UTC leap seconds: 18 s since 2017-01-01) minus its
``TimeUS``, confirmed by the next fix; without one the log's times are used as they are
(Unix 0 + time since boot), with a warning."""

from __future__ import annotations

from collections.abc import Mapping
from datetime import UTC, datetime
from typing import Any

from uav_energy.importers.report import Progress, ReportBuilder
from uav_energy.mavlink.dataflash_reader import DataFlashLog, DataFlashRecord

GPS_EPOCH_UNIX_S = 315_964_800  # 1980-01-06T00:00:00Z
SECONDS_PER_WEEK = 604_800
# UTC dates from which GPS time was one more second ahead of UTC (IERS Bulletin C); 18 s
# since 2017-01-01.
LEAP_SECOND_DATES_UNIX_S = (
    362_793_600,
    394_329_600,
    425_865_600,
    489_024_000,
    567_993_600,
    631_152_000,
    662_688_000,
    709_948_800,
    741_484_800,
    773_020_800,
    820_454_400,
    867_715_200,
    915_148_800,
    1_136_073_600,
    1_230_768_000,
    1_341_100_800,
    1_435_708_800,
    1_483_228_800,
)
_CONFIRM_US = 1_000_000


def gps_to_unix_us(week: int, ms: int) -> int:
    """Unix time (us) of a GPS week + milliseconds of week, less the leap seconds then."""
    gps_s = GPS_EPOCH_UNIX_S + week * SECONDS_PER_WEEK + ms / 1000.0
    leap = 0
    for date in LEAP_SECOND_DATES_UNIX_S:
        if gps_s - (leap + 1) >= date:
            leap += 1
    return (GPS_EPOCH_UNIX_S + week * SECONDS_PER_WEEK - leap) * 1_000_000 + ms * 1000


def gps_fix_time_us(fields: Mapping[str, Any]) -> int | None:
    """Unix us of a GPS message with a 3D fix and a plausible week, else None."""
    week, ms, status = fields.get("GWk"), fields.get("GMS"), fields.get("Status")
    if not all(isinstance(v, int) for v in (week, ms, status)):
        return None
    assert isinstance(week, int) and isinstance(ms, int) and isinstance(status, int)
    if status < 3 or not 1000 <= week < 4000 or not 0 <= ms < SECONDS_PER_WEEK * 1000:
        return None
    return gps_to_unix_us(week, ms)


def time_base(log: DataFlashLog, report: ReportBuilder, progress: Progress) -> int:
    """The Unix offset of the first GPS fix that the next fix confirms (within 1 s: one
    damaged GPS record cannot set the time base), or of the only fix; else 0."""
    first: tuple[int, DataFlashRecord] | None = None
    chosen: tuple[int, DataFlashRecord] | None = None
    for n, rec in enumerate(log.records(decode=("GPS", "GPS2"))):
        if n % 256 == 0:
            progress(log.position / max(1, log.size))
        if not isinstance(rec, DataFlashRecord) or rec.name not in ("GPS", "GPS2"):
            continue
        unix_us, time_us = gps_fix_time_us(rec.fields), rec.fields.get("TimeUS")
        if unix_us is None or not isinstance(time_us, int):
            continue
        fix = (unix_us - time_us, rec)
        if first is not None and abs(fix[0] - first[0]) < _CONFIRM_US:
            chosen = first
            break
        first = fix
    chosen = chosen or first
    if chosen is not None:
        offset, rec = chosen
        boot = datetime.fromtimestamp(offset / 1e6, UTC).isoformat(timespec="seconds")
        report.time_base = (
            f"GPS: first {rec.name} with a 3D fix (GWk {rec.fields['GWk']}, GMS "
            f"{rec.fields['GMS']}, at TimeUS {rec.fields['TimeUS']}), GPS-UTC leap seconds "
            f"subtracted; offset {offset} us (boot at {boot})"
        )
        return offset
    report.time_base = "fallback: Unix 0 + time since boot (no GPS message with a 3D fix)"
    report.warn(
        "no GPS message with a 3D fix and a GPS week: log times are the time since boot "
        "counted from 1970-01-01T00:00:00Z, not the real date"
    )
    return 0
