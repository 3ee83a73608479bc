"""Calibrate the model to a real airframe from its own logs, and measure how accurate the
predictions are (docs/calibration.md).

- :func:`load_flight`: a log as aligned rotor and battery time series;
- :func:`calibrate` / :func:`calibrate_logs`: fit the motor model and what the log says about
  the pack; the result's ``vehicle`` is the new profile, the rest is the fit report;
- :func:`validate`: replay a log through the monitor with a profile (or calibrate on its
  first part, held out) and compare with the log and with a current-only baseline.
"""

from __future__ import annotations

from uav_energy.calibration.calibrate import CalibrationResult, calibrate, calibrate_logs
from uav_energy.calibration.dataset import FlightData, load_flight
from uav_energy.calibration.validate import validate
from uav_energy.calibration.validation_result import ValidationResult

__all__ = [
    "CalibrationResult",
    "FlightData",
    "ValidationResult",
    "calibrate",
    "calibrate_logs",
    "load_flight",
    "validate",
]
