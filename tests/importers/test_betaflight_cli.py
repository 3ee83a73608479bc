"""`uav-energy import` and `replay` on Betaflight blackbox logs as a user runs them: the real
log replays straight from its .bbl, and damaged or foreign input, a flight the file does
not hold and a missing orangebox are each one error line, exit code 2, no traceback."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

from tests.cli_guard import run_cli, run_process
from tests.importers import BETAFLIGHT_NAME, read_back, real_log
from uav_energy.importers import import_log
from uav_energy.importers.betaflight import BLACKBOX_MAGIC

SRC = Path(__file__).resolve().parents[2] / "src"


def _one_error_line(r) -> str:
    assert r.code == 2, r.stderr
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    return r.error_lines[0]


def test_replay_reads_the_bbl_directly_and_predicts_with_the_measured_charge(tmp_path):
    log = real_log(BETAFLIGHT_NAME)
    r = run_process(
        [sys.executable, "-m", "uav_energy", "replay", str(log), "--headless", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        # this checkout's code, whichever one the environment has installed
        env={
            **os.environ,
            "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]),
        },
    )
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["imported_from"] == "betaflight" and s["predictions"] > 100
    assert s["log_duration_s"] == pytest.approx(24.6, abs=0.3)
    assert s["consumed_model_as"] is not None and s["consumed_model_as"] > 0
    assert s["consumed_measured_as"] == pytest.approx(229 * 3.6, abs=15 * 3.6)


def test_replay_and_import_take_the_flight(tmp_path):
    log = real_log(BETAFLIGHT_NAME)
    r = run_cli(["import", str(log), "-o", str(tmp_path / "f1.mcap"), "--flight", "1"])
    assert r.code == 0, r.stderr
    assert "flight 1 of the 2 in the file (chosen with --flight), 3.5 s" in r.stdout
    assert "ibata_scale) is 80" in r.stdout  # the current-sensor scale, on the terminal
    r = run_cli(["replay", str(log), "--flight", "1", "--headless", "--json"])
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["log_duration_s"] == pytest.approx(3.5, abs=0.1)


@pytest.mark.parametrize("command", ["import", "replay"])
def test_a_flight_the_file_does_not_hold_is_one_line(tmp_path, command):
    argv = [command, str(real_log(BETAFLIGHT_NAME)), "--flight", "3"]
    argv += ["-o", str(tmp_path / "f3.mcap")] if command == "import" else ["--headless"]
    line = _one_error_line(run_cli(argv))
    assert "there is no flight 3: the file holds 2 flights (1: 3.5 s, 2: 24.6 s)" in line
    assert "(hint: give --flight 1 to 2)" in line
    assert not (tmp_path / "f3.mcap").exists()


def test_without_orangebox_the_command_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "orangebox", None)  # `import orangebox` fails
    argv = ["import", str(real_log(BETAFLIGHT_NAME)), "-o", str(tmp_path / "out.mcap")]
    line = _one_error_line(run_cli(argv))
    assert "needs the optional orangebox package" in line
    assert line.endswith("(hint: pip install 'uav-energy[betaflight]')")


@pytest.mark.parametrize(
    ("name", "body"),
    [
        ("garbage.bbl", bytes(range(256)) * 20),  # the header line, then no header at all
        ("header_only.txt", b""),
        ("header_cut.bbl", None),  # the real log's first 3000 bytes: inside its header
    ],
)
def test_a_blackbox_header_with_nothing_readable_after_it_is_one_line(tmp_path, name, body):
    if body is None:
        data = real_log(BETAFLIGHT_NAME).read_bytes()[:3000]
    else:
        data = BLACKBOX_MAGIC + b"\n" + body
    (tmp_path / name).write_bytes(data)
    line = _one_error_line(
        run_cli(["import", str(tmp_path / name), "-o", str(tmp_path / "o.mcap")])
    )
    assert f"{tmp_path / name}: betaflight: byte " in line and "no flight could be read" in line
    assert not (tmp_path / "o.mcap").exists()


def test_a_cut_log_converts_up_to_the_cut_and_reports_where(tmp_path):
    data = real_log(BETAFLIGHT_NAME).read_bytes()
    cut = int(len(data) * 0.6)
    (tmp_path / "cut.bbl").write_bytes(data[:cut])
    full = import_log(real_log(BETAFLIGHT_NAME), tmp_path / "full.mcap")
    report = import_log(tmp_path / "cut.bbl", tmp_path / "cut.mcap")
    assert report.problems[0].offset == cut and "cut short" in report.problems[0].reason
    assert 10.0 < report.duration_s < full.duration_s
    rpm_cut = [m["rpm"] for m in read_back(tmp_path / "cut.mcap").messages("ESC_STATUS")]
    rpm_full = [m["rpm"] for m in read_back(tmp_path / "full.mcap").messages("ESC_STATUS")]
    assert rpm_cut[:-1] == rpm_full[: len(rpm_cut) - 1]  # a prefix (the last window may be short)


def test_flipped_bytes_lose_frames_not_the_import(tmp_path):
    data = bytearray(real_log(BETAFLIGHT_NAME).read_bytes())
    for k in range(20):  # spread over flight 2's frames
        data[200_000 + 40_000 * k] ^= 0xFF
    (tmp_path / "flipped.bbl").write_bytes(bytes(data))
    report = import_log(tmp_path / "flipped.bbl", tmp_path / "out.mcap")
    assert report.duration_s == pytest.approx(24.6, abs=0.3)
    assert report.written["ESC_STATUS"] >= 1200
    dropped = [s for s in report.skipped if s.reason == "damaged: dropped by orangebox"]
    assert dropped and 0 < dropped[0].count < 1000


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_header_followed_by_random_bytes_is_no_flight(tmp_path, seed):
    """The first log's header, then 50 kB of noise: orangebox parses a few frames of
    nonsense (negative or tiny spans), which are no flight (found by a hostile run)."""
    import random

    data = real_log(BETAFLIGHT_NAME).read_bytes()
    header_end = data.index(b"\nI", 0) + 1  # the header lines end before the first frame
    rng = random.Random(seed)
    (tmp_path / "noise.bbl").write_bytes(data[:header_end] + rng.randbytes(50_000))
    line = _one_error_line(run_cli(["import", tmp_path / "noise.bbl", "-o", tmp_path / "o.mcap"]))
    assert "betaflight: byte" in line and "no flight could be read" in line
    assert not (tmp_path / "o.mcap").exists()


def test_import_json_prints_the_report(tmp_path):
    r = run_cli(["import", real_log(BETAFLIGHT_NAME), "-o", tmp_path / "o.mcap", "--json"])
    assert r.code == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["format"] == "betaflight" and report["written"]["ESC_STATUS"] > 1000


def test_a_replay_of_a_cut_log_says_the_log_is_damaged(tmp_path):
    data = real_log(BETAFLIGHT_NAME).read_bytes()
    (tmp_path / "cut.bbl").write_bytes(data[:300_000])
    r = run_cli(["replay", tmp_path / "cut.bbl", "--headless"])
    assert r.code == 0, r.stderr
    assert any("log damage" in ln and "byte 300000" in ln for ln in r.stdout.splitlines())
    assert "the log is damaged" in r.stderr
    s = json.loads(run_cli(["replay", tmp_path / "cut.bbl", "--headless", "--json"]).stdout)
    assert s["import_problems"] and "byte 300000" in s["import_problems"][0]


def test_a_replay_repeats_what_the_import_warned_of(tmp_path):
    """(a hostile run: replay never mentioned the header's x5 current-sensor scale)"""
    r = run_cli(["replay", real_log(BETAFLIGHT_NAME), "--headless"])
    assert r.code == 0, r.stderr
    row = next(ln for ln in r.stdout.splitlines() if ln.startswith("import warning"))
    assert "current-sensor scale" in row and "80" in row
