"""A flight log as aligned time series: what calibration and validation fit and compare.

:func:`load_flight` reads any log the project reads (MCAP, or .ulg/.bin/.tlog through the
importer), decodes it with the same :class:`~uav_energy.mavlink.decode.Decoder` replay uses,
and keeps the samples that carry electrical data:

- :class:`RotorSeries`: one row per ESC message of the first group (rotors 1-4), speeds in
  mechanical rad/s and, where the ESC reports them, its current (A) and voltage (V);
- :class:`BatterySeries`: the pack as the vehicle measures it (BATTERY_STATUS of battery 0,
  else SYS_STATUS): voltage, current, consumed charge, remaining fraction;
- the times of the motor commands (SERVO_OUTPUT_RAW with an output in use): where the
  commands rung can drive the load. What they mean in rotor speed the monitor says
  (:mod:`uav_energy.estimator.command_speeds`), not this module.

Times are seconds since the log's first message. NaN means "not in the log". Nothing here
fits anything; :func:`smoothed_derivative` gives the dv/dt the motor fit needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uav_energy.mavlink.decode import Decoder
from uav_energy.samples import BatterySample, MotorCommandSample, RotorSample
from uav_energy.sources.replay import ReplaySource

if TYPE_CHECKING:
    from uav_energy.importers.field_map import FieldMap

FloatArray = NDArray[np.float64]
NS = 1_000_000_000
ROTORS = 4
"""The monitor follows four rotors (ESC group 1-4); so does calibration."""


@dataclass(frozen=True)
class RotorSeries:
    time_s: FloatArray
    """(n,) seconds since the log's first message."""
    speeds_rad_s: FloatArray
    """(n, 4) mechanical rotor speed; NaN = not reported."""
    currents_a: FloatArray
    """(n, 4) ESC current; NaN = not reported."""
    voltages_v: FloatArray
    """(n, 4) ESC voltage; NaN = not reported."""

    def __len__(self) -> int:
        return len(self.time_s)

    @property
    def has_speed(self) -> bool:
        return bool(np.any(np.isfinite(self.speeds_rad_s) & (self.speeds_rad_s > 0)))

    @property
    def has_current(self) -> bool:
        return bool(np.any(np.isfinite(self.currents_a) & (self.currents_a != 0)))

    @property
    def has_voltage(self) -> bool:
        return bool(np.any(np.isfinite(self.voltages_v) & (self.voltages_v > 0)))

    def between(self, start_s: float, end_s: float) -> RotorSeries:
        m = (self.time_s >= start_s) & (self.time_s <= end_s)
        return RotorSeries(
            self.time_s[m], self.speeds_rad_s[m], self.currents_a[m], self.voltages_v[m]
        )


@dataclass(frozen=True)
class BatterySeries:
    time_s: FloatArray
    voltage_v: FloatArray
    current_a: FloatArray
    """Positive while discharging."""
    consumed_as: FloatArray
    """Charge consumed as the vehicle reports it (its own current integral)."""
    remaining_fraction: FloatArray
    source: str
    """"BATTERY_STATUS" or "SYS_STATUS"."""

    def __len__(self) -> int:
        return len(self.time_s)

    @property
    def has_current(self) -> bool:
        return bool(np.any(np.isfinite(self.current_a)))

    @property
    def has_voltage(self) -> bool:
        return bool(np.any(np.isfinite(self.voltage_v)))

    def between(self, start_s: float, end_s: float) -> BatterySeries:
        m = (self.time_s >= start_s) & (self.time_s <= end_s)
        return BatterySeries(
            self.time_s[m],
            self.voltage_v[m],
            self.current_a[m],
            self.consumed_as[m],
            self.remaining_fraction[m],
            self.source,
        )


