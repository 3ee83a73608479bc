"""Where ``plan`` gets its mission: a built-in or a mission file (``missions.builtin``), or
the mission a flight log holds (``.ulg``, ``.bin``, ``.tlog``, ``.mcap``).

A log is read as ``replay`` reads it: imported to the project's MCAP by
:func:`uav_energy.pipeline.open_log` (the importers turn DataFlash CMD, ULog mission
topics and a tlog's mission protocol into MISSION_ITEM_INT messages), its messages decoded
by the monitor's :class:`~uav_energy.mavlink.decode.Decoder`. The mission is

- the built-in mission a simulator log names (its ``mission`` metadata), as replay takes it;
- else the MISSION_ITEM_INT (or MISSION_ITEM) messages of the first vehicle that sent any
  (the last copy of each seq; MISSION_COUNT, when seen, says how many there must be),
  read as a ``.waypoints`` file is: item 0 is home when it looks like ArduPilot's home,
  the vehicle starts hovering above home at the first waypoint's altitude (on the ground
  at home when the first positional item is a NAV_TAKEOFF).

The origin is the log's HOME_POSITION (the last one the vehicle sent) when it has one, else
the home in item 0. A log with no mission item is one line saying so and what to do.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from uav_energy.errors import InputError, MissionError
from uav_energy.logfile.format import RAW_TOPIC
from uav_energy.missions.builtin import builtin_mission, builtin_names, load_mission_with_notes
from uav_energy.missions.commands import GeoItem, is_home_item, start_position_m
from uav_energy.missions.geo import GeoOrigin
from uav_energy.missions.items import MAV_MISSION_TYPE_MISSION, MissionItem
from uav_energy.missions.mission import Mission, import_geo_items
from uav_energy.missions.waypoint import Waypoint
from uav_energy.samples import HomeSample, MissionItemSample, MissionProgressSample, Sample

if TYPE_CHECKING:
    from uav_energy.logfile.reader import LogReader, LogSummary

LOG_SUFFIXES = (".ulg", ".bin", ".tlog", ".mcap", ".bbl")
MISSION_TOPICS = (
    "/mavlink/HOME_POSITION",
    "/mavlink/MISSION_COUNT",
    "/mavlink/MISSION_ITEM_INT",
    "/mavlink/MISSION_ITEM",
)
MISSION_MESSAGE_IDS = frozenset({242, 44, 73, 39})
"""HOME_POSITION, MISSION_COUNT, MISSION_ITEM_INT, MISSION_ITEM (common.xml)."""
NO_MISSION_HINT = (
    "give the mission as a .plan, .waypoints or .toml file, or a log recorded while the "
    "mission was uploaded or downloaded (ArduPilot DataFlash logs hold it as CMD)"
)


@dataclass(frozen=True)
class MissionRecord:
    """What a log (or a vehicle) says of its mission: the items (by seq), MISSION_COUNT,
    and home."""

    items: tuple[MissionItem, ...]
    count: int | None
    home: HomeSample | None
    builtin: str | None
    """The built-in mission a simulator log names."""
    import_notes: tuple[str, ...] = ()
    """What the import said of the mission and home (reconstructed, home guessed ...)."""


def is_log(spec: str | Path) -> bool:
    """Whether ``plan`` reads ``spec`` as a flight log (by its extension)."""
    return Path(spec).suffix.lower() in LOG_SUFFIXES


def load_plan_mission(spec: str | Path) -> tuple[Mission, tuple[str, ...]]:
    """The mission ``plan MISSION`` prices, with its notes: a log's, or a built-in's or a
    mission file's (:func:`~uav_energy.missions.builtin.load_mission_with_notes`)."""
    if isinstance(spec, str) and spec in builtin_names():
        return load_mission_with_notes(spec)
    if is_log(spec):
        return mission_from_log(spec)
    return load_mission_with_notes(spec)


def read_log_mission(path: str | Path) -> MissionRecord:
    """The mission messages of a log (imported first if it is not MCAP)."""
    from uav_energy.logfile.reader import LogReader
    from uav_energy.pipeline import open_log

    mcap, _ = open_log(path)
    with LogReader(mcap) as reader:
        summary = reader.summary()
        name = summary.metadata.get("mission")
        if name in builtin_names():
            return MissionRecord((), None, None, name)
        samples = _mission_samples(reader, summary)
        said = _import_notes(reader, summary)
    items: dict[int, MissionItem] = {}
    counts: dict[int, int] = {}
    homes: dict[int, HomeSample] = {}
    system: int | None = None  # the first vehicle that sent a mission item
    for s in samples:
        if isinstance(s, HomeSample):
            homes[s.system_id] = s  # the last one
        elif isinstance(s, MissionProgressSample) and s.total is not None:
            counts[s.system_id] = s.total
        elif isinstance(s, MissionItemSample) and s.item.mission_type == MAV_MISSION_TYPE_MISSION:
            system = s.system_id if system is None else system
            if s.system_id == system:
                items[s.item.seq] = s.item  # the last copy
    home = None if system is None else homes.get(system)
    count = None if system is None else counts.get(system)
    ordered = tuple(items[k] for k in sorted(items))
    return MissionRecord(ordered, count, home, None, said)


def _import_notes(reader: LogReader, summary: LogSummary) -> tuple[str, ...]:
    """The import report's warnings and notes about the mission or home."""
    from uav_energy.importers.report import REPORT_TOPIC

    if not any(t.topic == REPORT_TOPIC for t in summary.topics):
        return ()
    out: list[str] = []
    for _, _, value in reader.json_messages(REPORT_TOPIC):
        if not isinstance(value, dict):
            continue
        for kind in ("warnings", "notes"):
            for text in value.get(kind) or []:
                if isinstance(text, str) and ("mission" in text.lower() or "home" in text.lower()):
                    out.append(f"import: {text}")
    return tuple(out)


