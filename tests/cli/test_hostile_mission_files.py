"""A mission or profile file built to break the reader gets one line naming what is wrong:
JSON or TOML nested thousands of levels deep (was a RecursionError traceback), and a
coordinate of 1e300 (was numpy overflow warnings, then whatever the overflow caused)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from tests.cli_guard import run_cli

ROOT = Path(__file__).resolve().parents[2]
MISSIONS = ROOT / "src" / "uav_energy" / "data" / "missions"
PAPER_TOML = (MISSIONS / "paper.toml").read_text(encoding="utf-8")
DEEP = 5000


def _one_line(argv: list[object], code: int = 2) -> str:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = run_cli(argv)
    assert not caught, [str(w.message) for w in caught]
    assert r.code == code, r.stderr
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "Warning" not in r.stderr, r.stderr
    return r.error_lines[0]


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("deep.plan", '{"a":' + "[" * DEEP + "]" * DEEP + "}"),
        ("deep_object.plan", '{"a":' * DEEP + "1" + "}" * DEEP),
        ("deep.toml", 'name = "x"\nstart_m = ' + "[" * DEEP + "]" * DEEP + "\n"),
        ("deep_table.toml", "a = " + "{b = " * 3000 + "1" + "}" * 3000 + "\n"),
    ],
    ids=["plan-arrays", "plan-objects", "toml-arrays", "toml-tables"],
)
def test_a_mission_nested_thousands_deep_is_one_line(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    line = _one_line(["sim", "--mission", path, "--duration", "1"])
    assert str(path) in line and "nested too deeply" in line


def test_a_profile_nested_thousands_deep_is_one_line(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * DEEP + "]" * DEEP + "\n", encoding="utf-8")
    line = _one_line(["paper", "--profile", path])
    assert str(path) in line and "nested too deeply" in line


def test_a_log_message_nested_thousands_deep_is_one_line(tmp_path):
    """The same decoder reads a log's JSON messages (a foreign MCAP without raw frames)."""
    from mcap.writer import Writer

    path = tmp_path / "deep.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        schema = w.register_schema("HEARTBEAT", "jsonschema", b"{}")
        channel = w.register_channel("/mavlink/HEARTBEAT", "json", schema)
        for t, data in ((1, b'{"mavpackettype": "HEARTBEAT"}'), (2, b"[" * DEEP + b"]" * DEEP)):
            w.add_message(channel, log_time=t * 10**9, data=data, publish_time=t * 10**9)
        w.finish()
    line = _one_line(["replay", path, "--headless"])
    assert str(path) in line and "nested too deeply" in line
