"""The monitor's answers, large and coloured: remaining flight time (to empty) in big
digits with its 90% band, time to the reserve, the mission completion margin and
the safe-return status. Colours follow :mod:`uav_energy.dashboard.levels`."""

from __future__ import annotations

from contextlib import suppress

from rich.text import Text
from textual.app import ComposeResult
from textual.css.query import NoMatches
from textual.widgets import Digits, Static

from uav_energy.dashboard.levels import (
    COLOUR,
    CRITICAL,
    ENERGY_LEVEL,
    UNKNOWN,
    WARNING,
    clock,
    has_model_current,
    mission_level,
    overall_level,
    remaining_level,
    return_level,
    seconds,
)
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.panel import Panel, set_level_class


class PredictionsPanel(Panel):
    DEFAULT_CSS = """
    PredictionsPanel { min-width: 34; }
    PredictionsPanel Digits { width: auto; color: $success; }
    PredictionsPanel Digits.-warning { color: $warning; }
    PredictionsPanel Digits.-critical { color: $error; }
    PredictionsPanel Digits.-unknown { color: $text-muted; }
    PredictionsPanel Digits.-stale { color: $text-muted; }
    PredictionsPanel #details { height: 5; }
    """
    TITLE = "Remaining flight time"

    def compose(self) -> ComposeResult:
        yield Digits("--:--", id="remaining")
        yield Static(Text("waiting for data", style="dim italic"), id="details")

    def level(self, snap: Snapshot) -> str:
        if snap.prediction is None:
            return "unknown"
        if snap.any_stale:
            return "stale"
        return overall_level(snap.prediction, self.config)

    def watch_snapshot(self, snap: Snapshot) -> None:
        super().watch_snapshot(snap)
        if not self.is_mounted:
            return
        with suppress(NoMatches):  # children not composed yet, or already removed at exit
            self._show(snap)

    def _show(self, snap: Snapshot) -> None:
        p = snap.prediction
        digits = self.query_one("#remaining", Digits)
        details = self.query_one("#details", Static)
        set_level_class(digits, "stale" if snap.any_stale else remaining_level(p, self.config))
        if p is None:
            digits.update("--:--")
            details.update(Text("waiting for data", style="dim italic"), layout=False)
            return
        r = p.remaining_flight_time_s
        if r is None and p.data_status == "ok":
            digits.update("--:--")
        else:
            digits.update(clock(r))
        details.update(self._details(snap), layout=False)

    def _details(self, snap: Snapshot) -> Text:
        p = snap.prediction
        assert p is not None
        cfg = self.config
        t = Text(no_wrap=True, overflow="ellipsis")
        band = p.remaining_flight_time_band_s
        if p.stale:
            what = ", ".join(p.stale)
            t.append(
                f"STALE: {what}" if len(what) <= 22 else f"STALE: {len(p.stale)} inputs (see Link)",
                style="bold reverse yellow",
            )
        elif band is not None:
            t.append("90% band   ", style="dim")  # the monitor's stated 90% band
            t.append(f"{clock(band.low)} – {clock(band.high)}")
        elif p.remaining_flight_time_s is None and p.data_status == "ok":
            t.append("charging faster than flying", style="cyan")
        else:
            t.append("insufficient data", style="italic yellow")
            if p.data_status not in ("ok", "insufficient data"):
                t.append(f" ({p.data_status})", style="dim")
        t.append("\n")
        t.append("to reserve ", style="dim")
        t.append(clock(p.remaining_flight_time_to_reserve_s), style="bold")
        t.append("\n")
        t.append("mission    ", style="dim")
        ml = mission_level(p, cfg)
        if p.mission_feasible is None:
            why = (
                "no mission (--mission)"
                if has_model_current(p)
                else "n/a: no rpm, commands or current"
            )
            t.append(why, style="dim")
        else:
            t.append(seconds(p.mission_margin_s, signed=True), style=f"bold {COLOUR[ml]}")
            t.append(" ")
            if ml == CRITICAL:
                t.append("INFEASIBLE", style="bold reverse red")
            elif ml == WARNING:
                t.append("tight", style="bold yellow")
            else:
                t.append("ok", style="green")
        t.append("\n")
        t.append("return     ", style="dim")
        rl = return_level(p, cfg)
        if p.return_now:
            t.append("RETURN NOW", style="bold reverse red")
        elif rl == UNKNOWN:
            t.append(
                "n/a: no home or position" if p.return_time_s is None else "n/a: no load",
                style="dim",
            )
        else:
            t.append("safe" if rl != WARNING else "soon", style=f"bold {COLOUR[rl]}")
        if p.return_margin_s is not None:
            t.append(f" {seconds(p.return_margin_s, signed=True)}", style="dim")
        t.append("\n")
        t.append("energy     ", style="dim")
        el = ENERGY_LEVEL.get(p.energy_status, UNKNOWN)
        t.append(p.energy_status.upper(), style=f"bold {COLOUR[el]}")
        source = f", {p.load_source}" if p.load_source else ""
        t.append(f" (data {p.data_status}{source})", style="dim")
        return t
