"""The seed 001 and seed 004 experiments, run once each (full runs, ~60 s together), and the claims
their reports make checked on the real numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments import MODULES, run_experiment


@pytest.fixture(scope="module")
def impedance(tmp_path_factory):
    out = tmp_path_factory.mktemp("impedance_finger")
    return run_experiment("impedance-finger", out, progress=lambda m: None), out


@pytest.fixture(scope="module")
def force(tmp_path_factory):
    out = tmp_path_factory.mktemp("max_torque_force")
    return run_experiment("max-torque-force", out, progress=lambda m: None), out


def test_registered():
    assert MODULES["impedance-finger"] == "impedance_finger" and MODULES["max-torque-force"] == "max_torque_force"


def test_impedance_report_keys(impedance):
    r, out = impedance
    j = json.loads((out / "impedance-finger.json").read_text())
    for m in ("without_friction_comp", "with_friction_comp"):
        assert {"max_err_deg", "rms_err_deg"} <= set(j["tracking"][m])
    assert {"b_true", "b_est", "c_true", "c_est", "converge_s"} <= set(j["ekf"])
    assert {"K_x_Npm", "slope_motor_side_Npm", "slope_tip_Npm", "series_pred_Npm", "release_ss_err_m"} <= set(
        j["cartesian"]
    )
    assert isinstance(j["gravity"]["mass_true_kg"], list) and isinstance(j["gravity"]["mass_est_kg"], list)
    assert j["notes"] and all((out / f).exists() for f in j["figures"])


def test_friction_compensation_at_least_halves_tracking_error(impedance):
    t = impedance[0]["tracking"]
    assert t["without_friction_comp"]["max_err_deg"] >= 2.0 * t["with_friction_comp"]["max_err_deg"]


def test_ekf_converges_to_true_friction(impedance):
    e = impedance[0]["ekf"]
    for est, true in ((e["b_est"], e["b_true"]), (e["c_est"], e["c_true"])):
        assert np.all(np.abs(np.array(est) - true) <= 0.10 * np.array(true)), (est, true)
    assert np.isfinite(e["converge_s"])


def test_cartesian_stiffness_motor_side_and_series(impedance):
    c = impedance[0]["cartesian"]
    assert abs(c["slope_motor_side_Npm"] - c["K_x_Npm"]) <= 0.07 * c["K_x_Npm"]
    assert abs(c["slope_tip_Npm"] - c["series_pred_Npm"]) <= 0.06 * c["series_pred_Npm"]
    assert c["series_pred_Npm"] < 0.9 * c["K_x_Npm"]  # the series spring is visible at the tip
    assert c["release_ss_err_m"] < 1e-3


def test_gravity_masses_identified(impedance):
    g = impedance[0]["gravity"]
    assert g["poses"] >= 8 and len(g["mass_est_kg"]) >= 2
    assert np.allclose(g["mass_est_kg"], g["mass_true_kg"], rtol=0.05)


def test_force_report_keys(force):
    r, out = force
    j = json.loads((out / "max-torque-force.json").read_text())
    for m in ("MAX_TORQUE", "POSITION"):
        for obj in ("rigid", "soft_400", "stiff_27k"):
            assert {"ss_err_N", "overshoot_N", "rise_s", "max_drop_N", "sine_rms_N"} <= set(j["methods"][m][obj])
    assert all({"alpha", "friction", "converged", "overshoot"} <= set(row) for row in j["alpha_study"])
    assert {"angle_deg", "max_force_err_N"} <= set(j["rotation"])
    assert j["notes"] and all((out / f).exists() for f in j["figures"])


def test_max_torque_beats_position_based(force):
    mt, pb = force[0]["methods"]["MAX_TORQUE"], force[0]["methods"]["POSITION"]
    for obj in ("rigid", "soft_400", "stiff_27k"):  # one gain set on all three objects
        assert mt[obj]["ss_err_N"] <= 0.05 and mt[obj]["ss_err_N"] < pb[obj]["ss_err_N"], obj
        assert mt[obj]["sine_rms_N"] < pb[obj]["sine_rms_N"], obj
    # the stiff-object drop claim is reported, not asserted: with converged physics and the retuned
    # baseline it can fail, and the notes must then say so
    drop_ok = mt["stiff_27k"]["max_drop_N"] < pb["stiff_27k"]["max_drop_N"]
    said = " ".join(force[0]["notes"])
    assert ("Smaller drops on the stiff object: holds." in said) == drop_ok
    assert ("does NOT hold" in said) == (not drop_ok)


def test_step_converged(force):
    """The experiment's physics step is converged: free inner loop settles under both schemes, and
    the max-torque contact step changes by < 3 % when the step is halved."""
    rows = force[0]["convergence"]
    for r in rows:
        if "current gains" in r["case"]:
            assert r["tail_p2p_rad"] < 1e-6 and r["final_rad"] < 0.007, r
        if "old gains" in r["case"] and r["integrator"] == "rk4":
            assert r["tail_p2p_rad"] > 0.5, r  # the instability this replaced is still visible
    for obj in ("rigid", "stiff_27k"):
        a, b = (r for r in rows if r["case"].endswith(obj))
        assert abs(a["F_mean_N"] - b["F_mean_N"]) < 0.03 * a["F_mean_N"], (a, b)
        assert a["overshoot_N"] < 0.1 and b["overshoot_N"] < 0.1, (a, b)


def test_alpha_study(force):
    rows = force[0]["alpha_study"]
    for r in rows:
        if 0 < r["alpha"] < 2:
            assert r["converged"], r
            if r["alpha"] <= 1:
                assert r["overshoot"] <= 1e-9, r
            else:
                assert r["overshoot"] <= r["bound_N"] + 1e-9, r
        elif not r["friction"]:
            assert not r["converged"], r
    assert not force[0]["non_dominant"]["reached"]


def test_rotation(force):
    rot = force[0]["rotation"]
    assert abs(rot["angle_deg"] - rot["angle_cmd_deg"]) < 0.2 * rot["angle_cmd_deg"]
    assert rot["max_force_err_N"] < 0.5
