"""A file name with a newline (or another control character) in it is quoted escaped, so
every error line stays one line: ``uav-energy: error: no\\nsuch.mcap: no such file``.
Before, the newline went to the terminal as it is and split the message in two."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from tests.cli_guard import run_cli

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
# a newline, a carriage return, an escape sequence (colours the terminal), a Unicode line
# separator and a C1 next-line: each ends a line for a terminal or for str.splitlines
NASTY = {"newline": "\n", "return": "\r", "escape": "\x1b[31m", "u2028": "\u2028", "c1": "\x85"}


def _escaped(c: str) -> str:
    return repr(c)[1:-1]


@pytest.fixture(params=sorted(NASTY), ids=sorted(NASTY))
def c(request) -> str:
    return NASTY[request.param]


def _one_error_line(r, code: int = 2) -> str:
    assert r.code == code, r.stderr
    lines = r.error_lines
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    line = lines[0]
    assert line.startswith("uav-energy: error: ") and line.isprintable(), repr(line)
    return line


def _cases(c: str, here: Path) -> list[tuple[list[object], str]]:
    """(argv, the escaped name the error must quote); files made in ``here``."""
    log = here / f"fl{c}ight.mcap"
    shutil.copy(SURVEY, log)
    cut = here / f"cu{c}t.mcap"
    cut.write_bytes(SURVEY.read_bytes()[:50_000])
    mission = here / f"m{c}is.toml"
    mission.write_text("bad", encoding="utf-8")
    profile = here / f"pro{c}file.toml"
    profile.write_text("x=", encoding="utf-8")
    e = _escaped(c)
    return [
        (["replay", f"no{c}such.mcap", "--headless"], f"no{e}such.mcap"),
        (["replay", cut, "--headless"], f"cu{e}t.mcap"),
        (["replay", log, "--headless", "--end", "2", "--mission", mission], f"m{e}is.toml"),
        (
            ["replay", log, "--headless", "--end", "2", "--mission", f"no{c}such.plan"],
            f"no{e}such.plan",
        ),
        (["replay", log, "--headless", "--end", "2", "--profile", profile], f"pro{e}file.toml"),
        (["replay", log, "--headless", "--export", f"no{c}dir/x.mcap"], f"no{e}dir"),
        (["replay", log, "--headless", "--export", log], f"fl{e}ight.mcap"),
        (["import", f"no{c}such.tlog", "-o", "x.mcap"], f"no{e}such.tlog"),
        (["paper", "--figures", log], f"fl{e}ight.mcap"),
        (["calibrate", log, "-o", "x.toml", "--plot", f"a{c}b.mcap"], f"a{e}b.mcap"),
        (["sim", "--mission", f"m{c}.toml"], f"m{e}.toml"),
    ]


def test_every_error_that_quotes_a_name_with_a_control_character_is_one_line(c, tmp_path):
    os.chdir(tmp_path)
    for argv, quoted in _cases(c, tmp_path):
        line = _one_error_line(run_cli(argv))
        assert quoted in line, (argv, line)


def test_an_os_error_on_a_name_with_a_newline_is_one_line(tmp_path, monkeypatch):
    """The CLI's last resort (an OSError no command turned into an error) quotes the
    file name escaped too."""
    from uav_energy import cli

    def fail(args):
        raise FileNotFoundError(2, "No such file or directory", "a\nb.mcap")

    monkeypatch.setattr(cli, "cmd_paper", fail)
    line = _one_error_line(run_cli(["paper"]), 1)
    assert line == "uav-energy: error: a\\nb.mcap: No such file or directory"


def test_the_summary_of_a_damaged_log_with_a_newline_in_its_name_keeps_one_row_a_line(tmp_path):
    cut = tmp_path / "cu\nt.mcap"
    cut.write_bytes(SURVEY.read_bytes()[:50_000])
    r = run_cli(["replay", cut, "--headless"])
    _one_error_line(r)
    rows = r.stdout.splitlines()
    assert [x for x in rows if x.startswith("log  ")] == [f"log{' ' * 32}{tmp_path}/cu\\nt.mcap"]
    assert all(x[:1].isalpha() for x in rows), rows  # no row starts with a broken-off half
