"""The dashboard names the load's rung (issue 18): rotor speeds the monitor derived are
tagged in the link panel, and a current-only flight says so instead of "NO DATA"."""

from __future__ import annotations

from dataclasses import replace
from types import MappingProxyType

from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.link_panel import LinkPanel
from uav_energy.dashboard.widgets.predictions_panel import PredictionsPanel
from uav_energy.dashboard.widgets.rotors_panel import RotorsPanel

from .fixtures import LAST_SEEN, MOTORS, OK_PREDICTION, snapshot


def _text(panel, snap: Snapshot) -> str:
    return panel.draw(snap, 40, 10).plain


def _current_only() -> Snapshot:
    seen = {k: v for k, v in LAST_SEEN.items() if k != "rotors"}
    return snapshot(
        replace(OK_PREDICTION, load_source="current only"),
        last_seen_ns=MappingProxyType(seen),
        motors=replace(MOTORS, speeds_rad_s=(0.0,) * 4),
    )


def test_a_current_only_flight_is_not_no_data_in_the_link_panel():
    t = _text(LinkPanel(), _current_only())
    assert "current only" in t and "NO DATA" not in t.split("rotors")[1].split("\n")[0]


def test_the_rotors_panel_says_the_current_drives_the_packs():
    assert "the measured current drives the packs" in _text(RotorsPanel(), _current_only())


def test_speeds_from_the_commands_are_tagged_as_derived():
    snap = snapshot(replace(OK_PREDICTION, load_source="motor commands"))
    line = next(ln for ln in _text(LinkPanel(), snap).split("\n") if ln.startswith("rotors"))
    assert line.endswith("from cmds")
    esc = snapshot(replace(OK_PREDICTION, load_source="esc rpm"))
    line = next(ln for ln in _text(LinkPanel(), esc).split("\n") if ln.startswith("rotors"))
    assert line.rstrip().endswith("ok")


def test_the_energy_line_names_the_rung():
    snap = snapshot(replace(OK_PREDICTION, load_source="current only"))
    assert "current only" in PredictionsPanel()._details(snap).plain
