"""Export the monitor's predictions to MCAP (Foxglove: jsonschema + json, log_time = the
prediction's source time in Unix ns).

Topics: /energy/prediction (every prediction), /energy/motors and /energy/battery (with each
prediction), /energy/alerts (when raised), /energy/model (the learnt vehicle, when it changed, at most
once a second). Optionally the input stream goes into the same
file (``copy_input``), so one file holds what was seen and what was said.

The file is written beside its target under a temporary name and renamed when finished
(:class:`~uav_energy.outputs.PendingFile`): a failure never leaves a half-written export
where a good one was; after a kill the temporary file holds the flushed prefix.
"""

from __future__ import annotations

import dataclasses
import types
from pathlib import Path
from typing import Any, Union, get_args, get_origin, get_type_hints

from uav_energy.estimator.estimate import Estimate
from uav_energy.estimator.prediction import Alert, Band, MotorState, PackWells, Prediction
from uav_energy.logfile.writer import JsonTopic, LogWriter
from uav_energy.outputs import OutputError, PendingFile
from uav_energy.sources.replay import ReplayItem

_SCHEMA = "https://json-schema.org/draft/2020-12/schema"


def _json_type(tp: Any) -> dict[str, Any]:
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        inner = _json_type(args[0]) if len(args) == 1 else {}
        t = inner.get("type")
        if isinstance(t, str):
            inner = {**inner, "type": [t, "null"]}
        return inner
    if origin is tuple or origin is list:
        (item, *_) = get_args(tp) or (Any,)
        return {"type": "array", "items": _json_type(item)}
    if tp is bool:
        return {"type": "boolean"}
    if tp is int:
        return {"type": "integer"}
    if tp is float:
        return {"type": ["number", "null"]}  # inf/NaN are written as null
    if tp is str:
        return {"type": "string"}
    return {}


def schema_for(cls: type, title: str, flatten_bands: bool = False) -> dict[str, Any]:
    """A jsonschema of a record's fields, from its type hints (Band fields flattened)."""
    hints = get_type_hints(cls)
    props: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if flatten_bands and Band in get_args(tp):
            props[f"{f.name}_low"] = {"type": ["number", "null"]}
            props[f"{f.name}_high"] = {"type": ["number", "null"]}
        else:
            props[f.name] = _json_type(tp)
    return {"$schema": _SCHEMA, "title": title, "type": "object", "properties": props}


PREDICTION_SCHEMA = schema_for(Prediction, "uav_energy.Prediction", flatten_bands=True)
for _band in ("remaining_flight_time_band_s", "mission_margin_band_s"):
    for _end in ("low", "high"):
        PREDICTION_SCHEMA["properties"][f"{_band}_{_end}"]["description"] = (
            f"the {_end} end of the 90% band (it covers the truth at 9 of 10 instants)"
        )
_NUMS = {"type": "array", "items": {"type": ["number", "null"]}}
MODEL_SCHEMA: dict[str, Any] = {
    "$schema": _SCHEMA,
    "title": "uav_energy.ModelFit",
    "description": "What the monitor learnt of the vehicle: the current model's ratios "
    "(T_f, D_f, kappa_0, J over kappa_T) and avionics current, and the drawable charge of "
    "one pack (omega B), each with its 1-sigma uncertainty and the profile's value.",
    "type": "object",
    "properties": {
        "time_ns": {"type": "integer"},
        "adapting": {"type": "boolean"},
        "note": {"type": "string"},
        "current": {
            "type": ["object", "null"],
            "properties": {
                "names": {"type": "array", "items": {"type": "string"}},
                "values": _NUMS,
                "sigmas": _NUMS,
                "prior": _NUMS,
                "updates": {"type": "integer"},
                "outliers": {"type": "integer"},
                "stale": {"type": "integer"},
                "residual_rms_a": {"type": ["number", "null"]},
                "windows": {"type": "integer"},
                "start_scale": {"type": "number"},
            },
        },
        "pack": {
            "type": ["object", "null"],
            "properties": {
                "drawable_as": {"type": ["number", "null"]},
                "drawable_sigma_as": {"type": ["number", "null"]},
                "prior_drawable_as": {"type": ["number", "null"]},
                "steps": {"type": "integer"},
                "packs_seen": {"type": "array", "items": {"type": "integer"}},
            },
        },
        "model_current_sigma_a": {"type": ["number", "null"]},
    },
}
MOTORS_SCHEMA = schema_for(MotorState, "uav_energy.MotorState")
BATTERY_SCHEMA = schema_for(PackWells, "uav_energy.PackWells")
ALERT_SCHEMA = schema_for(Alert, "uav_energy.Alert")


