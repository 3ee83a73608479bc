"""A perturbed vehicle: seeded draws within +-F of the profile, the rest kept, and a profile
that reloads to exactly the vehicle drawn."""

from __future__ import annotations

import json

import pytest

from tests.cli_guard import run_cli
from uav_energy.errors import ParameterError
from uav_energy.model.params import PHANTOM2_E300, to_profile_dict, with_overrides
from uav_energy.profile_file import dumps_profile, loads_profile
from uav_energy.sim.perturb import DRAWN, SPLITTING_FACTOR_RANGE, perturbed_vehicle

V = PHANTOM2_E300


def _value(v, group, name):
    return getattr(getattr(v, group), name)


@pytest.mark.parametrize("fraction", [0.01, 0.15, 0.5])
@pytest.mark.parametrize("seed", [0, 1, 2**32 - 1])
def test_the_draw_is_seeded_and_every_drawn_field_lies_within_the_fraction(fraction, seed):
    a = perturbed_vehicle(V, fraction, seed)
    assert a == perturbed_vehicle(V, fraction, seed)
    assert a != perturbed_vehicle(V, fraction, seed + 1 if seed < 2**32 - 1 else 0)
    for group, name in DRAWN:
        base, drawn = _value(V, group, name), _value(a, group, name)
        assert abs(drawn - base) <= fraction * base * (1 + 1e-12), (group, name)
        assert drawn != base, (group, name)  # drawn, not copied
    lo, hi = SPLITTING_FACTOR_RANGE
    assert lo <= a.battery.splitting_factor <= hi


def test_the_splitting_factor_is_clipped_into_its_range():
    omegas = {perturbed_vehicle(V, 0.5, s).battery.splitting_factor for s in range(40)}
    assert max(omegas) == SPLITTING_FACTOR_RANGE[1]  # 0.8 x 1.5 = 1.2 would not be a KiBaM


def test_fraction_zero_is_the_identity():
    assert perturbed_vehicle(V, 0.0, 7) is V


def test_what_is_not_drawn_is_the_bases():
    a = perturbed_vehicle(V, 0.5, 3)
    drawn = set(DRAWN)
    for group, values in to_profile_dict(V).items():
        if not isinstance(values, dict):
            continue
        for name, base in values.items():
            if (group, name) not in drawn:
                assert _value(a, group, name) == base, (group, name)
    assert a.pack_count == V.pack_count
    assert a.motor.torque_constant_n_m_a == V.motor.torque_constant_n_m_a
    assert a.airframe.lift_coefficient_n_s2_rad2 == V.airframe.lift_coefficient_n_s2_rad2


def test_the_drawn_profile_round_trips_through_the_profile_loader():
    a = perturbed_vehicle(V, 0.15, 1)
    assert loads_profile(dumps_profile(a), source="drawn.toml") == a
    # as recorded in /truth/summary: the mapping through JSON, loaded over any base
    recorded = json.loads(json.dumps(to_profile_dict(a)))
    assert with_overrides(V, recorded) == a
    assert loads_profile(dumps_profile(with_overrides(V, recorded)), source="x") == a


@pytest.mark.parametrize("fraction", [-0.1, 0.6, float("nan")])
def test_a_fraction_outside_zero_to_a_half_is_refused(fraction):
    with pytest.raises(ParameterError, match="perturb"):
        perturbed_vehicle(V, fraction, 0)


def test_a_run_with_perturb_0_6_fails_in_one_line():
    r = run_cli(["sim", "--perturb", "0.6", "--duration", "1", "--speed", "0"])
    assert r.code == 2
    assert r.stderr.splitlines() == [
        "uav-energy: error: argument --perturb: must be a finite number >= 0 and <= 0.5, "
        "got '0.6' (hint: see uav-energy sim --help)"
    ]


def test_the_drawn_profile_is_recorded_in_the_truth_summary_and_the_json_summary(tmp_path):
    import jsonschema

    from uav_energy.logfile.reader import LogReader
    from uav_energy.sim.truth_topic import TRUTH_SUMMARY_SCHEMA

    rec = tmp_path / "p.mcap"
    argv = ["sim", "--mission", "paper", "--speed", "0", "--duration", "2", "--packs", "1"]
    argv += ["--perturb", "0.2", "--seed", "5", "--record", str(rec), "--json", "--quiet"]
    r = run_cli([*argv, "--connect", "udpout:127.0.0.1:9"])
    assert r.code == 0, r.stderr
    flown = with_overrides(perturbed_vehicle(V, 0.2, 5), {"pack_count": 1})
    printed = json.loads(r.stdout)
    with LogReader(rec) as log:
        [(_, _, truth)] = list(log.json_messages("/truth/summary"))
    jsonschema.validate(truth, TRUTH_SUMMARY_SCHEMA)
    for summary in (printed, truth):
        assert summary["perturb_fraction"] == 0.2 and summary["seed"] == 5
        assert summary["vehicle_profile"] == to_profile_dict(flown)
        assert with_overrides(V, summary["vehicle_profile"]) == flown