def _mission_samples(reader: LogReader, summary: LogSummary) -> list[Sample]:
    """The home, count and item samples of the log, decoded by the monitor's decoder from
    the messages' JSON topics; in a log without those topics, from the raw frames with
    those message ids (a log written without the decoded JSON)."""
    from uav_energy.mavlink.decode import Decoder
    from uav_energy.mavlink.frames import FrameParser

    decoder, parser = Decoder(), FrameParser()
    topics = {t.topic for t in summary.topics if t.message_count}
    wanted = [t for t in MISSION_TOPICS if t in topics]
    out: list[Sample] = []
    if wanted:
        for _, t_ns, payload in reader.json_messages(topics=wanted):
            msg = parser.from_json(payload)
            if msg is not None:
                out.extend(decoder.decode(msg, t_ns))
    elif RAW_TOPIC in topics:
        for t_ns, frame in reader.frames():
            if _message_id(frame) in MISSION_MESSAGE_IDS:
                for msg in parser.parse(frame):
                    out.extend(decoder.decode(msg, t_ns))
    return out


def _message_id(frame: bytes) -> int | None:
    """The message id in a wire frame's header (MAVLink 2: 3 bytes at 7; 1: byte 5)."""
    if frame[:1] == b"\xfd" and len(frame) >= 10:
        return int.from_bytes(frame[7:10], "little")
    if frame[:1] == b"\xfe" and len(frame) >= 6:
        return frame[5]
    return None


def mission_from_log(path: str | Path) -> tuple[Mission, tuple[str, ...]]:
    """The mission a log holds, with notes (where home came from, items not flown)."""
    src = str(path)
    rec = read_log_mission(path)
    if rec.builtin is not None:
        note = f"{src}: the simulator log names the built-in mission '{rec.builtin}'"
        return builtin_mission(rec.builtin), (note,)
    if not rec.items:
        raise InputError(
            f"{src}: the log holds no mission (no MISSION_ITEM_INT or MISSION_ITEM messages, "
            "no DataFlash CMD records, no ULog mission topic)",
            hint=NO_MISSION_HINT,
        )
    return mission_from_record(src, rec, "the log")


def mission_from_record(
    src: str, rec: MissionRecord, where: str, *, name: str | None = None
) -> tuple[Mission, tuple[str, ...]]:
    """The mission of ``rec`` (items and home from ``where``: "the log", "the vehicle"),
    read as a .waypoints file is; one line for a missing, partial or unplaceable one."""
    if not rec.items:
        raise InputError(f"{src}: {where} holds no mission", hint=NO_MISSION_HINT)
    seqs = [it.seq for it in rec.items]
    if seqs != list(range(len(seqs))) or (rec.count is not None and len(seqs) < rec.count):
        have = len(seqs)
        want = max(rec.count or 0, max(seqs) + 1)
        raise InputError(
            f"{src}: {where} gave {have} of the mission's {want} items (seq {_ranges(seqs)}): "
            "the mission is not whole",
            hint=NO_MISSION_HINT,
        )
    geo = [GeoItem.from_mission_item(it) for it in rec.items]
    home_item = is_home_item(geo[0])
    notes: list[str] = []
    if rec.home is not None:
        origin = _origin(
            src, rec.home.lat_deg, rec.home.lon_deg, rec.home.alt_amsl_m, "HOME_POSITION"
        )
        notes.append(
            f"home from {where}'s HOME_POSITION: {origin.lat_deg:.7f}, {origin.lon_deg:.7f}, "
            f"{origin.alt_amsl_m:.1f} m AMSL"
        )
    elif home_item:
        h = geo[0]
        origin = _origin(src, h.lat_deg, h.lon_deg, h.alt_m, "mission item 0")
        notes.append(
            f"home from mission item 0 ({where} gave no HOME_POSITION): {origin.lat_deg:.7f}, "
            f"{origin.lon_deg:.7f}, {origin.alt_amsl_m:.1f} m AMSL"
        )
    else:
        raise InputError(
            f"{src}: {where} gave no home position (no HOME_POSITION, and mission item 0 is "
            "not home): relative altitudes and the way home cannot be placed",
            hint="give the mission as a .plan or .waypoints file, which carries home",
        )
    start = start_position_m(geo, origin=origin, source=src, home=home_item)
    if start is None:
        raise MissionError(src, "the mission has no waypoint, loiter or takeoff to start from")
    title = name or Path(src).stem or "mission"
    template = Mission(title, origin, start, (Waypoint(start),))
    result = import_geo_items(geo, template=template, source=src, home=home_item)
    notes.insert(
        0, f"mission from {where}: {len(geo)} items" + (" (item 0 home)" if home_item else "")
    )
    notes += list(rec.import_notes)
    notes += [*result.notes, *(f"ignored {ig.describe()}" for ig in result.ignored)]
    return result.mission, tuple(notes)


def _origin(src: str, lat: float, lon: float, alt: float, what: str) -> GeoOrigin:
    try:
        return GeoOrigin(lat, lon, alt)
    except MissionError as err:
        raise InputError(f"{src}: the home ({what}) is not usable: {err.reason}") from None


def _ranges(seqs: list[int]) -> str:
    parts: list[str] = []
    start = prev = seqs[0]
    for s in [*seqs[1:], None]:
        if s is not None and s == prev + 1:
            prev = s
            continue
        parts.append(f"{start}" if start == prev else f"{start}-{prev}")
        if s is not None:
            start = prev = s
    return ", ".join(parts)
