"""Who is talking and how well: system id, autopilot, message rate, the age of the last
sample of each input the monitor needs (STALE / NO DATA), and the link's error counts."""

from __future__ import annotations

from rich.console import RenderableType
from rich.text import Text

from uav_energy.dashboard.levels import age, autopilot_name
from uav_energy.dashboard.state import NEEDED_KINDS, Snapshot
from uav_energy.dashboard.widgets.panel import Panel

RUNG_TAGS = {"motor commands": "from cmds", "thrust": "from thrust"}
"""Rotor speeds the monitor derived, not the ESCs' (the load's rung)."""


class LinkPanel(Panel):
    DEFAULT_CSS = """
    LinkPanel { min-width: 28; }
    """
    TITLE = "Link"

    def level(self, snap: Snapshot) -> str:
        if snap.any_stale or snap.link.problem:
            return "stale"
        return "ok" if snap.last_seen_ns else "unknown"

    def draw(self, snap: Snapshot, width: int, height: int) -> RenderableType:
        link = snap.link
        t = Text(no_wrap=True, overflow="crop")
        sysid = "?" if snap.system_id is None else str(snap.system_id)
        t.append("sys ", style="dim")
        t.append(f"{sysid}", style="bold")
        t.append(" · ", style="dim")
        t.append(autopilot_name(snap.autopilot))
        t.append("\n")
        rate = "-" if link.messages_per_s is None else f"{link.messages_per_s:.0f}"
        t.append(f"{rate}", style="bold")
        t.append(" msg/s · ", style="dim")
        t.append(f"{link.frames}" if link.frames < 100_000 else f"{link.frames / 1000:.0f}k")
        t.append(" frames", style="dim")
        for kind in NEEDED_KINDS:
            t.append("\n")
            t.append(f"{kind:<10}", style="dim")
            seen = snap.age_s(kind)
            source = snap.prediction.load_source if snap.prediction is not None else ""
            if kind not in snap.last_seen_ns:
                if kind == "rotors" and source == "current only":
                    t.append("current only", style="bold yellow")  # the battery's current
                    continue
                t.append("NO DATA", style="bold reverse red" if kind == "rotors" else "bold yellow")
                continue
            t.append(f"{age(seen):>7} ")
            if snap.is_stale(kind):
                t.append("STALE", style="bold reverse yellow")
            else:
                t.append("ok", style="green")
            if kind == "rotors" and source in RUNG_TAGS:
                t.append(f" {RUNG_TAGS[source]}", style="yellow")  # speeds the monitor derived
        t.append("\n")
        if link.problem:
            t.append(link.problem, style="bold red")
        elif link.kind == "live":
            last = link.seconds_since_last_frame
            t.append("rx ", style="dim")
            t.append(
                "never" if last is None else f"{age(last)} ago",
                style="bold red" if last is None or last > 2 else "",
            )
            t.append(f" · bad {link.bad_data + link.bad_signature}", style="dim")
            if link.reconnects:
                t.append(f" · reconn {link.reconnects}", style="yellow")
        else:
            t.append(f"bad {link.bad_data} · samples {snap.samples}", style="dim")
        if height > len(NEEDED_KINDS) + 3 and link.kind == "live":
            t.append("\nmission ", style="dim")
            if link.mission_downloaded:
                t.append("downloaded", style="green")
            elif link.mission_error:
                t.append(link.mission_error, style="yellow")
            else:
                t.append("not yet", style="dim")
        return t
