"""validate on every rung of the load ladder: the rung is in the result and in each
comparison; motor commands are learnt online (nothing to calibrate offline); on the
current-only rung the model's load is the measured current, and the result says so instead
of claiming a win."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from tests.cli_guard import main
from uav_energy.calibration.command_checks import command_warnings
from uav_energy.calibration.trace import MonitorTrace
from uav_energy.calibration.validate import validate
from uav_energy.logfile.writer import LogWriter

from .conftest import DATAFLASH_LOG, PX4_LOG, START_UNIX_S

real_logs = pytest.mark.skipif(
    not (DATAFLASH_LOG.exists() and PX4_LOG.exists()), reason="the shared real logs are not here"
)


def run_json(capsys, tmp_path, argv):
    rc = main(["validate", *argv, "--plot", str(tmp_path / "v.png"), "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    return json.loads(cap.out)


@real_logs
def test_the_ardupilot_log_is_validated_on_its_motor_commands(tmp_path, capsys):
    """No ESC rpm: the RCOU commands drive the load; the monitor learns online in the fit
    window and the model current is collected after every command it turned into speeds."""
    v = run_json(capsys, tmp_path, [str(DATAFLASH_LOG), "--fit-fraction", "0.3"])
    assert v["rung"] == "motor commands" and v["rotor_source"] == "auto"
    assert v["rung_shares"] == {"motor commands": 1.0}
    assert v["calibration"] is None and v["truth"] == "battery"
    assert any("no offline calibration on the motor-commands rung" in n for n in v["notes"])
    assert any("RC3_MIN/RC3_MAX" in n for n in v["notes"])
    for c in (v["current"], v["consumed"]):
        assert c["rung"] == "motor commands"
        assert c["verdict"].startswith("model ")
        assert all(math.isfinite(c[w][k]) for w in ("model", "baseline") for k in c[w])
    assert not v["warnings"]
    argv = ["validate", str(DATAFLASH_LOG), "--fit-fraction", "0.3"]
    assert main([*argv, "--plot", str(tmp_path / "v.png")]) == 0
    text = capsys.readouterr().out
    assert "load from: motor commands" in text
    assert "battery current (A) [motor commands]" in text and "verdict: model " in text


@real_logs
def test_the_model_current_follows_every_command(tmp_path):
    v = validate(DATAFLASH_LOG, fit_fraction=0.3)
    s = v.series
    flying = s.measured_current_a > 5.0
    assert np.count_nonzero(flying) > 100
    # the model current is there at each battery sample of the flight, and it moves with
    # the commands (a model collected only after ESC samples would be a constant)
    assert np.all(np.isfinite(s.model_current_a[flying]))
    assert np.ptp(s.model_current_a[flying]) > 0.1


@real_logs
def test_the_current_only_rung_says_it_is_not_a_comparison(tmp_path, capsys):
    v = run_json(
        capsys, tmp_path, [str(DATAFLASH_LOG), "--fit-fraction", "0.3", "--rotor-source", "current"]
    )
    assert v["rung"] == "current only" and v["rotor_source"] == "current"
    cur, q = v["current"], v["consumed"]
    assert cur["model"] is None and cur["baseline"] is not None
    assert cur["verdict"].startswith("not a comparison: current only")
    assert "the model's load is the measured current" in cur["note"]
    assert q["verdict"].startswith("not a comparison: current only")
    assert "the measured current integrated" in q["note"]
    assert any("no calibration on the current-only rung" in n for n in v["notes"])


@real_logs
def test_the_rungs_of_one_log_share_the_fit_window_and_the_baseline(tmp_path, capsys):
    auto = run_json(capsys, tmp_path, [str(PX4_LOG), "--fit-fraction", "0.3"])
    current = run_json(
        capsys, tmp_path, [str(PX4_LOG), "--fit-fraction", "0.3", "--rotor-source", "current"]
    )
    assert auto["rung"] == "esc rpm" and current["rung"] == "current only"
    assert auto["fit_window_s"] == current["fit_window_s"]
    assert auto["current"]["baseline"] == current["current"]["baseline"]


@real_logs
def test_the_px4_uavcan_commands_are_read_but_flagged_against_the_esc_rpm(tmp_path, capsys):
    """PX4 streams the UAVCAN ESC raw command (0..8191) on its UAVCAN port: the monitor reads
    it now, and the speeds the preset's motor makes of it are ~3x the logged ESC rpm, so the
    commands rung's figures are said to be untrustworthy."""
    v = run_json(
        capsys, tmp_path, [str(PX4_LOG), "--fit-fraction", "0.3", "--rotor-source", "commands"]
    )
    assert v["rung"] == "motor commands"
    assert any("UAVCAN ESCs" in n and "port 1" in n for n in v["notes"])
    (warning,) = v["warnings"]
    assert "UNTRUSTWORTHY" in warning and "x the ESC rpm" in warning
    assert (
        "UNTRUSTWORTHY" in v["current"]["verdict"] and "UNTRUSTWORTHY" in v["consumed"]["verdict"]
    )


