"""The dashboard's panels: one widget per module, each with its own DEFAULT_CSS, each
showing one part of a :class:`~uav_energy.dashboard.state.Snapshot`."""

from uav_energy.dashboard.widgets.alerts_panel import AlertsPanel
from uav_energy.dashboard.widgets.battery_panel import BatteryPanel
from uav_energy.dashboard.widgets.dlc_panel import DlcPanel
from uav_energy.dashboard.widgets.forced_return_bar import ForcedReturnBar
from uav_energy.dashboard.widgets.help_screen import HelpScreen
from uav_energy.dashboard.widgets.link_panel import LinkPanel
from uav_energy.dashboard.widgets.live_bar import LiveBar
from uav_energy.dashboard.widgets.mission_panel import MissionPanel
from uav_energy.dashboard.widgets.model_panel import ModelPanel
from uav_energy.dashboard.widgets.panel import Panel
from uav_energy.dashboard.widgets.playback_bar import PlaybackBar
from uav_energy.dashboard.widgets.plots_panel import PlotsPanel
from uav_energy.dashboard.widgets.predictions_panel import PredictionsPanel
from uav_energy.dashboard.widgets.rotors_panel import RotorsPanel

__all__ = [
    "AlertsPanel",
    "BatteryPanel",
    "DlcPanel",
    "ForcedReturnBar",
    "HelpScreen",
    "LinkPanel",
    "LiveBar",
    "MissionPanel",
    "ModelPanel",
    "Panel",
    "PlaybackBar",
    "PlotsPanel",
    "PredictionsPanel",
    "RotorsPanel",
]
