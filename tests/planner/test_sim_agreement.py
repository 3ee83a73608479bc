"""The same numbers everywhere: the simulator, flying a mission with a profile, completes it
when `plan` says and drawing the charge `plan` prices (the acceptance asks 1%; the simulator
flies the same six-stage legs and hovers with the same model, so they agree to ~1e-12), and
where the packs run dry first, they run dry when `plan` says (1%: the planner takes the DLC
harvest along a leg by Simpson's rule, the simulator at every physics step)."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_energy.missions import GeoOrigin, Mission, Waypoint, load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import plan_mission
from uav_energy.sim.flight import FlightEngine, SimOptions

V = PHANTOM2_E300
REL = 0.01
"""The acceptance's 1%."""


def _fly(mission: Mission, packs: int | None, limit_s: float = 4 * 3600.0) -> FlightEngine:
    """The flight engine run until the mission completes or the packs run dry."""
    engine = FlightEngine(V, mission, SimOptions(pack_count=packs))
    while engine.mission_complete is None and engine.empty_time_s is None:
        engine.advance(30.0)
        assert engine.t < limit_s, "neither complete nor empty"
    return engine


def _assert_agree(mission: Mission, packs: int | None) -> tuple[float, float]:
    """The simulator and the planner agree (1%); the relative errors (time, charge) or
    (empty time, nan) where the packs run dry first."""
    engine = _fly(mission, packs)
    plan = plan_mission(mission, V, packs=packs)
    done = engine.mission_complete
    if done is None:
        assert plan.empty_time_s is not None, "the simulator's packs ran dry, the plan's did not"
        assert engine.empty_time_s is not None
        assert engine.empty_time_s == pytest.approx(plan.empty_time_s, rel=REL)
        return engine.empty_time_s / plan.empty_time_s - 1.0, math.nan
    assert plan.empty_time_s is None or plan.empty_time_s >= plan.total_time_s * (1 - REL)
    assert done.time_s == pytest.approx(plan.total_time_s, rel=REL)
    assert done.charge_as == pytest.approx(plan.total_charge_as, rel=REL)
    return done.time_s / plan.total_time_s - 1.0, done.charge_as / plan.total_charge_as - 1.0


def test_the_paper_experiment_completes_when_and_with_the_charge_plan_prices():
    t_err, q_err = _assert_agree(load_mission("paper"), None)
    assert abs(t_err) < 1e-9 and abs(q_err) < 1e-9  # the same model, leg for leg


def _fly_power_balance(mission: Mission, packs: int | None) -> FlightEngine:
    engine = FlightEngine(V, mission, SimOptions(current_mode="power_balance", pack_count=packs))
    while engine.mission_complete is None and engine.empty_time_s is None:
        engine.advance(30.0)
    return engine


def test_in_the_power_balance_the_paper_experiment_draws_the_charge_plan_prices():
    """Both draw the power at the flying pack's voltage (model.power_balance: the simulator
    per 0.02 s step, the planner per stage and hold): measured 3698.72793 As both, 1e-8
    apart (at the nominal 11.1 V the plan priced 4140.8 As, 11.9% more)."""
    mission = load_mission("paper")
    engine = _fly_power_balance(mission, None)
    plan = plan_mission(mission, V, current_mode="power_balance")
    assert engine.mission_complete is not None
    assert engine.mission_complete.time_s == pytest.approx(plan.total_time_s, rel=1e-9)
    assert engine.mission_complete.charge_as == pytest.approx(plan.total_charge_as, rel=1e-7)


@pytest.mark.slow
def test_in_the_power_balance_the_survey_on_three_packs_draws_the_charge_plan_prices():
    """Two hand-overs, each pack flown from 12.6 V down to 9.9 V: measured 86201.1963 As
    both, 8e-10 apart (at the nominal voltage the plan priced 87390.8 As)."""
    mission = load_mission("survey")
    engine = _fly_power_balance(mission, 3)
    plan = plan_mission(mission, V, packs=3, current_mode="power_balance")
    assert engine.mission_complete is not None
    assert engine.mission_complete.time_s == pytest.approx(plan.total_time_s, rel=1e-9)
    assert engine.mission_complete.charge_as == pytest.approx(plan.total_charge_as, rel=1e-7)


@pytest.mark.slow
def test_in_the_power_balance_the_survey_on_two_packs_runs_dry_when_plan_says():
    """The current rises as each pack's voltage falls: dry at 450.854 s (simulator) vs
    450.855 s (planner: the DLC harvest along a leg by Simpson's rule, as in the paper mode)."""
    mission = load_mission("survey")
    engine = _fly_power_balance(mission, 2)
    plan = plan_mission(mission, V, packs=2, current_mode="power_balance")
    assert engine.mission_complete is None
    assert plan.empty_time_s is not None and engine.empty_time_s is not None
    assert engine.empty_time_s == pytest.approx(plan.empty_time_s, rel=1e-4)


