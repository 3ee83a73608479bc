"""The planner prices a mission as the monitor does at take-off: the same route, the same
pricer, the same packs. Judged on the monitor's first mission price in a replay of the
simulator's survey log (0.1 s into the flight, hovering at the start)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.pipeline import replay_log
from uav_energy.planner import plan_mission
from uav_energy.sinks.base import Callback

ROOT = Path(__file__).resolve().parents[2]
SURVEY_LOG = ROOT / "replay_logs" / "survey_drain.mcap"


def _first_mission_price(mission, packs=None):
    preds = []
    replay_log(
        SURVEY_LOG,
        MonitorConfig(mission=mission, pack_count=packs),
        end_s=1.0,
        sinks=[Callback(lambda e: preds.append(e.prediction))],
    )
    return next(p for p in preds if p.mission_remaining_time_s is not None)


def test_survey_totals_are_what_the_monitor_predicts_at_take_off():
    mission = load_mission("survey")
    first = _first_mission_price(mission)
    plan = plan_mission(mission, PHANTOM2_E300)
    assert first.elapsed_s <= 0.11
    # priced from where the vehicle is 0.1 s in; the acceptance asks 1%, they agree to 1e-6
    assert plan.total_time_s == pytest.approx(first.mission_remaining_time_s, rel=1e-6)
    assert plan.total_energy_j == pytest.approx(first.mission_remaining_energy_j, rel=1e-6)
    assert plan.total_charge_as == pytest.approx(first.mission_remaining_charge_as, rel=1e-6)
    assert plan.feasible is first.mission_feasible is False


def test_survey_margin_with_the_harvest_along_the_route_is_below_the_monitors():
    """The monitor keeps the DLC harvest of where the vehicle is (6.2 A above home) for the
    whole rest; the planner takes it where each leg is flown (2.6 A at the far corner), so
    its margin is lower, by about 6 s of 540."""
    mission = load_mission("survey")
    first = _first_mission_price(mission)
    plan = plan_mission(mission, PHANTOM2_E300)
    assert plan.margin_s < first.mission_margin_s
    assert plan.margin_s == pytest.approx(first.mission_margin_s, abs=10.0)


@pytest.mark.parametrize("packs", [2, 3])
def test_without_dlc_the_verdict_and_margin_are_the_monitors(packs):
    mission = dataclasses.replace(
        load_mission("survey"), dlc_source_m=None, dlc_source_power_w=None
    )
    first = _first_mission_price(mission, packs)
    plan = plan_mission(mission, PHANTOM2_E300, packs=packs)
    assert plan.feasible is first.mission_feasible
    assert plan.margin_s == pytest.approx(first.mission_margin_s, abs=0.5)  # 0.1 s flown


def test_the_packs_run_dry_when_the_simulators_did():
    """The simulator's truth (the harvest at every physics step, the packs stepped at its
    rate) empties the survey's two packs at 598.639 s (replay_logs/README.md)."""
    plan = plan_mission(load_mission("survey"), PHANTOM2_E300)
    assert plan.empty_time_s == pytest.approx(598.639, rel=1e-4)
