"""``python -m nhtrack ablation --quick``: one record per case, the numbers are the batch
engine's and equal single runs', the improvement factors are recomputable from the records,
the paper's network is inert, and the upper bound succeeds."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import nhtrack
from nhtrack.ablation import CONTROLLERS, PAIRS, axes, build_runs


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("ablation")
    proc = subprocess.run([sys.executable, "-m", "nhtrack", "ablation", "--quick", "--quiet", "--out", str(out)],
                          capture_output=True, text=True, check=True)
    return out, json.loads((out / "ablation.json").read_text()), proc.stdout


def test_one_record_per_case_and_the_files(quick):
    out, result, _ = quick
    ax = axes(quick=True)
    keys = {(r["controller"], r["reference"], r["disturbance"], r["k1"], r["r"], r["k2"], r["mass_x"], r["inertia_x"])
            for r in result["records"]}
    expected = len(CONTROLLERS) * len(ax["plants"]) ** 2 * 2 * 2 * len(ax["k2"]) * len(ax["gains"])
    assert len(result["records"]) == expected == len(keys)
    assert len((out / "ablation.csv").read_text().splitlines()) == expected + 1
    for name in ("improvement_circle_disturbed.png", "improvement_profile.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"


def test_the_numbers_are_single_runs_numbers(quick):
    # the study's batch (streamed metrics) against run_scenario and metrics() on whole logs
    _, result, _ = quick
    runs = build_runs(quick=True)
    assert len(runs) == len(result["records"])
    for i in (0, 37, len(runs) // 2, len(runs) - 1):
        run, rec = runs[i], result["records"][i]
        assert (run["controller"], run["mass_x"], run["k2"]) == (rec["controller"], rec["mass_x"], rec["k2"])
        traj = nhtrack.run_scenario(run["scenario"])
        m = nhtrack.metrics(traj)
        assert m.last_third.position_rms == rec["tail_position_rms"]
        assert m.last_third.heading_max == rec["tail_heading_max"]
        assert m.last_third.torque_variation == rec["tail_torque_variation"]
        assert m.control_energy == rec["control_energy"]
        # the torque's total variation, independently
        assert np.abs(np.diff(traj.tau_applied[:-1], axis=0)).sum() == pytest.approx(rec["torque_variation"], rel=1e-12)


def test_improvement_factors_are_the_pairs_ratio(quick):
    _, result, _ = quick
    records = result["records"]
    index = {(r["controller"], r["reference"], r["disturbance"], r["k1"], r["r"], r["k2"], r["mass_x"],
              r["inertia_x"]): r for r in records}
    checked = 0
    for r in records:
        pair = PAIRS.get(r["controller"])
        if pair is None:
            assert math.isnan(r["improvement"])
            continue
        w = index[(pair, *[r[k] for k in ("reference", "disturbance", "k1", "r", "k2", "mass_x", "inertia_x")])]
        expected = nhtrack.improvement_factor(w["tail_position_rms"], r["tail_position_rms"], w["diverged"],
                                              r["diverged"])
        assert r["improvement"] == expected or (math.isnan(expected) and math.isnan(r["improvement"]))
        if not (w["diverged"] or r["diverged"]):
            assert r["improvement"] == w["tail_position_rms"] / r["tail_position_rms"]
            checked += 1
    assert checked > 50


def test_improvement_factor_rules():
    assert nhtrack.improvement_factor(1e-2, 1e-4) == pytest.approx(100.0)
    assert nhtrack.improvement_factor(1e-2, 1e-4, with_diverged=True) == 0.0
    assert nhtrack.improvement_factor(1e-2, 1e-4, without_diverged=True) == math.inf
    assert math.isnan(nhtrack.improvement_factor(1.0, 1.0, True, True))
    with pytest.raises(ValueError, match="^improvement_factor: the errors must be finite"):
        nhtrack.improvement_factor(float("nan"), 1.0)
    for bad in ("1", True, None):
        with pytest.raises(TypeError, match="^improvement_factor: without must be a real number"):
            nhtrack.improvement_factor(bad, 1.0)
    with pytest.raises(TypeError, match="^improvement_factor: with_diverged must be a bool"):
        nhtrack.improvement_factor(1.0, 1.0, False, 0)


def test_the_paper_network_is_inert_and_computed_torque_succeeds(quick):
    _, result, _ = quick
    paper = [r for r in result["records"] if r["controller"] == "paper"]
    assert all(abs(r["improvement"] - 1.0) < 1e-3 for r in paper), max(abs(r["improvement"] - 1) for r in paper)
    assert 0.0 < result["paper_network"]["max_activation"] < 0.2
    ct = [r for r in result["records"] if r["controller"] == "computed_torque" and r["k2"] == 10.0]
    assert ct and all(r["success"] for r in ct)


def test_printed_table_carries_the_json_numbers(quick):
    _, result, stdout = quick
    row = result["summary"][0]
    assert f"{row['tuned']['median_tail_rms']:.1e} [{row['tuned']['median_improvement']:.3g}]" in stdout
    assert f"{result['paper_network']['max_activation']:.3e}" in stdout
