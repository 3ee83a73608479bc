"""Where the vehicle is in its mission: items in, the remaining route out.

The mission comes from MAVLink items (downloaded, or seen passing) once home is known, or
from a mission file the user gave; the current target from MISSION_CURRENT, arrival from
MISSION_ITEM_REACHED (the vehicle then holds for the waypoint's hold time).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_energy.errors import UavEnergyError
from uav_energy.estimator.mission_cost import RouteSpec
from uav_energy.missions.geo import GeoOrigin
from uav_energy.missions.items import MissionItem
from uav_energy.missions.mission import Mission
from uav_energy.missions.waypoint import Waypoint

NS = 1_000_000_000
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Route:
    points_m: np.ndarray
    holds_s: np.ndarray
    hold_comm_w: np.ndarray
    travel_comm_w: float
    first_hold_s: float | None
    rotor_speed_rad_s: float | None
    target_index: int

    def spec(self) -> RouteSpec:
        """What :func:`~uav_energy.estimator.mission_cost.price_routes` prices."""
        return RouteSpec(
            self.points_m,
            self.holds_s,
            self.hold_comm_w,
            self.travel_comm_w,
            self.rotor_speed_rad_s,
            self.first_hold_s,
        )


class RouteTracker:
    def __init__(self, mission: Mission | None) -> None:
        self.template = mission
        self.mission = mission
        self.items: dict[int, MissionItem] = {}
        self.expected_count: int | None = None
        self.home: GeoOrigin | None = mission.origin if mission is not None else None
        self.target_index = 0
        self.hovering_since_ns: int | None = None
        self.changed = True
        self.note = ""
        self.rejects: dict[str, int] = {}
        """What was refused, by reason (a home position outside the globe, ...): counted."""

    def _reject(self, reason: str) -> None:
        self.rejects[reason] = self.rejects.get(reason, 0) + 1

    def take_change(self) -> bool:
        """Whether the mission or the target changed since the last call (the flag clears)."""
        changed, self.changed = self.changed, False
        return changed

    # --- inputs -----------------------------------------------------------------------------
    def set_home(self, lat: float, lon: float, alt: float) -> None:
        if self.template is not None:
            return  # the user's mission file defines the frame
        try:
            home = GeoOrigin(lat, lon, alt)
        except UavEnergyError:
            self._reject("unusable home position")
            return
        if self.home != home:
            self.home = home
            self._rebuild()

    def add_item(self, item: MissionItem, count: int | None = None) -> None:
        if count is not None:
            self.expected_count = count
        if self.items.get(item.seq) != item:
            self.items[item.seq] = item
            self._rebuild()

    def set_items(self, items: list[MissionItem]) -> None:
        self.items = {it.seq: it for it in items}
        self.expected_count = len(items)
        self._rebuild()

    def _rebuild(self) -> None:
        if not self.items:
            return
        seqs = sorted(self.items)
        if seqs != list(range(len(seqs))):
            return  # wait for the gaps to fill
        if self.expected_count is not None and len(seqs) < self.expected_count:
            return  # a download in progress: wait for the whole mission
        items = [self.items[s] for s in seqs]
        if self.home is None and items[0].seq == 0:
            first = items[0]
            try:
                self.home = GeoOrigin(first.x / 1e7, first.y / 1e7, first.z)
            except UavEnergyError:
                self._reject("unusable home position (mission item 0)")
                return
        if self.home is None:
            return
        template = self.template or Mission(
            name="from-vehicle",
            origin=self.home,
            start_m=(0.0, 0.0, 0.0),
            waypoints=(Waypoint((0.0, 0.0, 0.0)),),
        )
        try:
            self.mission = Mission.from_items(items, template=template)
            self.changed = True
            self.note = ""
        except UavEnergyError as err:
            self.note = f"mission not usable: {err}"

    def progress(
        self, current_seq: int | None, reached_seq: int | None, t_ns: int, total: int | None = None
    ) -> None:
        if total is not None and total != self.expected_count:
            self.expected_count = total
            self._rebuild()
        m = self.mission
        if m is None:
            return
        if current_seq is not None:
            idx = self._index_of(current_seq)
            if idx is not None and idx != self.target_index:
                self.target_index = idx
                self.hovering_since_ns = None
                self.changed = True
        if reached_seq is not None:
            idx = self._index_of(reached_seq)
            if idx is not None:
                self.target_index = idx
                if self.hovering_since_ns is None:
                    self.hovering_since_ns = t_ns
                    self.changed = True

    def moved_to(self, position: Vec3, velocity: Vec3 | None, t_ns: int) -> None:
        """Position updates need no bookkeeping here today (kept for the dashboard's track)."""

    def _index_of(self, seq: int) -> int | None:
        """The waypoint of item ``seq``: the first from the current target on (a DO_JUMP
        repeats items, so a seq can come back: its next pass), else its first."""
        m = self.mission
        if m is None:
            return None
        n = len(m.waypoints)
        start = min(max(self.target_index, 0), n)
        for i in [*range(start, n), *range(start)]:
            if m.waypoints[i].seq == seq:
                return i
        if all(wp.seq < 0 for wp in m.waypoints) and 1 <= seq <= len(m.waypoints):
            return seq - 1  # item 0 is home
        return None

    # --- outputs ----------------------------------------------------------------------------
    def to_local(self, lat: float, lon: float, rel_alt: float) -> Vec3 | None:
        if self.home is None:
            return None
        return self.home.to_local(lat, lon, rel_alt)

    def hovering(self) -> bool:
        return self.hovering_since_ns is not None

    def comm_power_w(self, config: object) -> float:
        m = self.mission
        cfg_hover = getattr(config, "comm_power_w", None)
        if self.hovering():
            if m is not None and 0 <= self.target_index < len(m.waypoints):
                wp = m.waypoints[self.target_index]
                if wp.comm_power_w is not None:
                    return wp.comm_power_w
            if cfg_hover is not None:
                return float(cfg_hover)
            return m.comm_power_w if m is not None else 0.0
        return self.travel_comm(config)

    def travel_comm(self, config: object) -> float:
        cfg = getattr(config, "travel_comm_power_w", None)
        if cfg is not None:
            return float(cfg)
        return self.mission.travel_comm_power_w if self.mission is not None else 0.0

    def remaining(self, position: Vec3 | None, now_ns: int | None = None) -> Route | None:
        m = self.mission
        if m is None or position is None or not m.waypoints:
            return None
        k = min(self.target_index, len(m.waypoints) - 1)
        wps = m.waypoints[k:]
        pts = np.array([w.position_m for w in wps], dtype=float)
        holds = np.array([w.hold_s for w in wps], dtype=float)
        comm = np.array([m.comm_power_w if w.comm_power_w is None else w.comm_power_w for w in wps])
        first_hold = None
        if self.hovering_since_ns is not None and now_ns is not None:
            first_hold = max(holds[0] - (now_ns - self.hovering_since_ns) / NS, 0.0)
            pts[0] = position
        travel = m.travel_comm_power_w
        return Route(pts, holds, comm, travel, first_hold, m.rotor_speed_rad_s, k)

    def return_point(self, target: str, dlc_source: Vec3 | None) -> Vec3 | None:
        if target == "dlc" and dlc_source is not None:
            return dlc_source
        if self.home is None and self.mission is None:
            return None
        return (0.0, 0.0, 0.0)
