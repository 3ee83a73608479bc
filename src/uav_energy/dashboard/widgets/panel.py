"""The base of every panel: a bordered box showing one :class:`Snapshot`.

``snapshot`` is a reactive attribute: the app assigns the newest snapshot at its refresh
rate, Textual repaints the panel (``render`` draws it at the panel's current size), and
``watch_snapshot`` sets the level class (-ok, -warning, -critical, -stale) that colours
the border. Subclasses implement ``draw`` (text panels) or override ``watch_snapshot``
(panels made of other widgets)."""

from __future__ import annotations

from rich.console import RenderableType
from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget
from textual.widgets import Static

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.state import Snapshot

LEVEL_CLASSES = ("-ok", "-warning", "-critical", "-stale", "-unknown")
EMPTY = Snapshot()


class Panel(Widget):
    DEFAULT_CSS = """
    Panel {
        border: round $primary 60%;
        border-title-color: $text;
        border-title-style: bold;
        padding: 0 1;
        height: 1fr;
        width: 1fr;
        text-wrap: nowrap;
        text-overflow: ellipsis;
    }
    Panel.-warning { border: round $warning; }
    Panel.-critical { border: round $error; }
    Panel.-stale { border: round $warning 70%; }
    """

    TITLE = ""
    snapshot: reactive[Snapshot] = reactive(EMPTY)

    def __init__(self, config: DashboardConfig | None = None, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.config = config or DashboardConfig()

    def on_mount(self) -> None:
        self.border_title = self.TITLE

    def level(self, snap: Snapshot) -> str:
        """ok / warning / critical / stale / unknown for this panel (the border's colour)."""
        return "ok"

    def watch_snapshot(self, snap: Snapshot) -> None:
        set_level_class(self, self.level(snap))

    def render(self) -> RenderableType:
        size = self.content_size
        return self.draw(self.snapshot, max(size.width, 1), max(size.height, 1))

    def draw(self, snap: Snapshot, width: int, height: int) -> RenderableType:
        return Text("")


def set_level_class(widget: Widget, level: str) -> None:
    """Give ``widget`` the class -<level> and none of the other level classes (a no-op
    when it has it already, so an unchanged level costs no style update)."""
    wanted = f"-{level}"
    if widget.has_class(wanted) and not any(
        widget.has_class(c) for c in LEVEL_CLASSES if c != wanted
    ):
        return
    widget.remove_class(*(c for c in LEVEL_CLASSES if c != wanted))
    widget.add_class(wanted)


def update_static(widget: Static, content: RenderableType) -> None:
    """``Static.update`` without a layout pass when the widget's size is fixed by CSS or the
    text keeps its width (a layout of the whole screen is the expensive part of a refresh)."""
    width = content.cell_len if isinstance(content, Text) else None
    previous = getattr(widget, "_dashboard_width", None)
    widget._dashboard_width = width  # type: ignore[attr-defined]
    widget.update(content, layout=width is None or width != previous)


def waiting(text: str = "waiting for data") -> Text:
    return Text(text, style="dim italic")
