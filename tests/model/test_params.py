"""Parameters: the Table I preset, TOML profiles, errors that name the key and the file."""

import math

import pytest

from uav_energy.errors import ParameterError
from uav_energy.model.params import PHANTOM2_E300, BatteryParams
from uav_energy.profile_file import dumps_profile, load_profile


def test_table_one_units_are_converted_once():
    p = PHANTOM2_E300
    assert p.motor.back_emf_constant_v_s_rad == pytest.approx(60 / (2 * math.pi * 920), rel=1e-4)
    assert p.battery.rate_constant_per_s == pytest.approx(7.5e-7)
    assert p.battery.capacity_as == 36000.0
    assert p.airframe.max_rotor_speed_rad_s == pytest.approx(10000 * 2 * math.pi / 60, rel=1e-6)


def test_profile_overrides_any_value_and_keeps_the_rest(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(
        'name = "mine"\n[airframe]\nmass_kg = 2.0\n[motor]\nkv_rpm_per_v = 800\n'
        "[battery]\ncapacity_mah = 5000\n"
    )
    p = load_profile(f)
    assert p.name == "mine" and p.airframe.mass_kg == 2.0
    assert p.motor.torque_constant_n_m_a == pytest.approx(60 / (2 * math.pi * 800))
    assert p.battery.capacity_as == pytest.approx(18000.0)
    assert p.airframe.arm_length_m == PHANTOM2_E300.airframe.arm_length_m


def test_profile_round_trips_exactly(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(dumps_profile(PHANTOM2_E300))
    assert load_profile(f) == PHANTOM2_E300


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[airframe]\nmass_kg = -1.3\n", "airframe.mass_kg"),
        ("[battery]\nsplitting_factor = 1.2\n", "battery.splitting_factor"),
        ("[battery]\nsplitting_factor = 0\n", "battery.splitting_factor"),
        ("[battery]\ncapacity_as = 0\n", "battery.capacity_as"),
        ("[motor]\nwinding = 3\n", "motor.winding"),
        ("[engine]\nx = 1\n", "engine"),
        ('[airframe]\nmass_kg = "heavy"\n', "airframe.mass_kg"),
        ("[airframe]\nmass_kg = nan\n", "airframe.mass_kg"),
    ],
)
def test_bad_profile_names_the_key_and_the_file(tmp_path, text, key):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError) as err:
        load_profile(f)
    assert err.value.key == key
    assert f"'{key}'" in str(err.value) and "bad.toml" in str(err.value)


def test_unreadable_and_malformed_profiles_are_clear(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_profile(tmp_path / "missing.toml")
    f = tmp_path / "broken.toml"
    f.write_text("[airframe\nmass_kg = 1\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_profile(f)


def test_dataclass_validation_applies_outside_profiles_too():
    with pytest.raises(ParameterError, match="splitting_factor"):
        BatteryParams(splitting_factor=1.0)