@dataclass(frozen=True)
class FlightData:
    """One log's electrical time series (see the module docstring)."""

    source: str
    mcap_path: str
    start_ns: int
    duration_s: float
    rotors: RotorSeries
    battery: BatterySeries | None
    battery_count: int
    """Distinct pack ids in BATTERY_STATUS (0 when the log has none)."""
    capacity_param_as: float | None
    """The autopilot's capacity parameter when the log says it (PX4 BAT_CAPACITY)."""
    capacity_note: str
    truth_empty_time_s: float | None
    """A simulator log's truth: when its last pack's available charge reached 0."""
    mission_name: str | None
    simulated: bool = False
    """A recording of this project's simulator (it has the /truth/state topic): its
    remaining fraction is the available well's fill y1/(omega B), not 1 - consumed/B."""
    command_time_s: FloatArray = field(default_factory=lambda: np.zeros(0))
    """When the log has motor commands (SERVO_OUTPUT_RAW with an output in use)."""

    @property
    def rotor_span_s(self) -> tuple[float, float]:
        t = self.rotors.time_s
        return (float(t[0]), float(t[-1])) if len(t) else (0.0, 0.0)

    @property
    def command_span_s(self) -> tuple[float, float]:
        t = self.command_time_s
        return (float(t[0]), float(t[-1])) if len(t) else (0.0, 0.0)

    @property
    def battery_current_span_s(self) -> tuple[float, float]:
        b = self.battery
        t = b.time_s[np.isfinite(b.current_a)] if b is not None else np.zeros(0)
        return (float(t[0]), float(t[-1])) if len(t) else (0.0, 0.0)

    def between(self, start_s: float, end_s: float) -> FlightData:
        """The same flight cut to ``[start_s, end_s]`` (seconds since the log's start)."""
        return replace(
            self,
            rotors=self.rotors.between(start_s, end_s),
            battery=None if self.battery is None else self.battery.between(start_s, end_s),
            command_time_s=self.command_time_s[
                (self.command_time_s >= start_s) & (self.command_time_s <= end_s)
            ],
        )


def load_flight(
    path: str | Path, *, pole_pairs: int = 1, field_map: FieldMap | None = None
) -> FlightData:
    """Read ``path`` (any format :func:`uav_energy.pipeline.open_log` accepts; a ULog's own
    topics through ``field_map``)."""
    from uav_energy.pipeline import open_log

    mcap_path, _ = open_log(path, field_map=field_map)
    decoder = Decoder(pole_pairs=pole_pairs)
    src = ReplaySource(mcap_path, decoder=decoder)
    t0 = src.summary.start_log_time_ns or 0
    t1 = src.summary.end_log_time_ns or t0
    meta = dict(src.summary.metadata)
    simulated = any(t.topic == "/truth/state" and t.message_count for t in src.summary.topics)
    rotor_rows: list[RotorSample] = []
    batt: dict[int, list[BatterySample]] = {}
    sys_status: list[BatterySample] = []
    commands: list[int] = []
    try:
        for item in src:
            for s in item.samples:
                if isinstance(s, RotorSample) and s.first_index == 0:
                    rotor_rows.append(s)
                elif isinstance(s, BatterySample):
                    if s.source == "SYS_STATUS":
                        sys_status.append(s)
                    else:
                        batt.setdefault(s.battery_id, []).append(s)
                elif isinstance(s, MotorCommandSample) and any(math.isfinite(x) for x in s.pwm_us):
                    commands.append(s.time_ns)
    finally:
        src.close()
    rotors = _rotor_series(rotor_rows, t0)
    chosen = batt.get(0) or (batt[min(batt)] if batt else sys_status)
    battery = _battery_series(chosen, t0) if chosen else None
    truth = meta.get("truth_empty_time_s")
    capacity, note = _capacity_parameter(Path(path), meta)
    return FlightData(
        source=str(path),
        mcap_path=str(mcap_path),
        start_ns=t0,
        duration_s=(t1 - t0) / NS,
        rotors=rotors,
        battery=battery,
        battery_count=len(batt),
        capacity_param_as=capacity,
        capacity_note=note,
        truth_empty_time_s=float(truth) if truth not in (None, "None", "") else None,
        mission_name=meta.get("mission"),
        simulated=simulated,
        command_time_s=np.unique(np.array([(t - t0) / NS for t in commands], dtype=float)),
    )


def _pad(values: tuple[float, ...]) -> list[float]:
    out = [float(x) for x in values[:ROTORS]]
    return out + [math.nan] * (ROTORS - len(out))


