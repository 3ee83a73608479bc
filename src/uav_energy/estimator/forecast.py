"""Predictions from the monitor's state: the remaining mission, the safe return, DLC needs
and the confidence band. A :class:`Forecaster` is owned by one monitor: it keeps the last
price of the mission (re-priced once a period), the cache of the mission's fixed costs, the
"return now" latch and the alerts these raise (through the callback it is given). It reads
the monitor's state through :class:`MonitorState`, a protocol: this module does not import
the monitor."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from uav_energy.errors import InfeasibleError
from uav_energy.estimator.adaptation import Adaptation
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.load_source import CURRENT_ONLY
from uav_energy.estimator.load_spread import LoadSpread
from uav_energy.estimator.mission_cost import (
    Cost,
    FixedPartCache,
    RouteSpec,
    price_routes,
    return_spec,
)
from uav_energy.estimator.phase_currents import PhaseCurrents, StageCurrents
from uav_energy.estimator.prediction import Band
from uav_energy.estimator.route import Route, RouteTracker
from uav_energy.estimator.stats import Ema, ErrorStats
from uav_energy.model import dlc
from uav_energy.model.motor import MotorCoefficients
from uav_energy.model.pack import PackBank, PackCells, flight_time_s, run_profile_flight
from uav_energy.model.params import VehicleParams
from uav_energy.model.power_balance import (
    Balance,
    balance_of,
    flight_time_at_power_s,
    profile_charge_as,
    run_profile_at_power,
)

NS = 1_000_000_000
BAND_Z = 1.645
"""The bands are 90% two-sided (normal quantile 0.95)."""
UNMODELLED_REL = 0.002
DRIFT_CURRENT_REL = 0.03
"""Without a learnt current model, the model current is taken as uncertain by 3% while the
packs go unreported."""


class MonitorState(Protocol):
    """What a :class:`Forecaster` reads of its monitor (read only)."""

    @property
    def config(self) -> MonitorConfig: ...

    @property
    def vehicle(self) -> VehicleParams: ...

    @property
    def coeffs(self) -> MotorCoefficients: ...

    @property
    def route(self) -> RouteTracker: ...

    @property
    def position(self) -> tuple[float, float, float] | None: ...

    @property
    def charge_a(self) -> float: ...

    @property
    def current_error(self) -> ErrorStats: ...

    @property
    def load(self) -> Ema: ...

    @property
    def rpm_noise(self) -> Ema: ...

    @property
    def speeds(self) -> Sequence[float]: ...

    @property
    def empty(self) -> bool: ...

    @property
    def last_seen_ns(self) -> dict[str, int]: ...

    @property
    def bank(self) -> PackBank: ...

    @property
    def cells(self) -> PackCells: ...

    @property
    def reserve_as(self) -> float: ...

    @property
    def adaptation(self) -> Adaptation: ...

    @property
    def load_source(self) -> str: ...

    @property
    def load_spread(self) -> LoadSpread: ...

    @property
    def phase_currents(self) -> PhaseCurrents: ...

    def current_scale(self) -> float: ...

    def external_force_n(self) -> np.ndarray: ...

    def dlc_source(self) -> tuple[float, float, float] | None: ...

    def dlc_source_power_w(self) -> float | None: ...

    def elapsed_s(self, t_ns: int | None = None) -> float: ...


Alert = Callable[[str, str, str], None]
"""(kind, severity, message): raises an alert once per kind."""


NO_MODEL_CURRENT = (
    "no load: the data has neither rotor speeds nor a measured battery current "
    "(log ESC rpm, motor outputs or the battery current)"
)


def scaled(cost: Cost | None, k: float) -> Cost | None:
    """``cost`` with every current (and the energy) multiplied by ``k``: the model's
    phase currents scaled to what the vehicle draws (current only)."""
    if cost is None or k == 1.0:
        return cost
    return Cost(
        cost.time_s,
        cost.energy_j * k,
        cost.charge_as * k,
        tuple((i * k, d) for i, d in cost.segments),
        cost.end_hover_current_a * k,
    )


def drawn_at_the_packs(cost: Cost | None, bank: PackBank, balance: Balance) -> Cost | None:
    """``cost`` with its charge as the power balance draws it from ``bank``: at the packs'
    voltages along the way (its currents are priced at the nominal voltage)."""
    if cost is None:
        return None
    return replace(cost, charge_as=profile_charge_as(bank, cost.segments, balance))


@dataclass
class Priced:
    time_ns: int
    cost: Cost | None
    feasible: bool | None
    margin_s: float | None
    margin_band_s: Band | None
    note: str = ""
    return_cost: Cost | None = None


class Forecaster:
    """The predictions that look ahead, for one monitor (see the module)."""

    def __init__(self, alert: Alert) -> None:
        self._alert = alert
        self.priced: Priced | None = None
        """The last price of the rest of the mission (and of the return)."""
        self.return_now = False
        """Latched once the return margin went negative."""
        self.fixed_costs = FixedPartCache()

    def band(self, mon: MonitorState, remaining: float, evidence_s: float) -> Band | None:
        """The remaining flight time's 90% band (``BAND_Z`` sigma of
        :func:`relative_uncertainty`)."""
        if evidence_s < mon.config.min_evidence_s or not math.isfinite(remaining):
            return None
        u = min(BAND_Z * relative_uncertainty(mon, remaining), 0.9)
        return Band(remaining / (1.0 + u), remaining / (1.0 - u))

    def priced_mission(self, mon: MonitorState, now_ns: int) -> Priced:
        """The rest of the mission priced now, or the last price if it is less than a
        period old and nothing changed."""
        last = self.priced
        waiting = last is not None and last.cost is None and last.feasible is None
        changed = mon.route.take_change()
        due = last is None or (now_ns - last.time_ns) / NS >= mon.config.mission_period_s or changed
        route = mon.route.remaining(mon.position, now_ns) if due or waiting else None
        if last is not None and not due and route is None:
            return last  # priced less than a period ago (or nothing to price yet)
        k = mon.current_scale()
        stages = StageCurrents(mon.phase_currents, k) if mon.load_source == CURRENT_ONLY else None
        mission_cost, return_cost, error = self._costs(mon, route, stages)
        if stages is None:
            mission_cost, return_cost = scaled(mission_cost, k), scaled(return_cost, k)
            balance = balance_of(mon.vehicle, mon.config.current_mode)
            if balance is not None:  # the charges as drawn at the packs' voltages from now on
                mission_cost = drawn_at_the_packs(mission_cost, mon.bank, balance)
                return_cost = drawn_at_the_packs(return_cost, mon.bank, balance)
        # current only: the learnt currents are the battery's as measured, at its voltage
        priced = self._price(mon, mission_cost, error, now_ns)
        priced.return_cost = return_cost
        if stages is not None and not priced.note:
            priced.note = stages.pricing().note()
        self.priced = priced
        return priced

    def _costs(
        self, mon: MonitorState, route: Route | None, stages: StageCurrents | None = None
    ) -> tuple[Cost | None, Cost | None, InfeasibleError | None]:
        """The cost of the rest of the mission and of the return (None where there is
        nothing to price or the leg cannot be flown), both from one leg plan when both can
        be flown; and why the mission cannot be flown, if it cannot. ``stages``: the
        currents learnt per phase (current only) in place of the model's."""
        if mon.position is None:
            return None, None, None
        c = mon.config
        specs = []
        if route is not None:
            specs.append(route.spec())
        target = mon.route.return_point(c.return_target, mon.dlc_source())
        if target is not None:
            specs.append(return_spec(target, mon.route.travel_comm(c)))
        force = mon.external_force_n()
        position = mon.position

        def priced(chosen: list[RouteSpec]) -> list[Cost]:
            return price_routes(
                mon.vehicle,
                mon.coeffs,
                c.current_mode,
                position,
                force,
                chosen,
                cache=self.fixed_costs,
                stage_currents=stages,
            )

        try:
            costs = priced(specs)
        except InfeasibleError:
            costs = []  # one of them cannot be flown: price each on its own
        if costs:
            mission = costs[0] if route is not None else None
            back = costs[-1] if target is not None else None
            return mission, back, None
        mission = back = None
        error = None
        if route is not None:
            try:
                mission = priced(specs[:1])[0]
            except InfeasibleError as err:
                error = err
        if target is not None:
            try:
                back = priced(specs[-1:])[0]
            except InfeasibleError:
                back = None
        return mission, back, error

    def _price(
        self, mon: MonitorState, cost: Cost | None, error: InfeasibleError | None, now_ns: int
    ) -> Priced:
        """Whether the rest of the mission (``cost``) can be flown with the reserve, and the
        margin with its band; ``error`` says why it cannot be flown at all."""
        if error is not None:
            self._alert("mission_infeasible", "critical", f"mission cannot be flown: {error}")
            return Priced(now_ns, None, False, None, None, str(error))
        if cost is None:
            return Priced(now_ns, None, None, None, None, "no mission")
        if mon.load_source == "none":
            # the packs' state comes from the load (rotor speeds or a measured current):
            # without one there is no evidence for a verdict (the mission's cost still stands)
            return Priced(now_ns, cost, None, None, None, NO_MODEL_CURRENT)
        c = mon.config
        balance = balance_of(mon.vehicle, c.current_mode)
        if balance is not None:  # drawn at the packs' voltages (model.power_balance)
            flown = run_profile_at_power(
                mon.bank, cost.segments, balance, mon.charge_a, mon.reserve_as
            )
            t_fail, bank_end = flown.failed_at_s, flown.bank
        else:
            t_fail, bank_end = run_profile_flight(
                mon.bank, list(cost.segments), mon.charge_a, mon.reserve_as
            )
        if t_fail is not None:
            margin = t_fail - cost.time_s
            feasible = False
        else:
            if balance is not None:
                margin = flight_time_at_power_s(
                    bank_end, cost.end_hover_current_a, balance, mon.charge_a, mon.reserve_as
                )
            else:
                margin = flight_time_s(
                    bank_end, cost.end_hover_current_a, mon.charge_a, mon.reserve_as
                )
            margin = margin if math.isfinite(margin) else 1e9
            feasible = True
        u = relative_uncertainty(mon, cost.time_s + max(margin, 0.0))
        spread = BAND_Z * u * (cost.time_s + max(margin, 0.0))
        band = (
            Band(margin - spread, margin + spread)
            if mon.elapsed_s(now_ns) >= c.min_evidence_s
            else None
        )
        if not feasible:
            self._alert(
                "mission_infeasible",
                "critical",
                f"mission cannot be finished with the reserve: short by {-margin:.0f} s",
            )
        return Priced(now_ns, cost, feasible, margin, band)

    def return_check(
        self, mon: MonitorState, remaining: float | None, priced: Priced
    ) -> tuple[float | None, float | None, float | None]:
        """Return time and charge, and the margin against the remaining flight time (PX4's
        safety factor and margin); latches "return now" once the margin goes negative."""
        cost = priced.return_cost
        if cost is None:
            return None, None, None
        if remaining is None:
            return cost.time_s, cost.charge_as, None
        c = mon.config
        margin = remaining - (c.safety_factor * cost.time_s + c.safety_margin_s)
        if margin < 0 and not self.return_now and not mon.empty:
            self.return_now = True
            self._alert(
                "return",
                "critical",
                f"return now: {remaining:.0f} s left, return needs {cost.time_s:.0f} s "
                f"x {c.safety_factor:g} + {c.safety_margin_s:g} s",
            )
        return cost.time_s, cost.charge_as, margin

    @staticmethod
    def dlc_needs(mon: MonitorState, priced: Priced) -> dict[str, Any]:
        return dlc_needs(mon, priced)


