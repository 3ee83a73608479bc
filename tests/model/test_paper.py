"""`uav-energy paper`: the JSON keys, the claims the corrected model does and does not confirm,
the figures, and the purity of the model package."""

import json
import subprocess
import sys

import pytest

from tests.cli_guard import main
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.paper.claims import check_claims
from uav_energy.paper.experiment import Experiment, run_experiment
from uav_energy.paper.sweeps import fig3_wind, wind_bounds_n


def test_paper_json_has_every_required_key(capsys):
    assert main(["paper", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in [
        "hover_rotor_speed_rad_s",
        "coefficients",
        "switching_times_s",
        "stage_energies_j",
        "travel_energy_j",
        "hover_energy_j",
        "comm_energy_j",
        "harvested_energy_j",
        "gamma",
    ]:
        assert key in out
    assert sorted(out["coefficients"]) == sorted(f"c{k}" for k in range(1, 10))
    assert list(out["switching_times_s"]) == [f"tau_{j}" for j in range(1, 15)]
    assert len(out["stage_energies_j"]) == 5
    for size in ("10800", "36000"):
        assert {"with_wpt", "total_without_wpt"} <= set(out["gamma"][size])
    assert out["variant"] == "corrected" and out["other_variant"]["variant"] == "as_printed"


def test_paper_text_shows_both_variants_side_by_side(capsys):
    assert main(["paper", "--variant", "as_printed"]) == 0
    text = capsys.readouterr().out
    header = next(line for line in text.splitlines() if line.startswith("quantity"))
    assert header.split()[1:3] == ["as_printed", "corrected"]
    assert "tau_14" in text and "E_harv" in text


def test_unknown_variant_is_a_one_line_error(capsys):
    assert main(["paper", "--variant", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "variant" in err[0]


def test_figures_are_written_as_png(tmp_path):
    assert main(["paper", "--figures", str(tmp_path)]) == 0
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) == 5
    for p in tmp_path.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000


def test_which_claims_the_corrected_model_confirms():
    verdicts = {(c.figure, c.text): c.confirmed for c in check_claims()}
    refuted = {k for k, ok in verdicts.items() if not ok}
    # Stated in the README: these two do not hold; every other claim does.
    assert refuted == {
        ("3", "along z, the upper wind bound is 35.06 N"),
        ("4", "a larger P_s improves the efficiency zeta"),
    }


def test_wind_bounds_of_fig3_come_from_the_maximum_thrust():
    af = PHANTOM2_E300.airframe
    lo, hi = wind_bounds_n(PHANTOM2_E300, "z")
    assert (lo, hi) == pytest.approx((af.weight_n - af.max_thrust_n, af.weight_n + af.max_thrust_n))
    lo_x, hi_x = wind_bounds_n(PHANTOM2_E300, "x")
    assert hi_x == pytest.approx((af.max_thrust_n**2 - af.weight_n**2) ** 0.5)
    sweep = fig3_wind()
    assert sweep["x"].x[0] == pytest.approx(lo_x) and sweep["z"].x[-1] == pytest.approx(hi)


def test_wpt_gain_at_10800_as_is_two_percent_rounded():
    g = run_experiment(experiment=Experiment(battery_sizes_as=(10800.0,))).gamma["10800"]
    assert g["wpt_gain"] == pytest.approx(200.0 / 10800.0, rel=1e-9)
    assert round(100 * g["wpt_gain"]) == 2


def test_importing_the_model_loads_no_io_library():
    code = (
        "import sys, uav_energy.model, uav_energy.paper.experiment, uav_energy.paper.claims;"
        "bad = [m for m in ('pymavlink', 'textual', 'mcap', 'matplotlib') if m in sys.modules];"
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