def _rotor_series(rows: list[RotorSample], t0: int) -> RotorSeries:
    rows = sorted(rows, key=lambda s: s.time_ns)
    n = len(rows)
    t = np.array([(s.time_ns - t0) / NS for s in rows], dtype=float)
    speeds = np.array([_pad(s.speeds_rad_s) for s in rows], dtype=float).reshape(n, ROTORS)
    currents = np.array([_pad(s.currents_a) for s in rows], dtype=float).reshape(n, ROTORS)
    volts = np.array([_pad(s.voltages_v) for s in rows], dtype=float).reshape(n, ROTORS)
    return RotorSeries(t, speeds, currents, volts)


def _battery_series(rows: list[BatterySample], t0: int) -> BatterySeries:
    rows = sorted(rows, key=lambda s: s.time_ns)
    return BatterySeries(
        np.array([(s.time_ns - t0) / NS for s in rows], dtype=float),
        np.array([s.voltage_v for s in rows], dtype=float),
        np.array([s.current_a for s in rows], dtype=float),
        np.array([s.consumed_as for s in rows], dtype=float),
        np.array([s.remaining_fraction for s in rows], dtype=float),
        rows[0].source,
    )


def _capacity_parameter(path: Path, meta: dict[str, str]) -> tuple[float | None, str]:
    """PX4's BAT_CAPACITY (mAh; -1 = unset) from a ULog, read with pyulog (parameters only).

    The project's MCAP holds no parameters; for an imported ULog the source file is named
    in the metadata. Other formats: unknown here (the profile's capacity is used)."""
    source = path
    if path.suffix.lower() != ".ulg":
        if meta.get("import_format") != "ulog" or not meta.get("import_source_path"):
            return None, "the log carries no capacity parameter"
        source = Path(meta["import_source_path"])
        if not source.is_file():
            return None, f"the ULog it was imported from ({source}) is not available"
    try:
        from pyulog import ULog

        params = ULog(str(source), []).initial_parameters
    except Exception as err:  # pyulog raises bare exceptions on damaged files
        return None, f"the ULog's parameters could not be read ({type(err).__name__})"
    for name in ("BAT1_CAPACITY", "BAT_CAPACITY"):
        if name in params:
            mah = float(params[name])
            if mah > 0:
                return mah * 3.6, f"{name} = {mah:g} mAh"
            return None, f"{name} = {mah:g} (unset)"
    return None, "the ULog has no BAT_CAPACITY parameter"


def smoothed_derivative(
    time_s: FloatArray, values: FloatArray, half_window_s: float | None = None
) -> FloatArray:
    """dv/dt of each column of ``values`` (n, k) at every sample: the slope at t_j of a
    least-squares quadratic through the finite samples within ``half_window_s`` of t_j and
    at least its nearest neighbour on each side (irregular spacing allowed; at the ends the
    two nearest on one side). Default window: 1.5 x the median sample spacing, i.e. the
    parabola through a sample and its neighbours on a uniform grid; wider windows smooth
    noisy rpm at the cost of smearing fast changes. NaN where a column has fewer than 3
    finite samples."""
    t = np.asarray(time_s, dtype=float)
    y = np.asarray(values, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    out = np.full(y.shape, np.nan)
    if len(t) < 3:
        return out
    if half_window_s is None:
        half_window_s = 1.5 * float(np.median(np.diff(t)))
    for k in range(y.shape[1]):
        ok = np.isfinite(y[:, k])
        tk, yk = t[ok], y[ok, k]
        idx = np.flatnonzero(ok)
        m = len(tk)
        if m < 3:
            continue
        lo = np.searchsorted(tk, tk - half_window_s - 1e-9, side="left")
        hi = np.searchsorted(tk, tk + half_window_s + 1e-9, side="right")
        # at least one neighbour on each side (two on one side at the ends)
        j_all = np.arange(m)
        lo = np.minimum(lo, np.clip(j_all - 1, 0, m - 3))
        hi = np.maximum(hi, np.clip(j_all + 2, 3, m))
        for j in range(m):
            a, b = lo[j], hi[j]
            tau = tk[a:b] - tk[j]
            design = np.column_stack([np.ones_like(tau), tau, tau * tau])
            coef = np.linalg.lstsq(design, yk[a:b], rcond=None)[0]
            out[idx[j], k] = coef[1]
    return out
