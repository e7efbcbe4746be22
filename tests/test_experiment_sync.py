"""The seed 000 and seed 003 experiments, run once each (full runs, ~50 s together), and the
claims their reports make checked on the real numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments import MODULES, run_experiment


@pytest.fixture(scope="module")
def finger(tmp_path_factory):
    out = tmp_path_factory.mktemp("sync_finger")
    return run_experiment("sync-finger", out, progress=lambda m: None), out


@pytest.fixture(scope="module")
def arms(tmp_path_factory):
    out = tmp_path_factory.mktemp("astc_arms")
    return run_experiment("astc-arms", out, progress=lambda m: None), out


def test_registered():
    assert MODULES["sync-finger"] == "sync_finger" and MODULES["astc-arms"] == "astc_arms"


def test_finger_report_written(finger):
    res, out = finger
    data = json.loads((out / "sync-finger.json").read_text())
    for key in ("methods", "fair_methods"):
        for kind in ("PDFC", "TTC", "SYNC"):
            assert set(data[key][kind]) >= {
                "sync_max_deg",
                "sync_rms_deg",
                "j1_max_deg",
                "j2_max_deg",
                "j1_rms_deg",
                "j2_rms_deg",
            }
    assert data["sync_params"] == {"alpha": 0.7, "beta": res["sync_params"]["beta"]}
    assert (out / "sync-finger.md").exists() and all((out / f).exists() for f in res["figures"])
    assert res["notes"]


def test_finger_paper_protocol_ordering(finger):
    m = finger[0]["methods"]
    for key in ("sync_max_deg", "sync_rms_deg", "j1_max_deg", "j1_rms_deg"):
        assert m["SYNC"][key] < m["TTC"][key] < m["PDFC"][key], key
    # pitch (sum mode) is not touched by α: SYNC and TTC within 10 % (reported, not improved)
    assert abs(m["SYNC"]["j2_rms_deg"] - m["TTC"]["j2_rms_deg"]) < 0.1 * m["TTC"]["j2_rms_deg"]
    # yaw error is −ε/2 (o1 = o2): max values agree exactly up to sampling
    for k in ("PDFC", "TTC", "SYNC"):
        assert m[k]["j1_max_deg"] == pytest.approx(m[k]["sync_max_deg"] / 2, rel=1e-9)


def test_finger_ratio_against_mode_analysis(finger):
    res = finger[0]
    ma = res["mode_analysis"]
    a, b = res["sync_params"]["alpha"], res["sync_params"]["beta"]
    assert ma["predicted_ratio"] == pytest.approx(1 + 2 * a * b / (1 + b))
    # measured gain is real but cannot exceed the mode bound (the paper's 11.6 cannot be reproduced)
    assert 1.0 < ma["measured_ratio_rms"] <= 1.05 * ma["predicted_ratio"] < 1 + 2 * a
    assert ma["paper_ratio_rms"] > 1 + 2 * a
    assert any("predicts" in n and f"{ma['predicted_ratio']:.2f}" in n for n in res["notes"])


def test_finger_alpha_sweep(finger):
    res = finger[0]
    sweep = {s["alpha"]: s for s in res["alpha_sweep"]}
    assert {0.0, 0.4, 0.7, 1.2} <= set(sweep)
    assert sweep[0.7]["sync_rms_deg"] < sweep[0.0]["sync_rms_deg"]
    assert all(isinstance(s["oscillating"], bool) for s in res["alpha_sweep"])
    # where oscillation starts and why: the direct-acceleration variant and its cause analysis
    direct = res["alpha_sweep_direct_accel"]
    first = next(s["alpha"] for s in direct if s["oscillating"])
    assert not next(s for s in direct if s["alpha"] == 0.0)["oscillating"]
    causes = res["oscillation_causes_hf_rms_deg"]
    assert set(causes) == {"all effects", "no delay", "ideal sensors", "no friction"}
    assert causes["no delay"] < 0.1 * causes["all effects"]
    assert any(f"starts at α = {first}" in n for n in res["notes"])


def test_finger_fair_protocol(finger):
    res = finger[0]
    rows, limits = res["fair_search"], res["fair_protocol"]
    designs = {
        k: sorted((r["omega"], r["zeta"]) for r in rows if r["controller"] == k) for k in ("PDFC", "TTC", "SYNC")
    }
    assert designs["PDFC"] == designs["TTC"] == designs["SYNC"] == sorted(map(tuple, limits["grid"]))
    for kind, met in res["fair_methods"].items():
        assert met["tau_peak_Nm"] <= limits["tau_max_Nm"] and met["chatter_Nm"] <= limits["chatter_max_Nm"]
        best = min((r for r in rows if r["controller"] == kind and r["feasible"]), key=lambda r: r["objective_deg"])
        assert (best["omega"], best["zeta"]) == (met["omega"], met["zeta"])
    f = res["fair_methods"]
    assert f["SYNC"]["sync_rms_deg"] <= f["TTC"]["sync_rms_deg"]


def test_arms_sync_and_convergence(arms):
    res, out = arms
    assert (out / "astc-arms.json").exists() and all((out / f).exists() for f in res["figures"])
    for task in ("methods", "circles"):
        m = res[task]
        assert m["ASTC"]["sync_peak_m"] < m["AJTC"]["sync_peak_m"], task
        assert m["ASTC"]["sync_rms_m"] < m["AJTC"]["sync_rms_m"], task
        assert m["ASTC"]["pos_final_m"] < 1e-3 and m["ASTC"]["pos_final_m"] < 0.05 * m["ASTC"]["pos_rms_m"], task
    c = res["circles"]
    # AJSC does not track the circles (radius 0.1 m) that ASTC tracks
    assert c["AJSC"]["pos_final_m"] > 10 * c["ASTC"]["pos_final_m"] and c["AJSC"]["pos_final_m"] > 0.01


def test_arms_bounded_and_reachability(arms):
    res, _ = arms
    lo, hi = res["setup"]["gains"]["k_bounds"]
    for name, est in res["estimates"].items():
        assert lo <= est["theta_k_min_m"] <= est["theta_k_max_m"] <= hi, name
        assert np.isfinite(est["theta_d_absmax"]) and est["theta_d_absmax"] < 1e3, name
    for task in ("methods", "circles"):
        for kind, m in res[task].items():
            assert np.isfinite(m["tau_peak_Nm"]) and m["tau_peak_Nm"] < 1e4, (task, kind)
    reach = res["notes"][0]
    assert "robot 1:" in reach and "robot 2:" in reach and "robot 3:" not in reach and "infeasible" in reach


def test_cli_experiment_without_the_experiments_package(monkeypatch, capsys):
    """modelgen imports experiments/ lazily; without it the command fails with a clear message."""
    import sys

    from modelgen.cli import main

    monkeypatch.setitem(sys.modules, "experiments", None)  # import raises ModuleNotFoundError
    assert main(["experiment", "--list"]) == 2
    assert "needs the experiments package" in capsys.readouterr().err
