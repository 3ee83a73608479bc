"""The model fit panel's text and border level for fixed snapshots (draw() output, no
terminal), and its colour in the app."""

from __future__ import annotations

import asyncio
from dataclasses import replace

import pytest

from uav_energy.dashboard.app import LiveDashboard
from uav_energy.dashboard.state import FixedState, Snapshot
from uav_energy.dashboard.widgets.model_panel import ModelPanel, shorten

from .fixtures import (
    MODEL_FIT,
    OK_PREDICTION,
    WARNING_MODEL_FIT,
    ok_snapshot,
    snapshot,
    warning_snapshot,
)


def text(snap: Snapshot, width: int = 26, height: int = 8) -> str:
    return ModelPanel().draw(snap, width, height).plain  # type: ignore[union-attr]


def test_the_numbers_learnt_appear_at_the_panels_width_in_the_layout():
    t = text(ok_snapshot(), 26, 8)
    lines = t.split("\n")
    assert len(lines) == 8 and all(len(line) <= 26 for line in lines)
    assert lines[0].startswith("adapting: current model")
    assert lines[1].endswith("…")  # the note, shortened to what is left
    assert "resid 1.2 A rms (1.8%)" in t  # 1.2 A of the 66.0 A measured
    assert "1234 reports · 3 outliers" in t
    assert "2.6±0.4 A" in t and "prof 2.0" in t  # avionics learnt vs the profile's
    # the motor's ratios as % of the profile's, +-1 sigma in %
    assert "fric 105±5%" in t and "visc  96±9%" in t
    assert "drag 106±9%" in t and "iner 100±30%" in t
    assert "pack 12450±150 As · 99%" in t  # drawable charge per pack, % of the profile's


def test_a_wider_panel_says_more_and_every_line_fits():
    t = text(ok_snapshot(), 46, 8)
    assert "model ±0.7 A" in t and "(0.2%)" in t
    assert "avionics 2.6±0.4 A · profile 2.0 A" in t
    assert "per pack 12450±150 As · 99% of profile" in t
    assert "fric 105±5%  visc  96±9%\ndrag" in t  # two by two, not 3 + 1
    assert "iner 100±30%" in text(ok_snapshot(), 60, 8).split("\n")[-2]  # four on a line
    for width in range(26, 80, 3):  # 26: inside the panel at 100 columns, the least
        for height in (4, 8, 12):
            lines = text(ok_snapshot(), width, height).split("\n")
            assert len(lines) <= height
            assert all(len(line) <= width for line in lines), (width, height)


def test_waiting_for_data_before_any_fit():
    assert text(Snapshot()) == "waiting for data"
    assert text(snapshot(OK_PREDICTION, model_fit=None)) == "waiting for data"
    assert ModelPanel().level(Snapshot()) == "unknown"


def test_what_is_not_learnt_yet_says_so():
    fit = replace(MODEL_FIT, current=None, pack=None, model_current_sigma_a=None)
    t = text(snapshot(model_fit=fit), 40, 8)
    assert "current the profile's (no reports yet)" in t
    assert "pack the profile's (no % reported yet)" in t
    assert ModelPanel().level(snapshot(model_fit=fit)) == "ok"
    off = replace(fit, adapting=False, note="off (--adapt off): the profile is trusted")
    assert text(snapshot(model_fit=off), 60, 8).startswith(
        "not adapting: off (--adapt off): the profile is trusted"
    )


def test_the_level_warns_on_a_large_residual_or_many_outliers():
    panel = ModelPanel()
    assert panel.level(ok_snapshot()) == "ok"
    assert panel.level(warning_snapshot()) == "warning"  # both: 14% residual, 13% outliers
    cur = MODEL_FIT.current
    assert cur is not None
    big_residual = replace(MODEL_FIT, current=replace(cur, residual_rms_a=6.7))  # 10.2% of 66 A
    assert panel.level(snapshot(model_fit=big_residual)) == "warning"
    assert (
        panel.level(
            snapshot(model_fit=replace(MODEL_FIT, current=replace(cur, residual_rms_a=6.5)))
        )
        == "ok"
    )
    outliers = replace(MODEL_FIT, current=replace(cur, outliers=124))  # 10.05% of 1234
    assert panel.level(snapshot(model_fit=outliers)) == "warning"
    assert (
        panel.level(snapshot(model_fit=replace(MODEL_FIT, current=replace(cur, outliers=123))))
        == "ok"
    )
    t = text(warning_snapshot(), 26, 8)
    assert "resid 9.5 A rms (14.4%)" in t and "240 reports · 31 outliers" in t
    assert "(13%)" in text(warning_snapshot(), 40, 8)
    assert WARNING_MODEL_FIT.pack is None and "pack the profile's" in t


@pytest.mark.parametrize(
    ("state", "level"),
    [(ok_snapshot, "-ok"), (warning_snapshot, "-warning"), (Snapshot, "-unknown")],
)
def test_the_panel_is_in_the_layout_with_its_level(state, level):  # type: ignore[no-untyped-def]
    async def body() -> None:
        app = LiveDashboard(FixedState(state()), title="udpin:127.0.0.1:14550")
        async with app.run_test(size=(100, 30)) as pilot:
            await pilot.pause(0.1)
            panel = app.query_one("#model", ModelPanel)
            assert panel.has_class(level)
            assert panel.size.width >= 26 and panel.size.height >= 8

    asyncio.run(body())


def test_shorten_cuts_the_last_line_with_an_ellipsis():
    assert shorten("one two three four", 9, 2) == ["one two", "three fo…"]
    assert shorten("one two", 9, 2) == ["one two"]
    assert shorten("", 9) == [""]