def _charge_variance(mon: MonitorState, load_a: float) -> float:
    """Variance (As^2) of the charge left: the reported packs' from the pack filter; a pack
    never reported is the profile's (or the learnt) full pack, uncertain by the drawable
    charge's relative sigma; and what the model current drew since the flying pack's last
    report (its uncertainty grows with the time without one: after a dropout the band
    widens)."""
    ad = mon.adaptation
    fit = ad.pack
    total = fit.total_available()
    var = 0.0 if total is None else total[1] ** 2
    unseen = sum(1 for i in range(len(mon.cells.y1)) if not fit.seen(i))
    if unseen:
        var += unseen * (fit.relative_sigma() * fit.drawable_as) ** 2
    last = mon.last_seen_ns.get("battery")
    now = max(mon.last_seen_ns.values(), default=None)
    if last is not None and now is not None and now > last:
        sigma_i = ad.model_current_sigma_a() or DRIFT_CURRENT_REL * abs(load_a)
        var += (sigma_i * (now - last) / NS) ** 2
    return var


def relative_uncertainty(mon: MonitorState, horizon_s: float | None = None) -> float:
    """1-sigma relative uncertainty of the remaining flight time: of the charge left and of
    the load behind it.

    - the charge: from the pack filter's covariance once the vehicle reported its packs,
      else the profile's drawable charge taken on trust (``PRIOR_DRAWABLE_REL_SIGMA``);
    - the load: the learnt current model's uncertainty at the operating point when adapting,
      else the model-vs-measured bias and its scatter (when the vehicle measures current);
      the rotor-speed noise carried through di/dv, and the load's own variability, each of
      the last two shrinking with the number of samples averaged;
    - a floor for what neither filter sees (``UNMODELLED_REL``);
    - current only (no rotor speeds, no current model): how the averaged load has foreseen
      the load that followed in this flight, over ``horizon_s`` (:mod:`.load_spread`)."""
    load = max(abs(mon.load.value), 1e-6)
    parts = [UNMODELLED_REL**2]
    ad = mon.adaptation
    if ad.on:
        y1 = sum(mon.cells.y1)
        if y1 > 0:
            parts.append(_charge_variance(mon, load) / (y1 * y1))
        sigma_i = ad.model_current_sigma_a()
        if sigma_i is not None:
            parts.append((sigma_i / load) ** 2)
    ce = mon.current_error
    if ce.count >= 5 and not (ad.on and ad.current.updates):
        parts.append(ce.relative_bias() ** 2 + ce.relative_variance() / max(ce.count, 1))
    n = max(mon.load.count, 1)
    if mon.rpm_noise.count > 2 and math.isfinite(mon.rpm_noise.value):
        sigma_v = math.sqrt(max(mon.rpm_noise.value, 0.0) / 2.0)
        seen = [x for x in mon.speeds if math.isfinite(x)]
        v = sum(seen) / len(seen) if seen else 0.0
        m = mon.vehicle.motor
        di_dv = (
            2 * m.drag_coefficient_n_m_s2_rad2 * v + m.viscous_damping_n_m_s_rad
        ) / m.torque_constant_n_m_a
        parts.append((4 * di_dv * sigma_v / load) ** 2 / n)
    parts.append(mon.load.variance() / load**2 / n)
    if mon.load_source == "current only":
        parts.append(mon.load_spread.relative_sigma(horizon_s) ** 2)
    return math.sqrt(sum(parts))


