"""Every numeric option of every command goes through one validation (finite, in range),
refused before any work in one line of the same shape (issue 15, findings 3-4)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from uav_energy.cli import build_parser
from uav_energy.commands.arguments import integer, number

ROOT = Path(__file__).resolve().parents[2]
SURVEY = str(ROOT / "replay_logs" / "survey_drain.mcap")
SHAPE = re.compile(
    r"^uav-energy: error: argument [-\w/]+: must be .* got '.*' "
    r"\(hint: see uav-energy \w+ --help\)$"
)

# (command and what it needs, option, a value to refuse); each case is a finding or its kin
CASES = [
    (["replay", SURVEY, "--headless"], "--pole-pairs", "0"),
    (["live", "--headless"], "--pole-pairs", "0"),
    (["calibrate", SURVEY, "-o", "x.toml"], "--pole-pairs", "0"),
    (["validate", SURVEY], "--pole-pairs", "-3"),
    (["sim"], "--pole-pairs", "0"),
    (["replay", SURVEY, "--headless"], "--speed", "-1"),
    (["replay", SURVEY, "--headless"], "--speed", "nan"),
    (["sim"], "--speed", "-1"),
    (["replay", SURVEY, "--headless"], "--safety-margin", "nan"),
    (["replay", SURVEY, "--headless"], "--safety-factor", "inf"),
    (["replay", SURVEY, "--headless"], "--reserve", "1.5"),
    (["replay", SURVEY, "--headless"], "--reserve", "-0.1"),
    (["replay", SURVEY, "--headless"], "--end", "0"),
    (["replay", SURVEY, "--headless"], "--start", "-5"),
    (["replay", SURVEY, "--headless"], "--sysid", "0"),
    (["replay", SURVEY, "--headless"], "--sysid", "256"),
    (["replay", SURVEY, "--headless"], "--dlc-power", "0"),
    (["replay", SURVEY, "--headless"], "--packs", "0"),
    (["live", "--headless"], "--duration", "0"),
    (["sim"], "--duration", "-1"),
    (["sim"], "--physics-dt", "0"),
    (["sim"], "--loss", "1.5"),
    (["sim"], "--seed", "-1"),
    (["sim"], "--packs", "0"),
    (["sim"], "--gust-period", "0"),
    (["sim"], "--rpm-noise", "nan"),
    (["demo", "--headless"], "--speed", "0"),
    (["demo", "--headless"], "--duration", "nan"),
    (["validate", SURVEY], "--fit-fraction", "1"),
    (["calibrate", SURVEY, "-o", "x.toml"], "--accel-window", "0"),
    (["replay", SURVEY, "--headless"], "--speed", "abc"),
    (["sim"], "--seed", "1.5"),
]


@pytest.mark.parametrize(
    ("base", "option", "value"), CASES, ids=[f"{b[0]} {o} {v}" for b, o, v in CASES]
)
def test_a_bad_number_is_refused_in_one_line_of_the_shared_shape(base, option, value):
    r = run_cli([*base, option, value])
    assert r.code == 2, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert SHAPE.match(lines[0]), lines[0]
    assert f"argument {option}:" in lines[0] and repr(value) in lines[0]


def test_every_numeric_option_of_every_command_is_validated():
    """No option parses with a bare int/float (which takes nan, inf and negatives)."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    bare = []
    for name, p in sub.choices.items():
        for action in p._actions:
            if action.type in (int, float):
                bare.append(f"{name} {action.option_strings}")
    assert not bare, f"options without the shared validation: {bare}"


def test_the_validators_accept_their_bounds_and_refuse_past_them():
    half_open = number(0, 1, hi_open=True)
    assert half_open("0") == 0.0 and half_open("0.999") == 0.999
    for bad in ("1", "-0.001", "nan", "inf", "-inf", "", "1e400"):
        with pytest.raises(Exception, match="must be a finite number >= 0 and < 1"):
            half_open(bad)
    whole = integer(1, 255)
    assert whole("1") == 1 and whole("255") == 255
    for bad in ("0", "256", "1.0", "x"):
        with pytest.raises(Exception, match="must be a whole number >= 1 and <= 255"):
            whole(bad)


def test_a_bad_choice_or_a_missing_argument_is_one_line_too():
    for argv in (
        ["replay"],
        ["replay", SURVEY, "--current-mode", "x"],
        ["nope"],
        ["sim", "--bogus"],
    ):
        r = run_cli(argv)
        assert r.code == 2 and len(r.stderr.splitlines()) == 1, (argv, r.stderr)
        assert r.stderr.startswith("uav-energy")