def test_the_esc_truth_is_refused_off_the_esc_rung(tmp_path, capsys):
    log = battery_only_log(tmp_path / "b.mcap")
    rc = main(["validate", str(log), "--truth", "esc", "--plot", str(tmp_path / "v.png")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "--truth esc, but the load comes from the current only rung" in err


def test_a_log_with_only_a_battery_current_is_validated_current_only(tmp_path, capsys):
    """Neither ESC rpm nor motor commands: the measured current is the load. The current and
    consumed comparisons say they are none; the log runs to empty, so the remaining flight
    time still compares (KiBaM at the averaged measured load against the baseline)."""
    log = battery_only_log(tmp_path / "b.mcap")
    v = run_json(capsys, tmp_path, [str(log), "--fit-fraction", "0.3"])
    assert v["rung"] == "current only" and v["rotor_source"] == "auto"
    assert v["current"]["model"] is None
    assert v["consumed"]["verdict"].startswith("not a comparison")
    rem = v["remaining"]
    assert rem is not None and rem["rung"] == "current only"
    assert rem["verdict"].startswith("model ") and rem["model"] is not None


def _trace(speeds: np.ndarray, t: np.ndarray) -> MonitorTrace:
    empty = np.zeros(0)
    return MonitorTrace(
        empty, empty, empty, empty, empty, (), t, speeds, "motors on outputs 1-4", None
    )


def test_commands_that_sit_at_an_end_of_their_range_are_untrustworthy():
    """A flying mixer never holds its four motors at one speed for long: four equal speeds
    most of the time means the commands are clipped at an end of the range they are read on."""
    no_esc = SimpleNamespace(rotors=SimpleNamespace(has_speed=False))
    t = np.linspace(0.0, 10.0, 50)
    clipped = np.full((50, 4), 1200.0)
    warnings, _ = command_warnings(no_esc, _trace(clipped, t), (0.0, 10.0))  # type: ignore[arg-type]
    assert len(warnings) == 1 and "UNTRUSTWORTHY" in warnings[0] and "four equal" in warnings[0]
    mixed = clipped + np.arange(4)[None, :]
    warnings, notes = command_warnings(no_esc, _trace(mixed, t), (0.0, 10.0))  # type: ignore[arg-type]
    assert not warnings and any("0% give four equal" in n for n in notes)
    warnings, _ = command_warnings(no_esc, _trace(mixed[:0], t[:0]), (0.0, 10.0))  # type: ignore[arg-type]
    assert "gave the monitor no rotor speeds" in warnings[0]


def battery_only_log(path, duration_s: float = 200.0, rate_hz: float = 2.0):
    """BATTERY_STATUS only, a varying current, the remaining fraction falling to 0%."""
    from uav_energy.mavlink.recorder import FrameRecorder

    t0 = int(START_UNIX_S * 1e9)
    with LogWriter(path, source="tests/calibration", clock=lambda: 0) as writer:
        rec = FrameRecorder(writer)
        q = 0.0
        n = int(duration_s * rate_hz)
        for k in range(n):
            t = k / rate_hz
            i = 20.0 + 5.0 * math.sin(2 * math.pi * t / 30.0)
            q += i / rate_hz
            rec.emit(
                "BATTERY_STATUS",
                t0 + round(t * 1e9),
                id=0,
                battery_function=0,
                type=1,
                temperature=32767,
                voltages=[4000, 4000, 4000] + [65535] * 7,
                current_battery=round(i * 100),
                current_consumed=round(q / 3.6),
                energy_consumed=-1,
                battery_remaining=max(0, round(100 * (1 - k / (n - 10)))),
            )
    return path