def dlc_needs(mon: MonitorState, priced: Priced) -> dict[str, Any]:
    """The DLC fields of a prediction: the source power, charging time and distance the
    rest of the mission needs."""
    out: dict[str, Any] = {
        "dlc_required_source_power_w": None,
        "dlc_required_source_power_feasible": None,
        "dlc_charging_time_needed_s": None,
        "dlc_max_source_distance_m": None,
    }
    cost = priced.cost
    src = mon.dlc_source()
    if cost is None or mon.position is None or src is None:
        return out
    b = mon.vehicle.battery
    usable = sum(max(y1 - mon.reserve_as, 0.0) for y1 in mon.cells.y1)
    deficit = max(cost.charge_as - usable, 0.0)
    if deficit == 0.0:
        out.update(
            dlc_required_source_power_w=0.0,
            dlc_required_source_power_feasible=True,
            dlc_charging_time_needed_s=0.0,
            dlc_max_source_distance_m=math.inf,
        )
        return out
    i_needed = deficit / max(cost.time_s, 1e-9)
    p0_needed = i_needed * b.nominal_voltage_v
    d = float(dlc.distance_m(mon.position, src))
    nu = float(dlc.transmission_efficiency(mon.vehicle.dlc, d))
    bound = float(dlc.max_source_power_w(mon.vehicle.dlc, nu, b.max_charge_power_w))
    feasible = p0_needed <= b.max_charge_power_w
    ps = float(dlc.source_power_for_w(mon.vehicle.dlc, min(p0_needed, b.max_charge_power_w), nu))
    out["dlc_required_source_power_w"] = min(ps, bound)
    out["dlc_required_source_power_feasible"] = feasible
    out["dlc_charging_time_needed_s"] = (
        deficit / b.max_charge_current_a if b.max_charge_current_a > 0 else None
    )
    src_power = mon.dlc_source_power_w()
    if src_power is not None:
        out["dlc_max_source_distance_m"] = dlc.max_distance_for_power_m(
            mon.vehicle.dlc, p0_needed, src_power
        )
    return out
