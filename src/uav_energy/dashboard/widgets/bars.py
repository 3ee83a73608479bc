"""Bars drawn with block characters (eighths of a cell), for the rotor and battery panels."""

from __future__ import annotations

import math

from rich.text import Text

H_EIGHTHS = " ▏▎▍▌▋▊▉█"
V_EIGHTHS = " ▁▂▃▄▅▆▇█"


def _fraction(value: float, full: float) -> float:
    if not (math.isfinite(value) and math.isfinite(full)) or full <= 0:
        return 0.0
    return min(max(value / full, 0.0), 1.0)


def hbar(
    value: float,
    full: float,
    width: int,
    *,
    style: str = "",
    marker: float | None = None,
    marker_style: str = "bold magenta",
) -> Text:
    """A horizontal bar ``width`` cells long, filled to ``value / full``; ``marker`` (same
    units) is drawn as a tick at its position."""
    width = max(width, 1)
    eighths = round(_fraction(value, full) * width * 8)
    cells = [H_EIGHTHS[8]] * (eighths // 8)
    if eighths % 8 and len(cells) < width:
        cells.append(H_EIGHTHS[eighths % 8])
    cells += ["·"] * (width - len(cells))
    text = Text()
    mark = None
    if marker is not None and math.isfinite(marker) and full > 0:
        mark = min(int(_fraction(marker, full) * width), width - 1)
    for i, ch in enumerate(cells):
        if i == mark:
            text.append("┃" if ch != "·" else "│", style=marker_style)
        else:
            text.append(ch, style=style if ch != "·" else "grey35")
    return text


def vbar_cells(value: float, full: float, height: int) -> list[str]:
    """A vertical bar as ``height`` characters, top row first."""
    height = max(height, 1)
    eighths = round(_fraction(value, full) * height * 8)
    rows = []
    for row in range(height):  # row 0 is the bottom
        fill = min(max(eighths - 8 * row, 0), 8)
        rows.append(V_EIGHTHS[fill] if fill else "·")
    return rows[::-1]
