"""Whether the motor-commands rung can be trusted on a flight: the rotor speeds the
monitor made of the commands, against the range they are read on and the log's ESC rpm."""

from __future__ import annotations

import numpy as np

from uav_energy.calibration.dataset import FlightData
from uav_energy.calibration.series import filled
from uav_energy.calibration.trace import MonitorTrace

CLIPPED_SHARE = 0.5
"""The commands rung is untrustworthy when more than half of its commands give four equal
rotor speeds: a flying vehicle's mixer never holds its four motors at one end of the range
for long, so its commands are read on the wrong range."""
SPEED_RATIO_RANGE = (0.5, 2.0)
"""... or when the speeds made of the commands are off the ESC rpm by more than 2x."""


def command_warnings(
    flight: FlightData, trace: MonitorTrace, window: tuple[float, float]
) -> tuple[list[str], list[str]]:
    """(warnings, notes) on the rotor speeds the monitor made of the motor commands in the
    validated ``window``: none at all, commands clipped at an end of their range (four equal
    speeds, :data:`CLIPPED_SHARE`), speeds off the log's ESC rpm (:data:`SPEED_RATIO_RANGE`)."""
    how = trace.commands_note
    t = trace.command_time_s
    inside = (t >= window[0]) & (t <= window[1])
    speeds = trace.command_speeds_rad_s[inside]
    if len(speeds) == 0:
        return [
            "WARNING: the motor commands gave the monitor no rotor speeds in the validated "
            f"part ({how}): the load came from the next rung down"
        ], []
    warnings: list[str] = []
    notes = [f"motor commands: {how}"]
    equal = np.ptp(speeds, axis=1) == 0.0
    share = float(np.mean(equal))
    at_rest = float(np.mean(equal & (speeds[:, 0] == 0.0)))
    if share > CLIPPED_SHARE:
        warnings.append(
            f"WARNING: UNTRUSTWORTHY commands rung: {100 * share:.0f}% of the validated "
            f"part's motor commands give four equal rotor speeds ({100 * at_rest:.0f}% all at "
            "rest): the commands sit at an end of the range they are read on, which is then "
            f"not this vehicle's ({how})"
        )
    else:
        notes.append(
            f"motor commands: {100 * share:.0f}% give four equal rotor speeds (clipped at an "
            "end of the range, or at rest)"
        )
    r = flight.rotors
    if r.has_speed and len(r) >= 2:
        esc = np.column_stack(
            [np.interp(t[inside], r.time_s, filled(r.speeds_rad_s[:, k])) for k in range(4)]
        )
        both = (speeds > 0) & (esc > 0)
        if np.any(both):
            ratio = float(np.median(speeds[both] / esc[both]))
            lo, hi = SPEED_RATIO_RANGE
            line = (
                f"the rotor speeds made of the commands are {ratio:.2f}x the ESC rpm the log "
                "also has (median)"
            )
            if not lo <= ratio <= hi:
                warnings.append(
                    f"WARNING: UNTRUSTWORTHY commands rung: {line}: the profile's motor (its "
                    "kV) is not this vehicle's, or the command range is wrong; the online fit "
                    "learns a current model on speeds that are not the rotors'"
                )
            else:
                notes.append(f"motor commands: {line}")
    return warnings, notes
