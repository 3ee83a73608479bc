"""The field map on its own (no log): a good map's quantities carry their fields and the
scale to the builders' units; every mistake in one is one line naming the file, the
section and the key, with the docs section as the hint."""

from __future__ import annotations

import math

import pytest

from uav_energy.errors import InputError
from uav_energy.importers.field_map import DOCS, load_field_map, loads_field_map

SHOW_MAP = """
# which field of which topic holds what, and its unit
[battery]
topic = "show_battery"
voltage = { field = "volts", unit = "mV" }
current = { field = "amps", unit = "cA" }
consumed = { field = "used", unit = "As" }
remaining = { field = "pct", unit = "fraction" }
[rotors]
topic = "show_motors"
speed = { fields = ["e0", "e1", "e2", "e3"], unit = "erpm" }
pole_pairs = 7
[commands]
topic = "show_pwm"
instance = 1
output = { fields = ["m0", "m1"], unit = "fraction" }
[position]
topic = "show_pos"
frame = "enu"
x = { field = "e", unit = "cm" }
y = { field = "n", unit = "cm" }
z = { field = "u", unit = "cm" }
vx = { field = "ve", unit = "mm/s" }
"""


def test_a_map_scales_each_quantity_into_the_builders_units():
    fmap = loads_field_map(SHOW_MAP, source="show.toml")
    battery = fmap.sections["battery"].quantities
    assert battery["voltage"].si(15_800) == pytest.approx(15.8)  # mV -> V
    assert battery["current"].si(2_050) == pytest.approx(20.5)  # cA -> A
    assert battery["consumed"].si(3_600) == pytest.approx(1_000.0)  # As -> mAh
    assert battery["remaining"].si(0.42) == pytest.approx(42.0)  # fraction -> %
    rotors = fmap.sections["rotors"]
    assert rotors.pole_pairs == 7 and rotors.quantities["speed"].fields == ("e0", "e1", "e2", "e3")
    assert rotors.quantities["speed"].si(42_000) == pytest.approx(6_000.0)  # erpm / 7
    commands = fmap.sections["commands"]
    assert commands.topic_name == "show_pwm[1]"
    assert [commands.quantities["output"].si(f) for f in (0.0, 0.5, 1.0)] == [1000, 1500, 2000]
    position = fmap.sections["position"]
    assert position.frame == "enu" and position.quantities["x"].si(250) == pytest.approx(2.5)


def test_rad_s_become_rpm_and_degree_e7_degrees():
    fmap = loads_field_map(
        '[rotors]\ntopic = "m"\nspeed = { fields = ["w"], unit = "rad/s" }\n'
        '[position]\ntopic = "p"\nlatitude = { field = "la", unit = "degE7" }\n'
        'longitude = { field = "lo", unit = "rad" }\naltitude = { field = "a", unit = "mm" }\n'
    )
    assert fmap.sections["rotors"].quantities["speed"].si(2 * math.pi) == pytest.approx(60.0)
    pos = fmap.sections["position"].quantities
    assert pos["latitude"].si(473_565_835) == pytest.approx(47.3565835)
    assert pos["longitude"].si(math.pi) == pytest.approx(180.0)
    assert pos["altitude"].si(419_890) == pytest.approx(419.89)


BAD_MAPS = [
    ("[battery\ntopic = 'x'", "line 1: not valid TOML: "),
    ('[batery]\ntopic = "b"', "[batery]: not a section of a field map; the sections are battery"),
    (
        '[battery]\ntopic = "b"\nvolt = { field = "v", unit = "V" }',
        "[battery] volt: not a quantity or setting of [battery]",
    ),
    (
        '[battery]\ntopic = "b"\nvoltage = { field = "v", unit = "kV" }',
        "[battery] voltage: unit must be one of V, mV, cV, got 'kV'",
    ),
    (
        '[battery]\ntopic = "b"\nvoltage = { field = "v" }',
        "[battery] voltage: unit must be one of V, mV, cV, got no unit",
    ),
    (
        '[battery]\nvoltage = { field = "v", unit = "V" }',
        "[battery] topic: must name the log topic",
    ),
    (
        '[battery]\ntopic = "b"\nconsumed = { field = "q", unit = "mAh" }',
        "[battery]: needs voltage or current",
    ),
    (
        '[rotors]\ntopic = "m"\nspeed = { field = "r0", unit = "rpm" }',
        "[rotors] speed field: not a key here: speed takes fields",
    ),
    (
        '[rotors]\ntopic = "m"\nspeed = { fields = ["r0"], unit = "erpm" }',
        "[rotors] speed: unit erpm needs pole_pairs",
    ),
    (
        '[rotors]\ntopic = "m"\npole_pairs = 7\nspeed = { fields = ["r0"], unit = "rpm" }',
        "[rotors] pole_pairs: only for speed in erpm",
    ),
    (
        '[rotors]\ntopic = "m"\nspeed = { fields = [], unit = "rpm" }',
        "[rotors] speed: fields must be a list of 1 to 8 field names",
    ),
    (
        '[commands]\ntopic = "c"\noutput = { fields = ["p0"], unit = "%" }',
        "[commands] output: unit must be one of us, fraction",
    ),
    (
        '[position]\ntopic = "p"\nlatitude = { field = "la", unit = "deg" }',
        "[position]: latitude, longitude, altitude go together: missing longitude, altitude",
    ),
    (
        '[position]\ntopic = "p"\nframe = "nwu"\nx = { field = "x", unit = "m" }\n'
        'y = { field = "y", unit = "m" }\nz = { field = "z", unit = "m" }',
        "[position] frame: must be one of 'ned', 'enu', got 'nwu'",
    ),
    ('[battery]\ntopic = "b"\ninstance = -1', "[battery] instance: must be a whole number"),
    ("battery = 3", "battery: must be a section"),
    ("", "the field map maps nothing"),
]


@pytest.mark.parametrize(("text", "expected"), BAD_MAPS)
def test_each_mistake_in_a_map_is_one_line_naming_the_file_and_the_key(text, expected):
    with pytest.raises(InputError) as err:
        loads_field_map(text, source="show.toml")
    message = str(err.value)
    assert message.startswith("show.toml: ") and expected in message, message
    assert "\n" not in message and DOCS in (err.value.hint or "")


def test_a_map_file_that_is_not_there_or_not_text_is_one_line(tmp_path):
    with pytest.raises(InputError, match="cannot read the field map: No such file"):
        load_field_map(tmp_path / "none.toml")
    (tmp_path / "binary.toml").write_bytes(b"[battery]\n\xff\xfe")
    with pytest.raises(InputError, match=r"byte 10: the field map is not UTF-8 text"):
        load_field_map(tmp_path / "binary.toml")
