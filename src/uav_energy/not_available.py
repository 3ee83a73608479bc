"""Why a figure of a replay's summary is not there: every n/a says which input is missing and
what the user can give (issue 18, "never a silent n/a").

:func:`reasons` reads a finished :class:`~uav_energy.pipeline.RunSummary` and returns, for
each summary field (and each ``last.<field>`` of the last prediction) that is None, one
line. The summary printer writes it after the "n/a"; ``--json`` carries the same map as
``not_available``.
"""

from __future__ import annotations

from typing import Any

from uav_energy.estimator import load_source

NO_COUNTER = (
    "the log has no consumed-charge counter (BATTERY_STATUS current_consumed, DataFlash "
    "BAT CurrTot, ULog battery_status discharged_mah)"
)
NO_TRUTH = (
    "the log does not say when its pack was empty (a simulator log does; give a log that "
    "flew to empty, or judge with `validate`)"
)


def reasons(s: Any) -> dict[str, str]:
    """Field -> why it is None (only the fields that are None)."""
    out: dict[str, str] = {}
    no_load = s.load_source == load_source.NONE
    current_only = s.load_source == load_source.CURRENT_ONLY
    last = s.last or {}
    measured_seen = last.get("measured_current_a") is not None

    def put(key: str, value: object, why: str) -> None:
        if value is None:
            out[key] = why

    why_load = load_source.WHY[load_source.NONE]
    put("consumed_model_as", s.consumed_model_as, why_load)
    put("consumed_measured_as", s.consumed_measured_as, NO_COUNTER)
    if s.consumed_error_as is None:
        out["consumed_error_as"] = why_load if s.consumed_model_as is None else NO_COUNTER
    if current_only:
        no_error = (
            "current only: the measured current is the load, there is no model current to "
            "compare it with"
        )
    elif not measured_seen:
        no_error = "the log has no measured battery current (BATTERY_STATUS current_battery)"
    else:
        no_error = why_load if no_load else "no battery report came with fresh rotor speeds"
    put("current_error_mean_a", s.current_error_mean_a, no_error)
    put("current_error_max_abs_a", s.current_error_max_abs_a, no_error)
    put("truth_empty_time_s", s.truth_empty_time_s, NO_TRUTH)
    put(
        "monitor_empty_time_s",
        s.monitor_empty_time_s,
        why_load if no_load else "the packs still held charge at the end of the log",
    )
    truth = s.truth_empty_time_s
    duration = s.log_duration_s
    if truth is None:
        no_max = "needs the truth (when the pack was empty): " + NO_TRUTH
    elif duration < 0.2 * truth:
        no_max = (
            f"the log ends at {duration:.1f} s, before 20% of the flight time until empty "
            f"({0.2 * truth:.1f} s of {truth:.1f} s)"
        )
    else:
        no_max = why_load if no_load else "no prediction from 20% of the flight time on"
    put("max_abs_error_pct_after_20pct", s.max_abs_error_pct_after_20pct, no_max)
    for key, value in s.predicted_end_at.items():
        at = s.checkpoints_s.get(key)
        if value is None:
            if at is not None and at > duration:
                why = f"the log ends at {duration:.1f} s, before {key} ({at:.1f} s) of the " + (
                    "flight time until empty" if truth is not None else "log"
                )
            elif no_load:
                why = why_load
            else:
                why = (
                    "no prediction by then (less than the evidence a prediction needs, or "
                    "charging faster than flying)"
                )
            out[f"predicted_end_at.{key}"] = why
        elif s.predicted_end_error_pct.get(key) is None:
            out[f"predicted_end_error_pct.{key}"] = NO_TRUTH
    if last:
        status = last.get("data_status")
        for key in ("remaining_flight_time_s", "remaining_flight_time_to_reserve_s"):
            if last.get(key) is None:
                out[f"last.{key}"] = (
                    why_load
                    if no_load
                    else f"data status {status!r}"
                    if status != "ok"
                    else "no end in sight (charging faster than flying)"
                )
        if last.get("mission_feasible") is None:
            out["last.mission_feasible"] = s.verdict_note or "not priced"
        if last.get("measured_current_a") is None:
            out["last.measured_current_a"] = (
                "the log has no measured battery current (BATTERY_STATUS current_battery)"
            )
    if s.window_end_s is not None or s.warm_up_s:
        a, b = s.warm_up_s or 0.0, s.window_end_s
        window = f" (in the replayed window {a:g}-{'end' if b is None else f'{b:g}'} s)"
        missing = ("the log has no", "no rotor speeds and no measured")
        out = {k: v + window if v.startswith(missing) else v for k, v in out.items()}
    return out
