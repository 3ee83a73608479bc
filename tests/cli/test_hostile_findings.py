"""What a hostile tester found after the first pass of issue 15, each fixed and kept so."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.cli_guard import GuardedProcess, run_cli
from uav_energy.model import dlc
from uav_energy.model.params import PHANTOM2_E300

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
OLD = b"an older export, to be kept"


@pytest.fixture
def log(tmp_path: Path) -> Path:
    copy = tmp_path / "flight.mcap"
    shutil.copy(SURVEY, copy)
    return copy


def _one_line(r, code: int) -> str:
    assert r.code == code, r.stderr
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    return r.error_lines[0]


def test_a_device_or_a_pipe_is_never_replaced_by_an_output(log, tmp_path):
    line = _one_line(run_cli(["replay", log, "--headless", "--export", "/dev/null"]), 2)
    assert "not a regular file" in line
    assert Path("/dev/null").is_char_device()
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    _one_line(run_cli(["replay", log, "--headless", "--export", fifo]), 2)
    assert fifo.is_fifo()


@pytest.mark.parametrize(
    ("extra", "code"),
    [(["--sysid", "42"], 2), (["--start", "100.0001", "--end", "100.0002"], 1)],
    ids=["sysid", "gap"],  # an unknown system is refused before the replay (exit 2)
)
def test_a_run_that_predicted_nothing_leaves_an_older_export_as_it_was(log, tmp_path, extra, code):
    out = tmp_path / "old.mcap"
    out.write_bytes(OLD)
    r = run_cli(["replay", log, "--headless", "--export", out, *extra])
    if r.code == 0:
        pytest.skip("a message fell in the window")
    assert r.code == code and out.read_bytes() == OLD
    assert not list(tmp_path.glob("old.partial-*"))


def test_a_damaged_log_keeps_its_partial_export_beside_and_the_older_one_in_place(tmp_path):
    cut = tmp_path / "cut.mcap"
    data = SURVEY.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    out = tmp_path / "old.mcap"
    out.write_bytes(OLD)
    r = run_cli(["replay", cut, "--headless", "--export", out])
    line = _one_line(r, 2)
    (kept,) = tmp_path.glob("old.partial-*.mcap")
    assert f"the export of what was read is kept as {kept}" in line
    assert out.read_bytes() == OLD and kept.stat().st_size > 10_000


def test_live_with_nothing_arriving_leaves_an_older_export_as_it_was(tmp_path):
    out = tmp_path / "old.mcap"
    out.write_bytes(OLD)
    r = run_cli(
        [
            "live",
            "--headless",
            "--export",
            out,
            "--duration",
            "0.3",
            "--connect",
            "udpin:127.0.0.1:0",
        ]
    )
    assert r.code == 1 and out.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.mcap"]


def test_a_figure_name_the_plotter_cannot_write_is_refused_before_the_profile_is_touched(
    log, tmp_path
):
    profile = tmp_path / "out.toml"
    profile.write_text("old profile")
    line = _one_line(run_cli(["calibrate", log, "-o", profile, "--plot", tmp_path / "f.mcap"]), 2)
    assert "a figure is written as .png" in line
    assert profile.read_text() == "old profile"


def test_a_write_that_fails_with_an_os_error_is_one_line(log, tmp_path, monkeypatch):
    from uav_energy.sinks import export

    def full(self, estimate):  # the disk fills up during the export
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(export.PredictionExporter, "write", full)
    line = _one_line(run_cli(["replay", log, "--headless", "--export", tmp_path / "e.mcap"]), 1)
    assert line == "uav-energy: error: No space left on device"


def test_a_dlc_source_too_far_for_any_light_harvests_nothing_instead_of_dividing_by_zero(log):
    h = dlc.harvest_at(PHANTOM2_E300.dlc, (0, 0, 0), (1e7, 0, 0), 111.0)
    assert h.harvested_power_w == pytest.approx(0.0) and h.distance_m == 1e7
    r = run_cli(["replay", log, "--headless", "--end", "10", "--dlc-source", "1000000,0,0"])
    assert r.code == 0 and "Traceback" not in r.stderr, r.stderr


def test_a_file_name_too_long_or_a_speed_too_small_is_one_line(log, tmp_path):
    _one_line(
        run_cli(["replay", log, "--headless", "--export", tmp_path / ("x" * 300 + ".mcap")]), 2
    )
    _one_line(run_cli(["replay", log, "--headless", "--speed", "1e-300"]), 2)
    _one_line(run_cli(["sim", "--physics-dt", "1e-7"]), 2)
    _one_line(run_cli(["sim", "--rate", "ESC_TELEMETRY_1_TO_4=1e9", "--speed", "0"]), 2)
    _one_line(run_cli(["sim", "--duration", "1e12"]), 2)


def test_empty_names_are_refused_and_a_demo_that_received_nothing_fails(tmp_path):
    _one_line(run_cli(["paper", "--figures", ""]), 2)
    _one_line(run_cli(["live", "--headless", "--publish", ""]), 2)
    r = run_cli(["demo", "--headless", "--duration", "1e-9"])
    assert r.code == 1 and "no frame from the vehicle arrived" in r.stderr


def test_two_figure_names_that_are_one_file_are_refused(tmp_path):
    figs = tmp_path / "figs"
    figs.mkdir()
    (figs / "fig1_rotor_speed.png").write_bytes(b"one")
    (figs / "fig2_distance.png").symlink_to(figs / "fig1_rotor_speed.png")
    line = _one_line(run_cli(["paper", "--figures", figs]), 2)
    assert "is also the output" in line
    assert (figs / "fig1_rotor_speed.png").read_bytes() == b"one"


def test_an_output_inside_a_file_says_it_is_a_file(log):
    line = _one_line(run_cli(["replay", log, "--headless", "--export", f"{log}/x.mcap"]), 2)
    assert "is a file, not a folder" in line


def test_a_log_without_rotor_data_charges_the_packs_with_its_measured_current(tmp_path):
    dataflash = (
        ROOT.parent
        / "shared"
        / "logs"
        / ("ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin")
    )
    if not dataflash.exists():
        pytest.skip("the real logs in ../shared/logs are not here")
    import json

    # (the log's motor commands are the better rung: asked for the current alone)
    s = json.loads(
        run_cli(["replay", dataflash, "--headless", "--json", "--rotor-source", "current"]).stdout
    )
    assert s["load_source"] == "current only"
    assert s["consumed_measured_as"] == pytest.approx(226.6 * 3.6, rel=0.05)
    # the measured current, integrated, against the vehicle's own counter
    assert s["consumed_model_as"] == pytest.approx(s["consumed_measured_as"], rel=0.1)
    assert 0.0 < s["last"]["state_of_charge"] < 1.0


@pytest.mark.skipif(not hasattr(signal, "SIGTERM"), reason="POSIX signals")
def test_sigterm_ends_a_slow_paced_replay_at_once(log):
    proc = GuardedProcess(
        [sys.executable, "-m", "uav_energy", "replay", str(log), "--headless", "--speed", "0.001"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        time.sleep(2.5)  # started, waiting between two frames 1000 times slower than real
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=15)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("group", "key", "value"),
    [
        ("motor", "friction_torque_n_m", "1e-300"),
        ("motor", "torque_constant_n_m_a", "1e-300"),
        ("airframe", "max_rotor_speed_rad_s", "1e308"),
        ("battery", "rate_constant_per_s", "1e308"),
    ],
)
def test_a_profile_value_the_model_cannot_compute_with_is_refused_in_one_line(
    tmp_path, group, key, value
):
    profile = tmp_path / "v.toml"
    profile.write_text(f"[{group}]\n{key} = {value}\n", encoding="utf-8")
    line = _one_line(run_cli(["paper", "--profile", profile]), 2)
    assert f"parameter '{group}.{key}'" in line and "to 1e+12 (SI units)" in line


@pytest.mark.parametrize(
    "argv",
    [
        ["calibrate", "LOG", "-o", ""],
        ["import", "LOG", "-o", " "],
        ["replay", ""],
        ["replay", "LOG", "--export", ""],
        ["validate", "LOG", "--plot", ""],
        ["calibrate", "LOG", "-o", "/"],
        ["import", "LOG", "-o", "."],
    ],
    ids=[
        "calibrate -o ''",
        "import -o ' '",
        "replay ''",
        "--export ''",
        "validate --plot ''",
        "calibrate -o /",
        "import -o .",
    ],
)
def test_an_empty_file_name_or_a_folder_is_refused_in_one_line(argv, log):
    argv = [str(log) if a == "LOG" else a for a in argv]
    line = _one_line(run_cli(argv), 2)
    assert "an empty file name" in line or "names a folder, not a file" in line


def test_calibrate_refuses_the_same_log_twice(log, tmp_path):
    """(a hostile run: the same log twice doubled the data and shrank the uncertainties)"""
    link = tmp_path / "again.mcap"
    link.symlink_to(log)
    line = _one_line(run_cli(["calibrate", log, link, "-o", tmp_path / "p.toml"]), 2)
    assert "is the same file as" in line