class PredictionExporter:
    """Context manager; ``write(monitor, prediction)`` after each prediction.

    :meth:`finish` (or leaving the ``with`` block normally, or by an interrupt) finishes
    the file and puts it in place at ``path``; leaving by another exception finishes it
    and keeps it under its temporary name (:attr:`partial_path`)."""

    def __init__(
        self,
        path: str | Path,
        *,
        source: str,
        metadata: dict[str, str] | None = None,
        copy_input: bool = False,
    ) -> None:
        self.pending = PendingFile(path, keep_on_error=True)
        try:
            self.writer = LogWriter(self.pending.partial, source=source, metadata=metadata)
        except OSError as exc:
            raise OutputError(f"{path}: cannot write the export: {exc.strerror}") from None
        self.path = self.pending.target
        self.copy_input = copy_input
        self._topics: tuple[JsonTopic, JsonTopic, JsonTopic] | None = None
        self.predictions = 0
        self.inputs_copied = 0

    def __enter__(self) -> PredictionExporter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *_: object) -> None:
        if exc_type is None or issubclass(exc_type, KeyboardInterrupt | SystemExit):
            self.finish()  # the user stopped it: what was written is a finished file
            return
        self.writer.finish()
        if self.predictions or self.inputs_copied:
            self.pending.done = True  # kept as partial_path for the user to look at
        else:
            self.pending.discard()  # it failed before anything was written

    @property
    def partial_path(self) -> Path:
        """Where the file is written until it is finished."""
        return self.pending.partial

    def finish(self) -> None:
        """Finish the file and rename it over the target. Idempotent."""
        self.writer.finish()
        if not self.pending.done:
            self.pending.commit()

    def discard(self) -> None:
        """The run produced nothing worth keeping: remove the file; an older file at the
        target is left as it was."""
        self.writer.finish()
        self.pending.discard()

    def keep_partial(self) -> Path:
        """The run failed part way: finish the file but leave it under its temporary name
        (an older file at the target is left as it was); returns where it is."""
        self.writer.finish()
        self.pending.done = True
        return self.pending.partial

    def write_input(self, item: ReplayItem) -> None:
        """Copy one input message into the file, if ``copy_input`` (and it has a frame).
        The item's message is only looked at then: a replay builds it on demand."""
        if self.copy_input and item.frame is not None:
            t = item.time_ns
            self.writer.write_mavlink(item.frame, item.msg, t, publish_time_ns=t)
            self.inputs_copied += 1

    def write(self, estimate: Estimate) -> None:
        """The estimate's prediction, motors and wells, and the alerts raised with it."""
        p = estimate.prediction
        t = p.time_ns
        w = self.writer
        topics = self._topics
        if topics is None:
            topics = self._topics = (
                w.json_topic("/energy/prediction", "uav_energy.Prediction", PREDICTION_SCHEMA),
                w.json_topic("/energy/motors", "uav_energy.MotorState", MOTORS_SCHEMA),
                w.json_topic("/energy/battery", "uav_energy.PackWells", BATTERY_SCHEMA),
            )
        prediction, motors, battery = topics
        w.write_json_to(prediction, p.export_dict(), t, publish_time_ns=t)
        # the records as they are: their fields are the topics' schemas
        w.write_json_to(motors, estimate.motors, t, publish_time_ns=t)
        w.write_json_to(battery, estimate.wells, t, publish_time_ns=t)
        if estimate.model is not None:
            w.write_json(
                "/energy/model",
                "uav_energy.ModelFit",
                MODEL_SCHEMA,
                estimate.model.as_dict(),
                t,
                publish_time_ns=t,
            )
        for alert in estimate.new_alerts:
            w.write_json(
                "/energy/alerts",
                "uav_energy.Alert",
                ALERT_SCHEMA,
                alert,
                max(alert.time_ns, 0),
                publish_time_ns=max(alert.time_ns, 0),
            )
        self.predictions += 1

    def close(self) -> None:
        """The sink protocol's close: :meth:`finish`."""
        self.finish()