@pytest.mark.slow
def test_the_survey_on_three_packs_completes_when_and_with_the_charge_plan_prices():
    t_err, q_err = _assert_agree(load_mission("survey"), 3)
    assert abs(t_err) < 1e-9 and abs(q_err) < 1e-9


@pytest.mark.slow
def test_the_survey_on_two_packs_runs_dry_when_plan_says():
    mission = load_mission("survey")
    engine = _fly(mission, 2)
    assert engine.mission_complete is None
    plan = plan_mission(mission, V, packs=2)
    assert plan.empty_time_s is not None and engine.empty_time_s is not None
    # 598.635 s (planner) vs 598.639 s (simulator): the DLC harvest along the legs
    assert engine.empty_time_s == pytest.approx(plan.empty_time_s, rel=1e-4)


ORIGIN = GeoOrigin(45.0, -75.0, 100.0)


@st.composite
def missions(draw: st.DrawFn) -> Mission:
    """A few legs of varied lengths (1 m .. 400 m), altitudes (2 .. 120 m) and holds (0 ..
    60 s), comm loads, a mild wind, and sometimes a DLC source at home."""
    up0 = draw(st.floats(2.0, 120.0))
    pos = (0.0, 0.0, up0)
    waypoints = []
    for _ in range(draw(st.integers(1, 5))):
        length = draw(st.floats(1.0, 400.0))
        heading = draw(st.floats(0.0, 2.0 * math.pi))
        up = draw(st.floats(2.0, 120.0))
        pos = (pos[0] + length * math.sin(heading), pos[1] + length * math.cos(heading), up)
        hold = draw(st.sampled_from([0.0, 0.0, 1.5, 10.0, 60.0]))
        comm = draw(st.sampled_from([None, 0.0, 8.0]))
        waypoints.append(Waypoint(pos, hold, comm))
    wind = (draw(st.floats(-3.0, 3.0)), draw(st.floats(-3.0, 3.0)), 0.0)
    dlc = draw(st.booleans())
    return Mission(
        name="random",
        origin=ORIGIN,
        start_m=(0.0, 0.0, up0),
        waypoints=tuple(waypoints),
        wind_force_n=wind,
        comm_power_w=draw(st.sampled_from([0.0, 5.0])),
        travel_comm_power_w=draw(st.sampled_from([0.0, 1.0])),
        dlc_source_m=(0.0, 0.0, 0.0) if dlc else None,
        dlc_source_power_w=300.0 if dlc else None,
    )


@settings(max_examples=25, deadline=None, derandomize=True)
@given(mission=missions(), packs=st.sampled_from([1, 2]))
def test_random_missions_complete_when_and_with_the_charge_plan_prices(mission, packs):
    _assert_agree(mission, packs)


@pytest.mark.slow
@settings(max_examples=200, deadline=None, derandomize=True)
@given(mission=missions(), packs=st.sampled_from([1, 2]))
def test_many_random_missions_complete_when_and_with_the_charge_plan_prices(mission, packs):
    _assert_agree(mission, packs)


WAYPOINTS_EVERY_ITEM = "\n".join(
    [
        "QGC WPL 110",
        "0\t1\t0\t16\t0\t0\t0\t0\t45.0\t-75.0\t100\t1",  # home, AMSL
        "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t25\t1",  # takeoff from the ground to 25 m
        "2\t0\t3\t178\t1\t8\t-1\t0\t0\t0\t0\t1",  # DO_CHANGE_SPEED: ignored, said why
        "3\t0\t3\t16\t4\t0\t0\t0\t45.0009\t-75.0\t25\t1",  # waypoint, 4 s hold
        "4\t0\t0\t16\t0\t0\t0\t0\t45.0009\t-74.9987\t140\t1",  # AMSL: 40 m up
        "5\t0\t3\t18\t2\t0\t12\t0\t45.0\t-74.9987\t30\t1",  # 2 turns of 12 m: 36 s
        "6\t0\t2\t177\t3\t1\t0\t0\t0\t0\t0\t1",  # back to item 3, once
        "7\t0\t3\t19\t6\t0\t0\t0\t45.0004\t-74.9994\t20\t1",  # loiter 6 s
        "8\t0\t2\t20\t0\t0\t0\t0\t0\t0\t0\t1",  # RTL
    ]
)


def test_a_waypoints_file_with_every_item_is_flown_as_plan_prices_it(tmp_path):
    path = tmp_path / "every_item.waypoints"
    path.write_text(WAYPOINTS_EVERY_ITEM + "\n", encoding="utf-8")
    mission = load_mission(path)
    assert mission.start_m == (0.0, 0.0, 0.0)  # on the ground: the takeoff climbs
    assert [w.seq for w in mission.waypoints] == [1, 3, 4, 5, 3, 4, 5, 7, 8, 8]
    t_err, q_err = _assert_agree(mission, None)
    assert abs(t_err) < 1e-9 and abs(q_err) < 1e-9


