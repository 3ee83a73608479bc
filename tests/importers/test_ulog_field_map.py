"""A ULog of a drone-show app's own topics (written by tests/importers/ulog_synth.py): without
a field map `import` and `replay` refuse it in one line naming what it holds; with one, its
topics become the messages PX4's would, and the replay predicts from them (the load rung
says which). A map that does not fit the log is one line, and the map is never written."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from tests.importers import ULOG_NAME, read_back, real_log
from tests.importers.dataflash_synth import PARM_FMT, fmt_record, parm, record
from tests.importers.ulog_synth import SHOW_BATTERY, Topic, ULogWriter, drone_show_log
from uav_energy.importers import import_log
from uav_energy.importers.ulog_mapped import REFUSAL_HINT

SHOW_TOPICS = "5 topics: show_battery, show_motors, show_pos, show_pwm, show_status"
BATTERY = """
[battery]
topic = "show_battery"
voltage = { field = "volts", unit = "V" }
current = { field = "amps", unit = "A" }
consumed = { field = "used", unit = "mAh" }
remaining = { field = "pct", unit = "%" }
"""
ROTORS = """
[rotors]
topic = "show_motors"
speed = { fields = ["rpm0", "rpm1", "rpm2", "rpm3"], unit = "rpm" }
"""
COMMANDS = """
[commands]
topic = "show_pwm"
output = { fields = ["pwm0", "pwm1", "pwm2", "pwm3"], unit = "us" }
"""
POSITION = """
[position]
topic = "show_pos"
latitude = { field = "lat", unit = "deg" }
longitude = { field = "lon", unit = "deg" }
altitude = { field = "alt", unit = "m" }
"""


@pytest.fixture
def show(tmp_path: Path) -> Path:
    path = tmp_path / "show.ulg"
    path.write_bytes(drone_show_log())
    return path


def _map(tmp_path: Path, *sections: str, name: str = "show.toml") -> Path:
    path = tmp_path / name
    path.write_text("# the show app's topics\n" + "".join(sections))
    return path


def _one_error_line(r) -> str:
    assert r.code == 2, (r.stdout, r.stderr)
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    return r.error_lines[0]


def _args(command: str, log: Path, out: Path) -> list[str]:
    return [command, str(log), *(["-o", str(out)] if command == "import" else ["--headless"])]


# --- without a map: refused, saying what the log holds -------------------------------------


@pytest.mark.parametrize("command", ["import", "replay"])
def test_a_ulog_of_custom_topics_is_refused_in_one_line_naming_them(show, tmp_path, command):
    out = tmp_path / "show.mcap"
    line = _one_error_line(run_cli(_args(command, show, out)))
    assert f"{show}: ulog: none of the topics the importer converts for the monitor" in line
    assert f"it holds {SHOW_TOPICS}" in line
    assert line.endswith(f"(hint: {REFUSAL_HINT})") and "--field-map FILE.toml" in line
    assert not out.exists()


def test_a_log_of_many_topics_names_the_first_ten_and_counts_the_rest(tmp_path):
    w = ULogWriter()
    for k in range(13):
        w.topic(Topic(f"app_topic_{k:02d}", [("float", "value")]))
        w.data(f"app_topic_{k:02d}", 2_000_000 + k, 1.0)
    (tmp_path / "app.ulg").write_bytes(w.to_bytes())
    line = _one_error_line(run_cli(_args("import", tmp_path / "app.ulg", tmp_path / "o.mcap")))
    listed = ", ".join(f"app_topic_{k:02d}" for k in range(10))
    assert f"it holds 13 topics: {listed} and 3 more" in line


# --- with a map: the messages PX4's topics would have made ---------------------------------


def test_mapped_topics_become_the_builtin_messages_at_their_own_times(show, tmp_path):
    fmap = _map(tmp_path, BATTERY, ROTORS, COMMANDS, POSITION)
    report = import_log(show, tmp_path / "show.mcap", field_map=fmap)
    n = 601  # 60 s at 10 Hz, both ends
    for kind in ("BATTERY_STATUS", "SYS_STATUS", "ESC_STATUS", "SERVO_OUTPUT_RAW"):
        assert report.written[kind] == n, kind
    assert report.written["GLOBAL_POSITION_INT"] == n
    log = read_back(tmp_path / "show.mcap")
    first, last = log.messages("BATTERY_STATUS")[0], log.messages("BATTERY_STATUS")[-1]
    assert first["voltages"][0] == 16_000 and last["voltages"][0] == 15_000  # mV
    assert first["current_battery"] == 2_000  # cA
    assert last["current_consumed"] == round(20.0 * 60 / 3.6)  # mAh: 333
    assert first["battery_remaining"] == 90 and last["battery_remaining"] == 84
    esc = log.messages("ESC_STATUS")[0]
    assert esc["index"] == 0 and esc["rpm"] == [6000] * 4
    assert esc["time_usec"] == 1_000_100  # the topic's own timestamp (us since boot)
    servo = log.messages("SERVO_OUTPUT_RAW")[0]
    assert servo["port"] == 0 and [servo[f"servo{k}_raw"] for k in range(1, 6)] == [1500] * 4 + [0]
    pos = log.messages("GLOBAL_POSITION_INT")
    assert pos[0]["lat"] == 470_000_000 and pos[0]["lon"] == 80_000_000
    assert pos[0]["relative_alt"] == 0 and pos[-1]["relative_alt"] == 6_000  # mm above the first
    assert log.metadata["import_field_map"] == str(fmap.resolve())
    assert any(note.startswith(f"read through the field map {fmap}") for note in report.notes)
    skipped = {s.source: s.reason for s in report.skipped}
    assert skipped["show_status"] == "no MAVLink mapping in the importer"
    assert report.read["show_battery"] == n and report.read["parameters"] == 1


def test_replay_with_mapped_rotor_speeds_charges_the_model_from_esc_rpm(show, tmp_path):
    fmap = _map(tmp_path, BATTERY, ROTORS)
    r = run_cli(["replay", str(show), "--field-map", str(fmap), "--headless", "--json"])
    assert r.code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["imported_from"] == "ulog" and s["load_source"] == "esc rpm"
    assert s["predictions"] > 500 and s["log_duration_s"] == pytest.approx(60.0, abs=0.1)
    assert s["consumed_model_as"] is not None and s["consumed_model_as"] > 0
    assert s["consumed_measured_as"] == pytest.approx(20.0 * 60, rel=0.01)  # 20 A for 60 s


def test_replay_with_only_the_battery_mapped_runs_on_the_current(show, tmp_path):
    fmap = _map(tmp_path, BATTERY)
    r = run_cli(["replay", str(show), "--field-map", str(fmap), "--headless"])
    assert r.code == 0, r.stderr
    rows = dict(re.split(r"\s{2,}", ln.strip(), maxsplit=1) for ln in r.stdout.splitlines())
    assert rows["load from"].startswith("current only: ")
    assert float(rows["charge used (model)"].split()[0]) == pytest.approx(20.0 * 60, rel=0.02)


def test_erpm_rad_s_and_fraction_commands_are_converted_as_the_map_says(tmp_path):
    w = ULogWriter()
    w.topic(Topic("esc", [("int32_t", "erpm0"), ("int32_t", "erpm1"), ("float", "w")]))
    w.topic(Topic("mix", [("float", "m0"), ("float", "m1")]))
    w.data("esc", 2_000_000, 42_000, 35_000, 600.0)
    w.data("mix", 2_000_010, 0.25, 1.0)
    (tmp_path / "a.ulg").write_bytes(w.to_bytes())
    erpm = _map(
        tmp_path,
        '[rotors]\ntopic = "esc"\npole_pairs = 7\n'
        'speed = { fields = ["erpm0", "erpm1"], unit = "erpm" }\n'
        '[commands]\ntopic = "mix"\noutput = { fields = ["m0", "m1"], unit = "fraction" }\n',
    )
    import_log(tmp_path / "a.ulg", tmp_path / "a.mcap", field_map=erpm)
    log = read_back(tmp_path / "a.mcap")
    assert log.messages("ESC_STATUS")[0]["rpm"] == [6000, 5000, 0, 0]
    servo = log.messages("SERVO_OUTPUT_RAW")[0]
    assert (servo["servo1_raw"], servo["servo2_raw"], servo["servo3_raw"]) == (1250, 2000, 0)
    rad_s = _map(tmp_path, '[rotors]\ntopic = "esc"\nspeed = { fields = ["w"], unit = "rad/s" }\n')
    import_log(tmp_path / "a.ulg", tmp_path / "b.mcap", field_map=rad_s)
    assert read_back(tmp_path / "b.mcap").messages("ESC_STATUS")[0]["rpm"][0] == 5730  # 600 rad/s


def test_a_local_position_in_enu_is_sent_north_east_down(tmp_path):
    w = ULogWriter()
    w.topic(Topic("pose", [("float", "east"), ("float", "north"), ("float", "up")]))
    w.data("pose", 2_000_000, 3.0, 4.0, 10.0)
    (tmp_path / "p.ulg").write_bytes(w.to_bytes())
    fmap = _map(
        tmp_path,
        '[position]\ntopic = "pose"\nframe = "enu"\nx = { field = "east", unit = "m" }\n'
        'y = { field = "north", unit = "m" }\nz = { field = "up", unit = "m" }\n',
    )
    import_log(tmp_path / "p.ulg", tmp_path / "p.mcap", field_map=fmap)
    m = read_back(tmp_path / "p.mcap").messages("LOCAL_POSITION_NED")[0]
    assert (m["x"], m["y"], m["z"]) == (4.0, 3.0, -10.0) and m["time_boot_ms"] == 2000


def test_a_mapped_battery_takes_the_place_of_px4s_battery_status(show, tmp_path):
    w = ULogWriter()
    w.topic(Topic("battery_status", [("float", "voltage_v"), ("float", "current_a")]))
    w.topic(SHOW_BATTERY)
    for k in range(5):
        w.data("battery_status", 2_000_000 + k * 100_000, 0.0, -1.0)  # a dead sensor
        w.data("show_battery", 2_000_050 + k * 100_000, 16.0, 20.0, 0.0, 90.0, b"A")
    (tmp_path / "both.ulg").write_bytes(w.to_bytes())
    report = import_log(
        tmp_path / "both.ulg", tmp_path / "o.mcap", field_map=_map(tmp_path, BATTERY)
    )
    assert report.written["BATTERY_STATUS"] == 5
    assert {
        m["voltages"][0] for m in read_back(tmp_path / "o.mcap").messages("BATTERY_STATUS")
    } == {16_000}
    skipped = {s.source: (s.count, s.reason) for s in report.skipped}
    assert skipped["battery_status"] == (5, "replaced by the field map's [battery]")


# --- a map that does not fit the log, and the map as an input ------------------------------


@pytest.mark.parametrize(
    ("section", "expected"),
    [
        (
            BATTERY.replace('"show_battery"', '"show_batt"'),
            f"[battery] topic 'show_batt' is not in {{log}}; it holds {SHOW_TOPICS}",
        ),
        (
            ROTORS.replace('"rpm3"', '"rpm4"'),
            "[rotors] speed: field 'rpm4' is not in topic show_motors; its fields are "
            "rpm0 (int32_t), rpm1 (int32_t), rpm2 (int32_t), rpm3 (int32_t)",
        ),
        (
            BATTERY.replace('"volts"', '"tag"'),
            "[battery] voltage: field 'tag' of topic show_battery is char, not a number",
        ),
    ],
)
@pytest.mark.parametrize("command", ["import", "replay"])
def test_a_map_that_does_not_fit_the_log_is_one_line_and_no_output(
    show, tmp_path, command, section, expected
):
    fmap = _map(tmp_path, section)
    before = fmap.read_bytes()
    out = tmp_path / "show.mcap"
    line = _one_error_line(run_cli([*_args(command, show, out), "--field-map", str(fmap)]))
    assert f"uav-energy: error: {fmap}: {expected.format(log=show)}" in line, line
    assert 'docs/importers.md, "Field maps"' in line
    assert not out.exists() and fmap.read_bytes() == before


@pytest.mark.parametrize("command", ["import", "replay"])
def test_a_bad_map_is_refused_before_the_log_is_read(tmp_path, command):
    fmap = _map(tmp_path, BATTERY.replace('unit = "V"', 'unit = "kV"'))
    out = tmp_path / "o.mcap"
    missing_log = tmp_path / "show.ulg"
    missing_log.write_bytes(b"ULog\x01\x12\x35\x01")  # a cut header: never read
    line = _one_error_line(run_cli([*_args(command, missing_log, out), "--field-map", str(fmap)]))
    assert f"{fmap}: [battery] voltage: unit must be one of V, mV, cV, got 'kV'" in line


@pytest.mark.parametrize(
    "argv",
    [
        ["import", "{log}", "-o", "{map}"],
        ["replay", "{log}", "--headless", "--export", "{map}"],
        ["replay", "{log}", "--headless", "--profile-out", "{map}"],
    ],
)
def test_no_output_is_ever_written_over_the_map(show, tmp_path, argv):
    fmap = _map(tmp_path, BATTERY, ROTORS)
    before = fmap.read_bytes()
    args = [a.format(log=show, map=fmap) for a in argv] + ["--field-map", str(fmap)]
    line = _one_error_line(run_cli(args))
    assert f"{fmap}: is the input {fmap} (the same file)" in line
    assert fmap.read_bytes() == before


def test_a_map_with_an_mcap_or_a_dataflash_log_is_one_line(show, tmp_path):
    fmap = _map(tmp_path, BATTERY)
    import_log(show, tmp_path / "show.mcap", field_map=fmap)
    line = _one_error_line(
        run_cli(["replay", str(tmp_path / "show.mcap"), "--headless", "--field-map", str(fmap)])
    )
    assert "an MCAP log is read as it is" in line
    bat = fmt_record(0x83, "BAT", "Qfff", "TimeUS,Volt,Curr,CurrTot")
    (tmp_path / "bat.bin").write_bytes(bat + record(0x83, "Qfff", 1_000_000, 15.5, 41.0, 20.0))
    line = _one_error_line(
        run_cli(
            [*_args("import", tmp_path / "bat.bin", tmp_path / "o.mcap"), "--field-map", str(fmap)]
        )
    )
    assert "a field map reads a ULog's topics; this is a dataflash log" in line


def test_a_dataflash_log_of_none_of_arducopters_messages_is_refused_naming_them(tmp_path):
    data = PARM_FMT + parm(1_000_000, "SHOW_ID", 7.0)
    data += fmt_record(0x90, "SHOW", "Qff", "TimeUS,Volts,Amps")
    data += record(0x90, "Qff", 1_000_100, 16.0, 20.0)
    (tmp_path / "show.bin").write_bytes(data)
    out = tmp_path / "o.mcap"
    line = _one_error_line(run_cli(_args("import", tmp_path / "show.bin", out)))
    assert "dataflash: none of the messages the importer converts for the monitor" in line
    assert "it holds 2 message types: PARM, SHOW" in line and "--field-map" in line
    assert not out.exists()


@pytest.mark.parametrize("command", ["calibrate", "validate"])
def test_calibrate_and_validate_read_the_log_through_the_map_too(show, tmp_path, command):
    outputs = ["-o", str(tmp_path / "p.toml")] if command == "calibrate" else []
    argv = [command, str(show), *outputs, "--plot", str(tmp_path / "f.png")]
    assert f"it holds {SHOW_TOPICS}" in _one_error_line(run_cli(argv))
    fmap = _map(tmp_path, BATTERY, ROTORS)
    line = _one_error_line(run_cli([*argv, "--field-map", str(fmap)]))
    # the mapped rotor speeds got there: the show log's hover is too steady to fit
    assert "the rotor speed is constant (628.3 rad/s" in line


def test_on_the_real_px4_log_a_map_of_its_own_fields_gives_the_builtin_values(tmp_path):
    """A map naming PX4's own fields (array elements as pyulog names them) reproduces the
    built-in conversion of the real v1.9 log: the same battery and rotor values, per row."""
    src = real_log(ULOG_NAME)
    fmap = _map(
        tmp_path,
        '[battery]\ntopic = "battery_status"\nvoltage = { field = "voltage_v", unit = "V" }\n'
        'current = { field = "current_a", unit = "A" }\n'
        'consumed = { field = "discharged_mah", unit = "mAh" }\n'
        '[rotors]\ntopic = "esc_status"\nspeed = { fields = '
        '["esc[0].esc_rpm", "esc[1].esc_rpm", "esc[2].esc_rpm", "esc[3].esc_rpm"], unit = "rpm" }\n',
    )
    builtin = read_back(_imported(src, tmp_path / "builtin.mcap"))
    report = import_log(src, tmp_path / "mapped.mcap", field_map=fmap)
    mapped = read_back(tmp_path / "mapped.mcap")
    assert report.written["BATTERY_STATUS"] == 73 and report.written["ESC_STATUS"] == 127
    for kind, keys in (
        ("BATTERY_STATUS", ("voltages", "current_battery", "current_consumed")),
        ("ESC_STATUS", ("rpm", "time_usec")),
    ):
        ours = [tuple(str(m[k]) for k in keys) for m in mapped.messages(kind)]
        assert ours == [tuple(str(m[k]) for k in keys) for m in builtin.messages(kind)], kind
    assert mapped.times_ns("ESC_STATUS") == builtin.times_ns("ESC_STATUS")
    skipped = {s.source for s in report.skipped}
    assert "esc_status" not in skipped and report.read["esc_status"] == 127  # read by the map
    assert "ESC_INFO" not in report.written  # the built-in's extra message: not from a map


def _imported(src: Path, out: Path) -> Path:
    import_log(src, out)
    return out
