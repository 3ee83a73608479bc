"""The one-word summary at the right of the top bar: OK, WARNING, CRITICAL, STALE."""

from __future__ import annotations

from rich.text import Text

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.levels import CRITICAL, WARNING, overall_level
from uav_energy.dashboard.state import Snapshot


def badge(snap: Snapshot, config: DashboardConfig) -> Text:
    p = snap.prediction
    if p is None:
        return Text(" WAITING ", style="bold reverse grey62")
    if snap.any_stale:
        return Text(" STALE ", style="bold reverse yellow")
    lv = overall_level(p, config)
    if lv == CRITICAL:
        return Text(" CRITICAL ", style="bold reverse red")
    if lv == WARNING:
        return Text(" WARNING ", style="bold reverse yellow")
    return Text(" OK ", style="bold reverse green")
