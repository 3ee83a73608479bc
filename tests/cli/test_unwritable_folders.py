"""An output folder in which no file can be made is refused before any work, whoever runs
the command. The output guard asked ``os.access``, which answers from permission bits and
mount flags: for root it says yes to /proc (and to other filesystems that refuse new files
for reasons of their own), so ``calibrate -o /proc/x.toml`` ran the whole fit and lost it,
``replay --export`` failed only when the export was opened and ``sim --record`` named its
temporary file in the error. The guard now makes and removes a file in the folder.

A read-only bind mount and an immutable folder (chattr +i) are refused too; ``os.access``
already saw those as root on Linux, so these cases pass with either check."""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.cli_guard import run_cli

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
linux_proc = pytest.mark.skipif(
    not Path("/proc/self").is_dir(), reason="needs Linux's /proc (a folder no file can be made in)"
)


@pytest.fixture
def log(tmp_path: Path) -> Path:
    copy = tmp_path / "flight.mcap"
    shutil.copy(SURVEY, copy)
    return copy


def _refused_up_front(r, folder: str) -> str:
    assert r.code == 2, r.stderr
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    line = r.error_lines[0]
    assert f"the folder {folder} is not writable" in line, line
    assert "replay [" not in r.stderr and "sim t=" not in r.stderr
    return line


@linux_proc
def test_calibrate_into_a_folder_no_file_can_be_made_in_is_refused_before_the_fit(log, monkeypatch):
    calibrate = importlib.import_module("uav_energy.calibration.calibrate")  # the module

    def no_fit(*_args, **_kwargs):
        raise AssertionError("the fit ran")

    monkeypatch.setattr(calibrate, "calibrate_logs", no_fit)
    _refused_up_front(run_cli(["calibrate", log, "-o", "/proc/uav-energy-test.toml"]), "/proc")


@linux_proc
@pytest.mark.parametrize(
    "argv",
    [
        ["replay", "{log}", "--headless", "--export", "/proc/uav-energy-test.mcap"],
        ["sim", "--duration", "1", "--record", "/proc/uav-energy-test.mcap"],
        ["validate", "{log}", "--plot", "/proc/uav-energy-test.png"],
    ],
    ids=["replay", "sim", "validate"],
)
def test_an_output_in_proc_is_refused_before_any_work(log, argv):
    r = run_cli([a.format(log=log) for a in argv])
    line = _refused_up_front(r, "/proc")
    assert ".partial-" not in line


def test_the_check_leaves_nothing_in_the_folder(log, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    assert (
        run_cli(["replay", log, "--headless", "--end", "3", "--export", out / "e.mcap"]).code == 0
    )
    assert sorted(p.name for p in out.iterdir()) == ["e.mcap"]


@pytest.fixture
def read_only_mount(tmp_path: Path):
    """A folder bind-mounted read-only on itself (root, Linux, mount allowed)."""
    if os.geteuid() != 0 or not sys.platform.startswith("linux") or not shutil.which("mount"):
        pytest.skip("a read-only bind mount needs root on Linux")
    folder = tmp_path / "ro"
    folder.mkdir()
    made = subprocess.run(["mount", "--bind", folder, folder], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"mount --bind is not allowed here: {made.stderr.decode().strip()}")
    try:
        ro = subprocess.run(["mount", "-o", "remount,bind,ro", folder, folder], capture_output=True)
        if ro.returncode != 0:
            pytest.skip(f"a read-only remount is not allowed here: {ro.stderr.decode().strip()}")
        yield folder
    finally:
        subprocess.run(["umount", folder], capture_output=True)


@pytest.fixture
def immutable_folder(tmp_path: Path):
    """A folder with the immutable attribute (chattr +i: root, a filesystem that has it)."""
    if os.geteuid() != 0 or not shutil.which("chattr"):
        pytest.skip("chattr +i needs root and chattr")
    folder = tmp_path / "immutable"
    folder.mkdir()
    made = subprocess.run(["chattr", "+i", folder], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"chattr +i is not supported here: {made.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["chattr", "-i", folder], capture_output=True)


def test_an_export_into_a_read_only_mount_is_refused_before_the_replay(log, read_only_mount):
    r = run_cli(["replay", log, "--headless", "--export", read_only_mount / "e.mcap"])
    _refused_up_front(r, str(read_only_mount))


def test_an_export_into_an_immutable_folder_is_refused_before_the_replay(log, immutable_folder):
    r = run_cli(["replay", log, "--headless", "--export", immutable_folder / "e.mcap"])
    _refused_up_front(r, str(immutable_folder))
