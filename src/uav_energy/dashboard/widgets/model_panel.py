"""What the monitor has learnt of the vehicle (issue 17): whether it adapts and what it is
learning, how far the measured battery current is from the model's (the residual), how
many battery reports were used and how many were left out as outliers, the avionics current
and the motor's current ratios against the profile's, and the charge one pack gives
(the drawable charge) against the profile's. It shows the snapshot's ``model_fit``, the last
:class:`~uav_energy.estimator.adaptation.ModelFit` the monitor sent."""

from __future__ import annotations

import math
import textwrap

from rich.console import RenderableType
from rich.text import Text

from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.panel import Panel, waiting
from uav_energy.estimator.adaptation import ModelFit

RESIDUAL_WARNING_REL = 0.10
"""Residual rms above this fraction of the measured current: warning."""
OUTLIER_WARNING_REL = 0.10
"""Outliers above this fraction of the reports used: warning."""
RATIO_LABELS = ("fric", "visc", "drag", "iner")
"""The four motor current ratios (CurrentFitState's friction, viscous, drag, inertia)."""
CELL = 13
"""Characters of one ratio ('fric 207±24% ') on the motor lines."""


def residual_fraction(fit: ModelFit, measured_a: float | None) -> float | None:
    """The residual rms as a fraction of the measured current (None when either is unknown)."""
    cur = fit.current
    if cur is None or cur.residual_rms_a is None or measured_a is None:
        return None
    if not (math.isfinite(measured_a) and math.isfinite(cur.residual_rms_a)):
        return None
    if measured_a == 0.0:
        return math.inf if cur.residual_rms_a > 0 else 0.0
    return cur.residual_rms_a / abs(measured_a)


def outlier_fraction(fit: ModelFit) -> float | None:
    """Outliers as a fraction of the reports used (None before any report)."""
    cur = fit.current
    if cur is None or (cur.updates == 0 and cur.outliers == 0):
        return None
    return math.inf if cur.updates == 0 else cur.outliers / cur.updates


def shorten(text: str, width: int, lines: int = 1) -> list[str]:
    """``text`` in at most ``lines`` lines of ``width``, the last ending in '…' when cut."""
    width = max(width, 2)
    wrapped = textwrap.wrap(text, width, break_on_hyphens=False) or [""]
    if len(wrapped) <= lines:
        return wrapped
    kept = wrapped[:lines]
    rest = " ".join(wrapped[lines - 1 :])
    kept[-1] = rest[: width - 1].rstrip() + "…"
    return kept


def choose(width: int, *variants: Text) -> Text:
    """The first of ``variants`` (longest first) that fits in ``width``; else the last."""
    for v in variants:
        if v.cell_len <= width:
            return v
    return variants[-1]


def _pct(value: float, prior: float) -> float | None:
    if prior == 0.0 or not (math.isfinite(value) and math.isfinite(prior)):
        return None
    return 100.0 * value / prior


