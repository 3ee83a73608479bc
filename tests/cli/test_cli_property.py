"""For random argument vectors of every subcommand, the CLI either runs or exits non-zero
with one line on stderr: never a traceback, never a changed input (issue 15)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.cli_guard import main, run_cli

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"

NUMBERS = ["0", "-1", "1", "0.5", "2", "300", "nan", "inf", "-inf", "1e400", "abc", "", "99", "256"]
# per subcommand: its options, the arguments it always gets, and what bounds its run time
# (appended last, so they win over a random value of the same option)
OPTIONS = {
    "replay": [
        "--start",
        "--end",
        "--pole-pairs",
        "--reserve",
        "--safety-factor",
        "--safety-margin",
        "--sysid",
        "--packs",
        "--dlc-power",
        "--current-mode",
        "--mission",
        "--profile",
        "--export",
        "--external-force",
        "--dlc-source",
        "--flight",
    ],
    "live": [
        "--pole-pairs",
        "--reserve",
        "--sysid",
        "--packs",
        "--mission",
        "--profile",
        "--export",
        "--safety-margin",
        "--publish",
    ],
    "sim": [
        "--pole-pairs",
        "--packs",
        "--seed",
        "--loss",
        "--duplicate",
        "--reorder",
        "--dropout",
        "--dropout-at",
        "--gusts",
        "--gust-period",
        "--physics-dt",
        "--motor-lag",
        "--rpm-noise",
        "--sysid",
        "--mission",
        "--profile",
        "--record",
        "--rate",
        "--current-mode",
    ],
    "calibrate": ["--pole-pairs", "--accel-window", "--truth", "--profile", "--plot", "-o"],
    "validate": [
        "--pole-pairs",
        "--fit-fraction",
        "--truth",
        "--profile",
        "--plot",
        "--profile-out",
        "--current-mode",
    ],
    "import": ["-o", "--flight"],
    "paper": ["--variant", "--profile", "--figures"],
    "demo": ["--seed", "--mission", "--profile", "--export", "--speed"],
}


OUTPUT_OPTIONS = {"--export", "--record", "-o", "--plot", "--profile-out", "--figures"}


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("cli-property")
    short = d / "short.mcap"  # 40 s of the survey with its input frames: a quick flight log
    assert (
        main(["replay", SURVEY, "--headless", "--end", "40", "--export", short, "--copy-input"])
        == 0
    )
    text = d / "notes.toml"
    text.write_text('name = "x"\n[motor]\nbogus = 1\n', encoding="utf-8")
    (d / "folder").mkdir()
    return {
        "log": str(short),
        "toml": str(text),
        "folder": str(d / "folder"),
        "missing": str(d / "no" / "such" / "file.mcap"),
        "new": str(d / "out.mcap"),
        "new_png": str(d / "out.png"),
        "new_toml": str(d / "out.toml"),
    }


def _values(files: dict[str, str]) -> list[str]:
    return [
        *NUMBERS,
        *files.values(),
        "survey",
        "paper",
        "esc",
        "x=1",
        "1,2",
        "1,2,3",
        "udpout:127.0.0.1:9",
    ]


def _base(cmd: str, files: dict[str, str]) -> tuple[list[str], list[str]]:
    log = files["log"]
    return {
        "replay": ([log, "--headless"], ["--speed", "0"]),
        "live": (["--headless"], ["--connect", "udpin:127.0.0.1:0", "--duration", "0.2"]),
        "sim": (
            [],
            ["--speed", "0", "--duration", "3", "--connect", "udpout:127.0.0.1:9", "--quiet"],
        ),
        "calibrate": ([log, "-o", files["new_toml"]], []),
        "validate": ([log], []),
        "import": ([log], []),
        "paper": ([], []),
        "demo": (["--headless"], ["--duration", "0.3", "--speed", "50"]),
    }[cmd]


@settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_random_argument_vectors_run_or_fail_in_one_line(files, data):
    cmd = data.draw(st.sampled_from(sorted(OPTIONS)), label="command")
    head, tail = _base(cmd, files)
    values = _values(files)
    # an output may be any path, the log included only where the command reads it (the
    # guard refuses it there); elsewhere the log is a plain file it may replace, and the
    # examples after would not replay the same log
    reads_log = cmd in ("replay", "calibrate", "validate", "import")
    outputs = [v for v in values if v != files["log"] or reads_log]

    def value_for(opt: str) -> st.SearchStrategy[str]:
        return st.sampled_from(outputs if opt in OUTPUT_OPTIONS else values)

    picks = data.draw(
        st.lists(
            st.sampled_from(OPTIONS[cmd]).flatmap(
                lambda opt: st.tuples(st.just(opt), value_for(opt))
            ),
            max_size=4,
        ),
        label="options",
    )
    argv = [cmd, *head]
    for opt, val in picks:
        argv += [opt, val]
    argv += tail
    r = run_cli(argv)  # also checks that no input changed
    assert "Traceback" not in r.stderr, argv
    if r.code != 0:
        assert len(r.error_lines) == 1, (argv, r.stderr)
        assert r.error_lines[0].startswith("uav-energy"), (argv, r.stderr)
    for p in Path(files["folder"]).parent.rglob("*.partial-*"):
        shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink()
        raise AssertionError(f"{argv}: a temporary output was left behind: {p}")
