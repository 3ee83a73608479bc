"""`plan --plot`: the route by state of charge with the point of no return, and the charge
against time, written through the output guard (beside, then renamed)."""

from __future__ import annotations

import pytest

from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import plan_mission
from uav_energy.planner.figure import plan_figure

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(("name", "has_pnr"), [("survey", True), ("paper", False)])
def test_the_plan_figure_is_a_png_with_or_without_a_point_of_no_return(tmp_path, name, has_pnr):
    plan = plan_mission(load_mission(name), PHANTOM2_E300)
    assert (plan.point_of_no_return is not None) is has_pnr
    out = plan_figure(plan, tmp_path / f"{name}.png")
    assert out.read_bytes()[:8] == PNG
    assert [p.name for p in tmp_path.iterdir()] == [f"{name}.png"]  # no partial file left