def test_sim_json_flies_a_waypoints_file_to_what_plan_json_prices(tmp_path, capsys):
    from uav_energy.cli import main

    path = tmp_path / "every_item.waypoints"
    path.write_text(WAYPOINTS_EVERY_ITEM + "\n", encoding="utf-8")
    sim_args = ["sim", "--mission", str(path), "--speed", "0", "--duration", "400"]
    assert main([*sim_args, "--connect", "udpout:127.0.0.1:9", "--json", "--quiet"]) == 0
    flown = json.loads(capsys.readouterr().out)
    assert main(["plan", str(path), "--json"]) == 0
    planned = json.loads(capsys.readouterr().out)
    assert flown["mission_incomplete_reason"] is None
    assert flown["mission_complete_time_s"] == pytest.approx(planned["total_time_s"], rel=1e-9)
    assert flown["mission_complete_charge_as"] == pytest.approx(
        planned["total_charge_as"], rel=1e-9
    )


def test_the_monitor_replaying_that_flight_prices_what_plan_does_lap_after_lap(tmp_path):
    """The simulator's recording of the file, replayed with the file as the mission: at
    take-off the monitor's remaining mission is plan's total; all along, the time flown plus
    the time left stays near it (within 3%: each re-price plans the current leg from rest),
    so the jump's second lap is not priced as a first one (which would add ~70 s)."""
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.logfile.writer import LogWriter
    from uav_energy.missions.builtin import load_mission_source
    from uav_energy.pipeline import replay_log
    from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig
    from uav_energy.sinks.base import Callback

    path = tmp_path / "every_item.waypoints"
    path.write_text(WAYPOINTS_EVERY_ITEM + "\n", encoding="utf-8")
    source = load_mission_source(path)
    mission = source.mission
    record = tmp_path / "flight.mcap"
    config = VehicleConfig(
        connect="udpout:127.0.0.1:9", speed=0.0, duration_s=180.0, start_unix_s=1.8e9
    )
    sim = SyntheticVehicle(V, mission, SimOptions(), config, items=source.items)  # as `sim`
    with LogWriter(record, source="test") as writer:
        sim.writer = writer
        sim.write_truth_summary(sim.run())
    sim.link.close()
    preds = []
    replay_log(
        record,
        MonitorConfig(mission=mission),
        sinks=[Callback(lambda e: preds.append(e.prediction))],
    )
    plan = plan_mission(mission, V)
    priced = [p for p in preds if p.mission_remaining_time_s is not None]
    assert priced[0].mission_remaining_time_s == pytest.approx(plan.total_time_s, rel=1e-9)
    assert priced[0].mission_remaining_charge_as == pytest.approx(plan.total_charge_as, rel=1e-9)
    during = [p.elapsed_s + p.mission_remaining_time_s for p in priced if p.elapsed_s < 170.0]
    assert len(during) > 1000
    assert all(t == pytest.approx(plan.total_time_s, rel=0.03) for t in during)


def test_in_the_power_balance_the_monitor_prices_at_take_off_the_charge_plan_does(tmp_path):
    """The simulator's power-balance flight of the file, replayed in the power balance: the
    monitor's first remaining-mission charge is plan's, 20694 As (both draw the power at the
    packs' voltages from full; measured 9e-5 apart: the charge the monitor's packs gave in the
    0.1 s before its first price, 1.2 mV less on the way)."""
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.logfile.writer import LogWriter
    from uav_energy.missions.builtin import load_mission_source
    from uav_energy.pipeline import replay_log
    from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig
    from uav_energy.sinks.base import Callback

    path = tmp_path / "every_item.waypoints"
    path.write_text(WAYPOINTS_EVERY_ITEM + "\n", encoding="utf-8")
    source = load_mission_source(path)
    mission = source.mission
    record = tmp_path / "flight.mcap"
    config = VehicleConfig(
        connect="udpout:127.0.0.1:9", speed=0.0, duration_s=10.0, start_unix_s=1.8e9
    )
    options = SimOptions(current_mode="power_balance")
    sim = SyntheticVehicle(V, mission, options, config, items=source.items)
    with LogWriter(record, source="test") as writer:
        sim.writer = writer
        sim.write_truth_summary(sim.run())
    sim.link.close()
    preds = []
    replay_log(
        record,
        MonitorConfig(mission=mission, current_mode="power_balance"),
        sinks=[Callback(lambda e: preds.append(e.prediction))],
    )
    plan = plan_mission(mission, V, current_mode="power_balance")
    first = next(p for p in preds if p.mission_remaining_time_s is not None)
    assert first.mission_remaining_time_s == pytest.approx(plan.total_time_s, rel=1e-9)
    assert first.mission_remaining_charge_as == pytest.approx(plan.total_charge_as, rel=2e-4)
