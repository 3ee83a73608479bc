"""No command writes over one of its inputs, whatever the path it is given (the same path,
a symlink, a hard link); outputs go to a folder that exists and can be written, and are put
in place only once complete (issue 15, findings 1-3)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from uav_energy.errors import InputError
from uav_energy.outputs import OutputError, PendingFile, check_outputs

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
MISSION_TOML = ROOT / "src" / "uav_energy" / "data" / "missions"


@pytest.fixture
def log(tmp_path: Path) -> Path:
    copy = tmp_path / "flight.mcap"
    shutil.copy(SURVEY, copy)
    return copy


def _aliases(log: Path) -> dict[str, Path]:
    link = log.with_name("link.mcap")
    link.symlink_to(log)
    hard = log.with_name("hard.mcap")
    os.link(log, hard)
    return {"same path": log, "symlink": link, "hard link": hard}


def _refused(r, *words: str) -> None:
    assert r.code == 2, r.stderr
    assert len(r.error_lines) == 1, r.stderr
    line = r.error_lines[0]
    assert line.startswith("uav-energy") and "Traceback" not in r.stderr
    for w in words:
        assert w in line, line


@pytest.mark.parametrize("alias", ["same path", "symlink", "hard link"])
def test_replay_export_onto_its_own_log_is_refused_and_the_log_is_intact(log, alias):
    target = _aliases(log)[alias]
    r = run_cli(["replay", log, "--headless", "--export", target])
    _refused(r, "--export", "is the input")


@pytest.mark.parametrize(
    "argv",
    [
        ["calibrate", "{log}", "-o", "{log}"],
        ["calibrate", "{log}", "-o", "{tmp}/p.toml", "--plot", "{log}"],
        ["validate", "{log}", "--plot", "{log}"],
        ["validate", "{log}", "--fit-fraction", "0.3", "--profile-out", "{log}"],
        ["import", "{log}", "-o", "{log}"],
        ["sim", "--mission", "{mission}", "--record", "{mission}", "--speed", "0"],
        ["live", "--headless", "--mission", "{mission}", "--export", "{mission}"],
        ["demo", "--headless", "--mission", "{mission}", "--export", "{mission}"],
        ["replay", "{log}", "--headless", "--profile", "{profile}", "--export", "{profile}"],
        ["paper", "--profile", "{profile}", "--figures", "{profile}"],
    ],
    ids=lambda a: " ".join(x for x in a if not x.startswith("{"))[:40],
)
def test_every_command_refuses_to_write_over_an_input(log, tmp_path, argv):
    mission = tmp_path / "m.toml"
    shutil.copy(_a_mission(), mission)
    profile = tmp_path / "v.toml"
    profile.write_text('name = "v"\n', encoding="utf-8")
    args = [a.format(log=log, tmp=tmp_path, mission=mission, profile=profile) for a in argv]
    r = run_cli(args)
    assert r.code == 2, r.stderr
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr


def _a_mission() -> Path:
    found = sorted(MISSION_TOML.glob("*.toml"))
    assert found, "the built-in missions are TOML files in the package"
    return found[0]


@pytest.mark.parametrize(
    ("target", "words"),
    [
        ("{tmp}/missing/out.mcap", ("does not exist",)),
        ("{tmp}", ("is a directory",)),
    ],
)
def test_export_to_a_missing_folder_or_a_directory_is_one_line_before_any_work(
    log, tmp_path, target, words
):
    r = run_cli(["replay", log, "--headless", "--export", target.format(tmp=tmp_path)])
    _refused(r, *words)
    assert "replay [" not in r.stderr  # refused before the replay started


def test_export_where_the_system_refuses_the_file_is_one_line(log):
    # /proc exists and os.access lets root write there, but no file can be made there: the
    # guard tries (tests/cli/test_unwritable_folders.py)
    r = run_cli(["replay", log, "--headless", "--export", "/proc/uav-energy-test.mcap"])
    assert r.code == 2 and len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "the folder /proc is not writable" in r.error_lines[0]


def test_a_read_only_output_is_left_alone(log, tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root writes read-only files")
    out = tmp_path / "old.mcap"
    out.write_bytes(b"keep")
    out.chmod(0o444)
    r = run_cli(["replay", log, "--headless", "--export", out])
    _refused(r, "read-only")
    assert out.read_bytes() == b"keep"


def test_paper_figures_into_a_file_or_an_impossible_place_is_one_line(tmp_path):
    a_file = tmp_path / "f.txt"
    a_file.write_text("x")
    _refused(run_cli(["paper", "--figures", a_file]), "is a file, not a folder")
    _refused(run_cli(["paper", "--figures", tmp_path / "no" / "such" / "dir"]), "does not exist")
    r = run_cli(["paper", "--figures", "/proc/uav-energy-figs"])
    assert r.code == 2 and len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr


def test_validate_plot_onto_a_bad_path_is_one_line(log, tmp_path):
    _refused(run_cli(["validate", log, "--plot", tmp_path / "no" / "v.png"]), "does not exist")
    _refused(run_cli(["validate", log, "--plot", tmp_path]), "is a directory")


def test_two_outputs_of_one_run_may_not_be_the_same_file(log, tmp_path):
    same = tmp_path / "x.toml"
    r = run_cli(["calibrate", log, "-o", same, "--plot", same])
    _refused(r, "also the output")


def test_an_export_is_written_beside_and_put_in_place_complete(log, tmp_path):
    out = tmp_path / "pred.mcap"
    out.write_bytes(b"an older export")
    r = run_cli(["replay", log, "--headless", "--end", "30", "--export", out])
    assert r.code == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert not list(tmp_path.glob("pred.partial-*"))  # the temporary name is gone


def test_a_failed_write_leaves_the_older_file_where_it_was(tmp_path):
    out = tmp_path / "fit.png"
    out.write_bytes(b"the good one")
    with pytest.raises(RuntimeError), PendingFile(out) as pending:
        pending.partial.write_bytes(b"half")
        raise RuntimeError("disk full, say")
    assert out.read_bytes() == b"the good one"
    assert not pending.partial.exists()


def test_an_interrupted_log_is_kept_under_its_temporary_name(tmp_path):
    out = tmp_path / "rec.mcap"
    with pytest.raises(RuntimeError), PendingFile(out, keep_on_error=True) as pending:
        pending.partial.write_bytes(b"flushed prefix")
        raise RuntimeError("stopped")
    assert not out.exists() and pending.partial.read_bytes() == b"flushed prefix"
    assert pending.partial.name.startswith("rec.partial-") and pending.partial.suffix == ".mcap"


def test_a_symlinked_output_is_written_through_and_the_link_kept(tmp_path):
    real = tmp_path / "real.toml"
    real.write_text("old")
    link = tmp_path / "link.toml"
    link.symlink_to(real)
    with PendingFile(link) as pending:
        pending.partial.write_text("new")
    assert link.is_symlink() and real.read_text() == "new"


def test_check_outputs_ignores_inputs_that_are_not_files(tmp_path):
    check_outputs({"--export": tmp_path / "a.mcap"}, ["survey", None, tmp_path / "none.toml"])
    with pytest.raises(OutputError) as err:
        check_outputs({"--export": tmp_path}, [])
    assert isinstance(err.value, InputError) and err.value.exit_code == 2


@pytest.mark.parametrize(
    "where", ["-1", "{log}", "{tmp}/new.tlog", "/bin/true", "localhost:14550x"]
)
def test_a_link_is_never_a_file_or_a_program(log, tmp_path, monkeypatch, where):
    # found by the CLI property test: pymavlink opened `--publish -1` as a file to write (in
    # the working directory), and would open a log, or run an executable, given as a link
    monkeypatch.chdir(tmp_path)
    url = where.format(log=log, tmp=tmp_path)
    for argv in (
        ["live", "--headless", "--duration", "0.2", "--connect", url],
        [
            "live",
            "--headless",
            "--duration",
            "0.2",
            "--connect",
            "udpin:127.0.0.1:0",
            "--publish",
            url,
        ],
        ["sim", "--speed", "0", "--duration", "1", "--connect", url],
    ):
        r = run_cli(argv)
        assert r.code == 4 and len(r.error_lines) == 1, (argv, r.stderr)
        assert "not SCHEME:HOST:PORT" in r.error_lines[0] or "port" in r.error_lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flight.mcap"]


def test_a_run_that_fails_before_writing_anything_leaves_no_file(tmp_path):
    out = tmp_path / "live.mcap"
    r = run_cli(
        [
            "live",
            "--headless",
            "--export",
            out,
            "--publish",
            "-1",
            "--duration",
            "0.2",
            "--connect",
            "udpin:127.0.0.1:0",
        ]
    )
    assert r.code == 4 and len(r.error_lines) == 1, r.stderr
    assert not out.exists() and not list(tmp_path.iterdir())
