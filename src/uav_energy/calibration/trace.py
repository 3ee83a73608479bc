"""What the monitor did on a replayed log, as time series validation compares with the log.

:func:`trace_monitor` drives an :class:`~uav_energy.estimator.monitor.EnergyMonitor` through
the log as replay does and keeps, after every sample that set its load (whatever the rung:
an ESC rotor sample, a motor command the monitor turned into rotor speeds, or a measured
current that drives the packs, :mod:`uav_energy.estimator.load_source`), the model's
motor-current sum and battery current; after every prediction, its remaining flight time
and rung. The monitor owns the command -> speed conversion: the trace only reads the speeds
it made of them (``EnergyMonitor.speeds``), to judge whether they can be trusted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.dataset import FlightData
from uav_energy.estimator import load_source as rung
from uav_energy.estimator.monitor import EnergyMonitor

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class MonitorTrace:
    """Seconds since the log's start."""

    load_time_s: FloatArray
    """When a sample set the monitor's load."""
    motors_a: FloatArray
    """The model's motor-current sum then (0 on the current-only rung: no model)."""
    battery_a: FloatArray
    """The monitor's battery current then (the measured one on the current-only rung)."""
    prediction_time_s: FloatArray
    remaining_s: FloatArray
    """The predicted remaining flight time (NaN where none)."""
    prediction_rung: tuple[str, ...]
    """Each prediction's ``load_source``."""
    command_time_s: FloatArray
    command_speeds_rad_s: FloatArray
    """(n, 4) the rotor speeds the monitor made of each motor command that drove the load."""
    commands_note: str
    """How the monitor reads the commands (``CommandSpeeds.describe``)."""
    problem: str | None
    """Why the replay stopped early (a damaged log), else None."""

    def rung_shares(self, start_s: float, end_s: float) -> dict[str, float]:
        """The share of the predictions in ``[start_s, end_s]`` made on each rung, largest
        first."""
        t = self.prediction_time_s
        mask = (t >= start_s) & (t <= end_s)
        inside = [r for r, ok in zip(self.prediction_rung, mask, strict=True) if ok]
        if not inside:
            return {}
        counts = {r: inside.count(r) for r in set(inside)}
        return {
            r: n / len(inside) for r, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
        }


def trace_monitor(
    flight: FlightData, mon: EnergyMonitor, pole_pairs: int, freeze_at_s: float | None = None
) -> MonitorTrace:
    """See the module docstring; from ``freeze_at_s`` on the monitor keeps what it learnt."""
    from uav_energy.errors import LogFormatError
    from uav_energy.mavlink.decode import Decoder
    from uav_energy.samples import BatterySample, MotorCommandSample, RotorSample
    from uav_energy.sources.replay import ReplaySource

    loads: list[tuple[float, float, float]] = []
    preds: list[tuple[float, float]] = []
    pred_rungs: list[str] = []
    commands: list[tuple[float, ...]] = []
    problem = None
    src = ReplaySource(flight.mcap_path, decoder=Decoder(pole_pairs=pole_pairs))
    try:
        for item in src:
            for s in item.samples:
                t = (s.time_ns - flight.start_ns) / 1e9
                if freeze_at_s is not None and t > freeze_at_s:
                    mon.adaptation.frozen = True
                e = mon.update(s)
                if isinstance(s, (RotorSample, MotorCommandSample)):
                    # the sample set the load when the monitor took its rotor speeds now
                    if mon.last_seen_ns.get("rotors") == s.time_ns and (
                        not isinstance(s, RotorSample) or s.first_index == 0
                    ):
                        loads.append((t, float(np.sum(mon.currents)), mon.discharge_a))
                        if mon.load_source == rung.COMMANDS and isinstance(s, MotorCommandSample):
                            commands.append((t, *mon.speeds))
                elif isinstance(s, BatterySample) and mon.load_source == rung.CURRENT_ONLY:
                    loads.append((t, 0.0, mon.discharge_a))
                if e is not None:
                    p = e.prediction
                    rem = p.remaining_flight_time_s
                    preds.append(
                        ((p.time_ns - flight.start_ns) / 1e9, math.nan if rem is None else rem)
                    )
                    pred_rungs.append(p.load_source)
    except LogFormatError as err:
        problem = str(err)
    finally:
        src.close()
    c = np.array(loads, dtype=float).reshape(-1, 3)
    q = np.array(preds, dtype=float).reshape(-1, 2)
    k = np.array(commands, dtype=float).reshape(-1, 5)
    return MonitorTrace(
        load_time_s=c[:, 0],
        motors_a=c[:, 1],
        battery_a=c[:, 2],
        prediction_time_s=q[:, 0],
        remaining_s=q[:, 1],
        prediction_rung=tuple(pred_rungs),
        command_time_s=k[:, 0],
        command_speeds_rad_s=k[:, 1:],
        commands_note=mon.commands.describe(),
        problem=problem,
    )
