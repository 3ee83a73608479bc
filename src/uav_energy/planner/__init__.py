"""Planning before the flight: a mission priced from the ground with the monitor's own
pricer (:mod:`uav_energy.estimator.mission_cost`) and pack model (:mod:`uav_energy.model.pack`).

- :mod:`.wind`: a steady wind (speed, the bearing it blows from) as a drag force.
- :mod:`.pricing`: the legs priced and flown on the packs (to the reserve, and to empty).
- :mod:`.no_return`: the point of no return.
- :mod:`.mission_plan`: :func:`plan_mission`, the whole as one record.
- :mod:`.report`: the table and the JSON; :mod:`.figure`: the PNG.
"""

from uav_energy.planner.mission_plan import MissionPlan, plan_mission
from uav_energy.planner.wind import Wind, parse_wind

__all__ = ["MissionPlan", "Wind", "parse_wind", "plan_mission"]
