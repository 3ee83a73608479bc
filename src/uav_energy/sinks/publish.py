"""Publish the predictions back over MAVLink, so QGroundControl / Mission Planner show them:
BATTERY_STATUS with time_remaining (s) and NAMED_VALUE_FLOAT values, at 1 Hz, from the
vehicle's system id and the onboard-computer component (191), as a companion would."""

from __future__ import annotations

import math

from uav_energy.estimator.estimate import Estimate
from uav_energy.estimator.prediction import Prediction
from uav_energy.mavlink import encode
from uav_energy.mavlink.connection import Link

MAV_COMP_ID_ONBOARD_COMPUTER = 191
NAMES = {
    "t_rem": "remaining_flight_time_s",
    "t_resv": "remaining_flight_time_to_reserve_s",
    "mis_marg": "mission_margin_s",
    "ret_marg": "return_margin_s",
    "dlc_ps": "dlc_required_source_power_w",
}


class PredictionPublisher:
    def __init__(
        self, url: str, *, system_id: int, allow_remote: bool = False, period_s: float = 1.0
    ) -> None:
        self.link = Link(
            url,
            source_system=system_id,
            source_component=MAV_COMP_ID_ONBOARD_COMPUTER,
            allow_remote=allow_remote,
        )
        self.period_ns = int(period_s * 1e9)
        self._next_ns = 0
        self.sent = 0

    def write(self, estimate: Estimate) -> None:
        """The sink protocol: publish the estimate's prediction (at most once a period)."""
        self.publish(estimate.prediction, estimate.context.elapsed_ms)

    def publish(self, p: Prediction, boot_ms: int) -> None:
        if p.time_ns < self._next_ns:
            return
        self._next_ns = p.time_ns + self.period_ns
        remaining = p.remaining_flight_time_s
        self.link.send(
            encode.battery_status(
                battery_id=0,
                cell_voltages_v=[],
                current_a=p.battery_current_a,
                consumed_mah=p.consumed_model_as / 3.6,
                consumed_energy_j=0.0,
                remaining_pct=100.0 * p.state_of_charge,
                time_remaining_s=remaining
                if remaining is not None and math.isfinite(remaining)
                else 0.0,
            )
        )
        for name, attr in NAMES.items():
            v = getattr(p, attr)
            if v is not None and math.isfinite(v):
                self.link.send(
                    encode.named_value_float(time_boot_ms=boot_ms, name=name, value=float(v))
                )
        self.sent += 1

    def close(self) -> None:
        self.link.close()