class ModelPanel(Panel):
    DEFAULT_CSS = """
    ModelPanel { min-width: 30; }
    """
    TITLE = "model fit"

    def level(self, snap: Snapshot) -> str:
        fit = snap.model_fit
        if fit is None:
            return "unknown"
        measured = None if snap.prediction is None else snap.prediction.measured_current_a
        res = residual_fraction(fit, measured)
        out = outlier_fraction(fit)
        if (res is not None and res > RESIDUAL_WARNING_REL) or (
            out is not None and out > OUTLIER_WARNING_REL
        ):
            return "warning"
        return "ok"

    def watch_snapshot(self, snap: Snapshot) -> None:
        super().watch_snapshot(snap)
        # the percentages are of the profile's values (the vehicle's file, before learning)
        self.border_subtitle = "% of profile" if snap.model_fit is not None else ""

    def draw(self, snap: Snapshot, width: int, height: int) -> RenderableType:
        fit = snap.model_fit
        if fit is None:
            return waiting()
        measured = None if snap.prediction is None else snap.prediction.measured_current_a
        body = self._body(fit, measured, width)
        t = Text(no_wrap=True, overflow="ellipsis")
        head = "adapting" if fit.adapting else "not adapting"
        note_lines = shorten(f"{head}: {fit.note}", width, max(height - len(body), 1))
        for i, line in enumerate(note_lines):
            if i:
                t.append("\n")
            if i == 0 and line.startswith(head):
                t.append(head, style="bold green" if fit.adapting else "bold")
                t.append(line[len(head) :], style="dim")
            else:
                t.append(line, style="dim")
        for row in body[: max(height - 1, 0)]:
            t.append("\n")
            t.append_text(row)
        return t

    def _body(self, fit: ModelFit, measured_a: float | None, width: int) -> list[Text]:
        lines: list[Text] = []
        cur = fit.current
        if cur is None:
            lines.append(
                choose(
                    width,
                    Text.assemble(("current ", "dim"), "the profile's (no reports yet)"),
                    Text.assemble(("current ", "dim"), "the profile's"),
                )
            )
        else:
            lines.append(self._residual(fit, measured_a, width))
            out = outlier_fraction(fit)
            bad = out is not None and out > OUTLIER_WARNING_REL
            line = Text.assemble(
                (f"{cur.updates}", "bold"),
                (" reports · ", "dim"),
                (f"{cur.outliers}", "bold yellow" if bad else "bold"),
                (" outliers", "dim"),
            )
            if out is not None and math.isfinite(out) and cur.outliers:
                share = f"{100 * out:.1f}" if out < 0.1 else f"{100 * out:.0f}"
                line = choose(
                    width, Text.assemble(line, (f" ({share}%)", "yellow" if bad else "dim")), line
                )
            lines.append(line)
            a, a_sigma, a_prior = cur.values[4], cur.sigmas[4], cur.prior[4]
            value = Text.assemble((f"{a:.1f}", "bold"), f"±{a_sigma:.1f} A")
            lines.append(
                choose(
                    width,
                    Text.assemble(
                        ("avionics ", "dim"), value, (f" · profile {a_prior:.1f} A", "dim")
                    ),
                    Text.assemble(("avionics ", "dim"), value, (f" · prof {a_prior:.1f}", "dim")),
                    Text.assemble(("avion ", "dim"), value, (f" · prof {a_prior:.1f}", "dim")),
                    Text.assemble(("avionics ", "dim"), value),
                )
            )
            lines.extend(self._ratios(fit, width))
        pk = fit.pack
        if pk is None:
            lines.append(
                choose(
                    width,
                    Text.assemble(("pack ", "dim"), "the profile's (no % reported yet)"),
                    Text.assemble(("pack ", "dim"), "the profile's (no % yet)"),
                    Text.assemble(("pack ", "dim"), "the profile's"),
                )
            )
        else:
            value = Text.assemble(
                (f"{pk.drawable_as:.0f}", "bold"), f"±{pk.drawable_sigma_as:.0f} As"
            )
            pct = _pct(pk.drawable_as, pk.prior_drawable_as)
            share = "" if pct is None else f" · {pct:.0f}%"
            # of the prior: the profile's, or the vehicle's own capacity parameter
            of = " of profile" if pk.prior_source == "profile" else " of its param"
            short = " of prof" if pk.prior_source == "profile" else " of param"
            lines.append(
                choose(
                    width,
                    Text.assemble(("per pack ", "dim"), value, (share, "bold"), (of, "dim")),
                    Text.assemble(("pack ", "dim"), value, (share, "bold"), (of, "dim")),
                    Text.assemble(("pack ", "dim"), value, (share, "bold"), (short, "dim")),
                    Text.assemble(("pack ", "dim"), value, (share, "bold")),
                )
            )
        return lines

    def _residual(self, fit: ModelFit, measured_a: float | None, width: int) -> Text:
        cur = fit.current
        assert cur is not None
        line = Text("resid ", style="dim")
        if cur.residual_rms_a is None:
            line.append("n/a")
            return line
        rel = residual_fraction(fit, measured_a)
        bad = rel is not None and rel > RESIDUAL_WARNING_REL
        line.append(f"{cur.residual_rms_a:.1f} A", style="bold yellow" if bad else "bold")
        line.append(" rms", style="dim")
        if rel is not None and math.isfinite(rel):
            line.append(f" ({100 * rel:.1f}%)", style="yellow" if bad else "")
        sigma = fit.model_current_sigma_a
        if sigma is not None and math.isfinite(sigma):
            line = choose(width, Text.assemble(line, (f" · model ±{sigma:.1f} A", "dim")), line)
        return line

    def _ratios(self, fit: ModelFit, width: int) -> list[Text]:
        """The motor's four current ratios as % of the profile's, ±1 sigma in %, as many
        to a line as fit."""
        cur = fit.current
        assert cur is not None
        cells: list[Text] = []
        for k, label in enumerate(RATIO_LABELS):
            cell = Text(f"{label} ", style="dim")
            pct = _pct(cur.values[k], cur.prior[k])
            sig = _pct(cur.sigmas[k], cur.prior[k])
            if pct is None or sig is None:
                cell.append(f"{cur.values[k]:.2g}", style="bold")  # no profile value to scale by
            else:
                cell.append(f"{pct:3.0f}", style="bold")
                cell.append(f"±{abs(sig):.0f}%")
            cells.append(cell)
        # all four on a line when they fit, else two by two (a 3 + 1 split reads badly)
        per_line = next((n for n in (4, 2) if n * CELL - 1 <= width), 1)
        lines = []
        for i in range(0, len(cells), per_line):
            line = Text()
            for j, cell in enumerate(cells[i : i + per_line]):
                if j:
                    line.append(" " * max(CELL - cells[i + j - 1].cell_len, 1))
                line.append_text(cell)
            lines.append(line)
        return lines
